#!/usr/bin/env bash
# The mobl26 learning runs (learn_core_tasks.py) under mobl26's defaults, on two cores in two
# queues: pointing (3 seeds), choice reaction and tracking (2 seeds each). Each (task, seed)
# continues from its checkpoint under runs/bench/ when started again (under the same defaults)
# and merges into benchmarks/results/learn_core_tasks_mobl26.json when it finishes, replacing
# that seed's run under the defaults before. Run it from a worktree of a fixed commit:
#   git worktree add ../wt-learn HEAD && cd ../wt-learn && PYTHONPATH=$PWD \
#       PYTHON=../main/.venv/bin/python nohup benchmarks/run_mobl26_learning.sh > learning.log 2>&1 &
set -u
cd "$(dirname "$0")/.." || exit 1
PY=${PYTHON:-.venv/bin/python}
run() { "$PY" benchmarks/learn_core_tasks.py --model mobl26 --workers 1 --tasks "$1" --seed "$2"; }
{ run pointing 0; run pointing 2; run choice_reaction 1; run tracking 1; } &
{ run pointing 1; run choice_reaction 0; run tracking 0; } &
wait
