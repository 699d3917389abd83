#!/usr/bin/env bash
# Joins the shard tables of a flexlink sweep once every task of its array has succeeded:
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID contrib/slurm/merge.sbatch OUT_DIR
#
# Writes OUT_DIR/sweep.csv. The merge refuses a missing or repeated shard, or a shard of another
# sweep, by name, and then writes nothing.
#SBATCH --job-name=flexlink-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
if [[ $# -ne 1 ]]; then
  echo "usage: sbatch --dependency=afterok:JOB $0 OUT_DIR" >&2
  exit 2
fi
exec "${FLEXLINK:-flexlink}" sweep-merge "$1" --out "$1/sweep.csv" --force
