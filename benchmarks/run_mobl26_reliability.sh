#!/usr/bin/env bash
# The mobl26 reliability runs of the "learning you can trust" issue: mobl26's defaults (32 envs x
# 128-step rollouts, the task's observation standardised; envs/model_declarations.py) and the
# defaults before them (16 envs x 256 steps, nothing standardised) on pointing and choice
# reaction, then the candidates measured on the way (docs/benchmarks.md), on the same 8 seeds.
# Each line runs its study two trials at a time and continues where it stopped when the script
# is started again (finished seeds are never trained again; on a CPU kind whose line is
# complete in the committed results nothing is trained), merging its line into
# benchmarks/results/learn_reliability.json. Run it from a worktree of a fixed commit:
#   git worktree add ../wt-rel HEAD && cd ../wt-rel && PYTHONPATH=$PWD PYTHON=../main/.venv/bin/python \
#       nohup benchmarks/run_mobl26_reliability.sh > reliability.log 2>&1 &
set -u
cd "$(dirname "$0")/.." || exit 1
PY=${PYTHON:-.venv/bin/python}
STATE=${STATE:-runs/reliability}  # the studies' folder: keep one across worktrees to continue them
run() { "$PY" benchmarks/learn_reliability.py --model mobl26 --seeds 8 --state "$STATE" --task "$@"; }
# mobl26's defaults (AMD EPYC VM: pointing 7 of 8, median 700k); seeds 4 and 7, which fail under
# the defaults before, first
run pointing --need 7 --first 4,7
run choice_reaction --need 7 --first 4,7
# the defaults before (AMD EPYC VM: pointing 5 of 8, median 1.1M); each candidate below is
# written as a change to them
BEFORE='"n_envs": 16'
BEFORE_PPO='"n_steps": 256'
run choice_reaction --train "{\"normalize_observations\": false, $BEFORE}" \
    --hyperparameters "{$BEFORE_PPO}"
run pointing --train "{\"normalize_observations\": false, $BEFORE}" --hyperparameters "{$BEFORE_PPO}"
# candidates, each stopped once 7 of 8 was out of reach (AMD EPYC VM, pointing): task-only
# normalisation 6 of 8; + 32 envs x 256 steps 1 of 3; full normalisation + lr 1e-4 4 of 6,
# + lr 2e-4 1 of 3, + linear lr decay 0 of 2, + lr 1e-4 and log_std_init -1.5 1 of 1
TASK_NORM="{\"normalize_observations\": \"task\", $BEFORE}"
NORM="{\"normalize_observations\": true, $BEFORE}"
run pointing --need 7 --first 4,7 --train "$TASK_NORM" --hyperparameters "{$BEFORE_PPO}"
run pointing --need 7 --first 4,7 --train '{"normalize_observations": "task"}' \
    --hyperparameters "{$BEFORE_PPO}"
run pointing --need 7 --train "$NORM" --hyperparameters "{$BEFORE_PPO, \"learning_rate\": 0.0001}"
run pointing --need 7 --train "$NORM" --hyperparameters "{$BEFORE_PPO, \"learning_rate\": 0.0002}"
run pointing --need 7 --train "{\"normalize_observations\": true, \"learning_rate_schedule\": \"linear\", $BEFORE}" \
    --hyperparameters "{$BEFORE_PPO}"
run pointing --need 7 --train "$NORM" --hyperparameters "{$BEFORE_PPO, \"learning_rate\": 0.0001, \"policy_kwargs\": {\"net_arch\": [128, 128], \"log_std_init\": -1.5}}"
