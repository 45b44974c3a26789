#!/usr/bin/env bash
# The mobl26 runs under mobl26's defaults, on two cores: the learning results
# (learn_core_tasks.py: pointing 3 seeds, choice reaction 2, in two queues), the check of its
# effort calibration (calibrate_effort.py on DC and EJK, starting from its calibrated c_i, on
# seed 1: seed 0 reaches 90% only at 1.43M of the 1.6M budget without effort; tracking runs with
# the paper's tables, run_paper_tables.sh). A (task, seed) the results hold under these
# defaults, and a kept calibration training, are not trained again; a run in progress
# continues from its checkpoint under runs/bench/. Each finished run merges into
# benchmarks/results/ (learn_core_tasks_mobl26.json, calibrate_effort[_runs].json). Run it
# from a worktree of a fixed commit:
#   git worktree add ../wt-learn HEAD && cd ../wt-learn && PYTHONPATH=$PWD \
#       PYTHON=../main/.venv/bin/python nohup benchmarks/run_mobl26_learning.sh > learning.log 2>&1 &
set -u
cd "$(dirname "$0")/.." || exit 1
PY=${PYTHON:-.venv/bin/python}
run() { "$PY" benchmarks/learn_core_tasks.py --model mobl26 --workers 1 --tasks "$1" --seed "$2"; }
{ run pointing 0; run pointing 2; run choice_reaction 1; } &
{ run pointing 1; run choice_reaction 0; } &
wait
"$PY" benchmarks/calibrate_effort.py --model mobl26 --efforts dc,ejk --workers 2 --seed 1
