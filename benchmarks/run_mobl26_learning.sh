#!/usr/bin/env bash
# The mobl26 learning runs of issue 17 on two cores, in two queues; each (task, seed) continues
# from its checkpoint under runs/bench/ when started again, and merges into
# benchmarks/results/learn_core_tasks_mobl26.json when it finishes.
set -u
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
run() { "$PY" benchmarks/learn_core_tasks.py --model mobl26 --workers 1 --tasks "$1" --seed "$2"; }
{ run pointing 0; run pointing 2; run choice_reaction 1; } &
{ run pointing 1; run choice_reaction 0; } &
wait
