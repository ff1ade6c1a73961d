#!/bin/bash
# A campaign on a Slurm cluster: one array task per shard, then one merge job.
#   sbatch scenes/campaigns/cluster/slurm.sh            # the shards (array 0-7)
#   sbatch --dependency=afterok:<jobid> --wrap \
#     "pivot campaign merge out/paper-velocity-trocar/shard-*-of-8 --out out/paper-velocity-trocar/merged"
# Each task runs the cases with index ≡ SLURM_ARRAY_TASK_ID (mod 8) on its own cores;
# case i depends only on (seed, i), so the merged campaign.json is the one a single
# process would write (apart from wall_s). Run from the repository root (the spec's path
# is recorded in each shard's campaign.json and read again by merge).
#SBATCH --job-name=pivot-campaign
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=out/slurm-%A_%a.log
set -euo pipefail
SPEC=${SPEC:-scenes/campaigns/paper-velocity-trocar.toml}
SHARDS=8
pivot campaign "$SPEC" --shard "auto/$SHARDS" --workers "${SLURM_CPUS_PER_TASK:-1}" -q
