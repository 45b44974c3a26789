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
run() { "$PY" benchmarks/learn_reliability.py --model mobl26 --seeds 8 --task "$@"; }
# today's defaults (pointing measured on the AMD EPYC VM: 5 of 8; approx_kl 0.03-0.12 and a clip
# fraction of 0.3-0.6 in every run), then the candidates that make each policy update smaller,
# the adaptive one (target_kl stops an update's epochs once it has moved the policy far) first
run pointing --hyperparameters '{"target_kl": 0.02}'
run choice_reaction --hyperparameters '{"target_kl": 0.02}'
run choice_reaction
run pointing
run pointing --hyperparameters '{"learning_rate": 0.0001}'
run choice_reaction --hyperparameters '{"learning_rate": 0.0001}'
