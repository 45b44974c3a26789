#!/usr/bin/env bash
# Run a sweep on a SLURM allocation: a Ray head on the first node, a Ray worker on every other
# node, the sweeper driver on the head. Edit the #SBATCH lines and the variables, then
#   sbatch cluster/slurm_sweep.sbatch studies/pointing_components.yaml
# When the job nears its time limit SLURM sends USR1: the driver stops cleanly (running trials
# keep their checkpoints and are re-enqueued) and the job requeues itself; the next run of this
# script continues the same study, so no finished trial runs twice.
#
# Artifacts (`artifacts:` in the sweep file) go to one of two set-ups:
#   shared folder:  artifacts: /shared/reward-sweeper/runs   (NFS, Lustre, GPFS: every node
#                   mounts it at the same path)
#   object store:   artifacts: s3://BUCKET/runs   (no shared filesystem; needs s3fs on every
#                   node: `pip install 'reward-sweeper[s3]'`). Credentials as the S3 client
#                   reads them: ~/.aws/credentials in the (shared) home, or export
#                   AWS_ACCESS_KEY_ID, AWS_SECRET_ACCESS_KEY and, for MinIO/Ceph,
#                   AWS_ENDPOINT_URL before sbatch (srun passes the environment to every node).
#                   Never put them in the URL: `sweeper validate` refuses that.
#SBATCH --job-name=reward-sweep
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=48:00:00
#SBATCH --signal=B:USR1@600
#SBATCH --requeue
#SBATCH --output=slurm-%x-%j.out
set -euo pipefail

SPEC=${1:?usage: sbatch cluster/slurm_sweep.sbatch SWEEP.yaml}
VENV=${VENV:-$HOME/reward-sweeper/.venv}          # made by `make venv` on a shared filesystem
STORAGE=${SWEEPER_STORAGE:?set SWEEPER_STORAGE to a postgresql+psycopg:// URL}
RAY_PORT=${RAY_PORT:-6379}
export SWEEPER_STORAGE=$STORAGE
# Ray >= 2.61 accepts only clients with the cluster's token; srun passes it to every node
RAY_AUTH_TOKEN=${RAY_AUTH_TOKEN:-$(od -An -N32 -tx1 /dev/urandom | tr -d ' \n')}
export RAY_AUTH_TOKEN
# shellcheck source=/dev/null
source "$VENV/bin/activate"
# a bad sweep file or artifacts location fails here, before any node is started
sweeper validate "$SPEC" >/dev/null

mapfile -t nodes < <(scontrol show hostnames "$SLURM_JOB_NODELIST")
head_node=${nodes[0]}
head_ip=$(srun --nodes=1 --ntasks=1 -w "$head_node" hostname --ip-address | awk '{print $1}')
address="$head_ip:$RAY_PORT"
cpus=${SLURM_CPUS_PER_TASK:-1}

echo "ray head on $head_node ($address), ${#nodes[@]} nodes"
srun --nodes=1 --ntasks=1 -w "$head_node" \
  ray start --head --block --node-ip-address="$head_ip" --port="$RAY_PORT" \
  --num-cpus="$cpus" --disable-usage-stats &
sleep 20
for node in "${nodes[@]:1}"; do
  srun --nodes=1 --ntasks=1 -w "$node" \
    ray start --block --address="$address" --num-cpus="$cpus" --disable-usage-stats &
done
sleep 10

driver=0
# shellcheck disable=SC2317  # called by the trap
on_time_limit() {
  echo "time limit near: stopping the driver cleanly and requeueing"
  kill -TERM "$driver" 2>/dev/null || true  # the sweeper treats TERM like Ctrl-C
  wait "$driver" || true
  scontrol requeue "$SLURM_JOB_ID"
  exit 0
}
trap on_time_limit USR1

# submit creates the study or, with the same spec, continues it (finished trials are skipped)
sweeper submit "$SPEC" --address "$address" --storage "$STORAGE" &
driver=$!
status=0
wait "$driver" || status=$?
ray stop --force >/dev/null 2>&1 || true
exit "$status"
