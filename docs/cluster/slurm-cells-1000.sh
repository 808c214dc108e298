#!/bin/bash
# The 1 000 random cells as a Slurm array: 10 tasks, each runs every 10th variant
# (variant i goes to shard i mod 10) into $OUT/shard-I; a job that depends on the whole
# array merges the shards into exactly the bytes a one-machine run writes.
#
#   sbatch docs/cluster/slurm-cells-1000.sh          # from the repository root
#
# kairos reads its shard from SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN of
# SLURM_ARRAY_TASK_COUNT, so any --array range works (0-9, 1-10, 100-109).
#SBATCH --job-name=kairos-cells-1000
#SBATCH --array=0-9
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
#SBATCH --requeue
#SBATCH --output=logs/%x-%A_%a.out

set -euo pipefail
KAIROS=${KAIROS:-kairos}                       # the release binary, on every node
SWEEP=${SWEEP:-scenarios/sweeps/cells-1000.toml}
OUT=${OUT:-sweeps/cells-1000}                  # on a file system every node sees

# --resume: a requeued or preempted task keeps the rows its journal holds and runs the rest.
"$KAIROS" sweep "$SWEEP" --out "$OUT" --threads "${SLURM_CPUS_PER_TASK:-1}" --resume

# The last task to start submits the merge, held until every task of the array has succeeded.
if [ "${SLURM_ARRAY_TASK_ID}" = "${SLURM_ARRAY_TASK_MAX}" ]; then
    sbatch --dependency="afterok:${SLURM_ARRAY_JOB_ID}" --job-name=kairos-cells-1000-merge \
        --output="logs/%x-%j.out" \
        --wrap="$KAIROS sweep merge $OUT/shard-* --out $OUT/merged && $KAIROS sweep report $OUT/merged"
fi
