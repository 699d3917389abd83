#!/usr/bin/env bash
# Submits a flexlink sweep to Slurm as SHARDS array tasks and a merge job that runs after all of
# them succeeded; prints the two job ids (array, merge).
#
#   contrib/slurm/submit-sweep.sh SHARDS OUT_DIR SCENARIO [flexlink sweep options]
#
# Extra sbatch options (partition, time limit, cores per task) go in SBATCH_OPTS, e.g.
#   SBATCH_OPTS="--partition=short --time=00:30:00 --cpus-per-task=8" contrib/slurm/submit-sweep.sh 16 out s.toml ...
# Task logs land in OUT_DIR/slurm-<job>_<task>.out.
set -euo pipefail
if [[ $# -lt 3 ]]; then
  echo "usage: $0 SHARDS OUT_DIR SCENARIO [sweep options]" >&2
  exit 2
fi
shards=$1
out=$2
shift 2
if ! [[ $shards =~ ^[1-9][0-9]*$ ]]; then
  echo "$0: SHARDS must be a positive integer, not '$shards'" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_OPTS:-} --array="0-$((shards - 1))" --output="$out/slurm-%A_%a.out" \
  "$here/sweep.sbatch" "$out" "$@")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_OPTS:-} --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --output="$out/slurm-%j-merge.out" "$here/merge.sbatch" "$out")
merge=${merge%%;*}
echo "$array $merge"
