#!/usr/bin/env bash
# The paper on mobl26 and arm, on two cores: tracking learned on mobl26 (learn_core_tasks.py,
# seeds 0 and 1 side by side), the case studies learned on mobl26 (learn_case_studies.py:
# remote control and two-hand typing, 2 seeds, one per core), arm's typing case study (seed 0),
# then the paper's tables (paper_tables.py --run: arm's, then mobl26's, two trials at a time).
# Everything continues where it stopped when started again: a finished learning run is kept, a
# finished trial never runs again (the tables' studies are in benchmarks/results/paper_tables.db).
# Run it from a worktree of a fixed commit:
#   git worktree add --detach ../wt-tables HEAD && cd ../wt-tables && PYTHONPATH=$PWD \
#       PYTHON=../main/.venv/bin/python nohup benchmarks/run_paper_tables.sh > tables.log 2>&1 &
set -eu
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
tracking() { "$PY" benchmarks/learn_core_tasks.py --model mobl26 --workers 1 --tasks tracking --seed "$1"; }
tracking 0 & first=$!
tracking 1
wait "$first"
"$PY" benchmarks/learn_case_studies.py --model mobl26 --tasks remote_control,typing --seeds 2 \
    --workers 2
# mobl26's typing on a desk, as its table has it (its relaxed hand swings under a keyboard in
# the air)
"$PY" benchmarks/learn_case_studies.py --model mobl26 --tasks typing --seeds 2 --workers 2 \
    --typing-options '{"desk": true}'
# mobl26's remote control with the gamepad where its table has it (chest height)
"$PY" benchmarks/learn_case_studies.py --model mobl26 --tasks remote_control --seeds 2 \
    --workers 2 --remote-options '{"gamepad_offset": [0, 0.06, 0.15]}'
# arm's typing case study again: trained before practice that goes on after a mistake ended
# as a truncation
"$PY" benchmarks/learn_case_studies.py --model arm --tasks typing \
    --rewards distance+bonus,distance,bonus --workers 2
"$PY" benchmarks/paper_tables.py --run --models arm
"$PY" benchmarks/paper_tables.py --run --models mobl26
