#!/usr/bin/env bash
# One shard of a flexlink sweep, as a task of a Slurm job array. Each task runs the points whose
# index is its shard number mod the array's size and writes its own files into OUT_DIR:
# sweep.shard-I-of-N.{csv,md,json} (and point-<index>.mcap with --mcap), so no two tasks ever write
# one file, on a shared file system too.
#
#   sbatch --array=0-3 contrib/slurm/sweep.sbatch OUT_DIR SCENARIO [flexlink sweep options]
#
# A task whose points fail (or whose overrides are refused) exits non-zero, so the array fails and
# a merge submitted with --dependency=afterok never runs; pass --allow-failed-points among the sweep
# options when failures are the result (a stability map).
#
# FLEXLINK names the binary (default: flexlink on PATH). The task uses the cores Slurm gave it
# (SLURM_CPUS_PER_TASK, e.g. sbatch --cpus-per-task=8) unless the options say --jobs.
#SBATCH --job-name=flexlink-sweep
#SBATCH --cpus-per-task=1
set -euo pipefail
if [[ $# -lt 2 ]]; then
  echo "usage: sbatch --array=0-(N-1) $0 OUT_DIR SCENARIO [sweep options]" >&2
  exit 2
fi
out=$1
shift
exec "${FLEXLINK:-flexlink}" sweep "$@" --shard slurm --out-dir "$out" --force
