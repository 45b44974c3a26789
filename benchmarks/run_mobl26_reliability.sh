#!/usr/bin/env bash
# The mobl26 reliability runs of the "learning you can trust" issue, in the order they answer
# it: candidate defaults and today's on pointing and choice reaction, on the same 8
# seeds. Each line runs its study two trials at a time and continues where it stopped when the
# script is started again (finished seeds are never trained again), merging its line into
# benchmarks/results/learn_reliability.json. Run it from a worktree of a fixed commit:
#   git worktree add ../wt-rel HEAD && cd ../wt-rel && PYTHONPATH=$PWD PYTHON=../main/.venv/bin/python \
#       nohup benchmarks/run_mobl26_reliability.sh > reliability.log 2>&1 &
set -u
cd "$(dirname "$0")/.." || exit 1
PY=${PYTHON:-.venv/bin/python}
STATE=${STATE:-runs/reliability}  # the studies' folder: keep one across worktrees to continue them
run() { "$PY" benchmarks/learn_reliability.py --model mobl26 --seeds 8 --state "$STATE" --task "$@"; }
# measured: today's defaults on pointing (AMD EPYC VM: 5 of 8); on the Intel Xeon VM target_kl
# 0.02 (1 of 2, slower learning) and observation normalisation (0 of 2: much larger updates,
# stalled at 0.72-0.88), both stopped once 7 of 8 was out of reach. Seeds already in the
# committed results (same defaults and CPU) are not trained again.
# candidates first: each stops once 7 of 8 is out of reach (learn_reliability exits 1) and goes on
# to choice reaction only where pointing held. Two failures to fix: seeds that never take off
# (today's defaults, both CPUs) and seeds that stall below 90%, reached small targets not held
# (target_kl 0.02, normalisation, normalisation + linear lr decay: 0 of 2 on the AMD VM).
# Normalisation made every seed take off; with lr 1e-4 4 of 6 reached 90% (AMD VM) and the two
# others were close (0.86, 0.88 at 1.5M); lr 2e-4 in between (3e-4 stalls). The seeds that miss
# hold small targets too rarely while exploring with std 0.33: less initial noise first
# (AMD VM: lr 2e-4 went 1 of 3, kept last for other CPUs)
NORM='{"normalize_observations": true}'
# The low-noise seeds (below) miss the same way (Intel VM seed 0: 0.8 at 1.5M, 45% of 5-8 cm
# targets held, tremor 520): normalised joint velocities and accelerations make a high-gain policy that
# trembles, while today's defaults hold small targets well once they take off. First: today's
# defaults with only the task's observation (the target) standardised, for the take-off
# (the low-noise line stopped there at 1 of 2, continued after it)
TASK_NORM='{"normalize_observations": "task"}'
# (its line runs after the baseline below, the candidate that grew from it first)
# Task-only normalisation on the AMD EPYC VM: 6 of 8; seeds 4 and 7 never took off (0.0-0.04 to
# 1.5M), the two that never take off under today's defaults there either. They hover at the
# targets' surfaces (the distance term's end) and never find the dwell's bonus. With 32 envs
# (twice the rollout; the line below the baseline) seeds 4 and 7 took off, but seed 4 learned
# slowly (0.72 at 1.5M) with half as many updates per step and seed 0 never took off: 1 of 3.
# The same rollout per update as today's (32 x 128 = 4,096 steps), from twice as many episodes
# at once, keeps the updates (AMD VM: seeds 1, 4, 7 at 500k-700k); seeds 4 and 7 first (a
# candidate that fixes neither stops after them)
TASK_NORM_32='{"normalize_observations": "task", "n_envs": 32}'
ROLLOUT_128='{"n_steps": 128}'
run pointing --need 7 --first 4,7 --train "$TASK_NORM_32" --hyperparameters "$ROLLOUT_128" &&
    run choice_reaction --need 7 --train "$TASK_NORM_32" --hyperparameters "$ROLLOUT_128"
# today's defaults beside it (on a CPU kind whose line is complete, nothing is trained)
run choice_reaction
run pointing
LOW_NOISE='{"learning_rate": 0.0001, "policy_kwargs": {"net_arch": [128, 128], "log_std_init": -1.5}}'
run pointing --need 7 --train "$NORM" --hyperparameters "$LOW_NOISE" &&
    run choice_reaction --need 7 --train "$NORM" --hyperparameters "$LOW_NOISE"
run pointing --need 7 --train "$TASK_NORM" && run choice_reaction --need 7 --train "$TASK_NORM"
run pointing --need 7 --first 4,7 --train "$TASK_NORM_32" &&
    run choice_reaction --need 7 --train "$TASK_NORM_32"
run pointing --need 7 --train "$NORM" --hyperparameters '{"learning_rate": 0.0001}'
run pointing --need 7 --train "$NORM" --hyperparameters '{"learning_rate": 0.0002}'
