"""benchmarks/learn_reliability.py's summary lines (the issue's JSON format) and their merge."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
spec_of = importlib.util.spec_from_file_location(
    "learn_reliability", ROOT / "benchmarks/learn_reliability.py"
)
reliability = importlib.util.module_from_spec(spec_of)
spec_of.loader.exec_module(reliability)


def run(seed, curve):
    return {"seed": seed, "steps_to_90": reliability.steps_to(curve, reliability.TARGET)}


def test_a_line_has_the_share_and_the_median_with_misses_counted_as_slowest():
    runs = [
        run(0, [[100_000, 0.2], [200_000, 0.95]]),
        run(1, [[100_000, 0.0], [200_000, 0.5]]),
        run(2, [[100_000, 0.9]]),
    ]
    line = reliability.summary("mobl26", "pointing", 1_500_000, {"n_steps": 256}, runs)
    assert set(line) == {
        "model", "task", "budget", "seeds", "steps_to_90", "share", "median_steps_to_90",
        "cpu", "defaults",
    }  # fmt: skip
    assert line["seeds"] == [0, 1, 2] and line["steps_to_90"] == [200_000, None, 100_000]
    assert line["share"] == 0.667 and line["median_steps_to_90"] == 200_000
    assert line["cpu"] == reliability.cpu_name() != "unknown"


def test_a_line_replaces_only_the_same_model_task_budget_defaults_and_cpu(tmp_path):
    path = tmp_path / "lines.json"
    base = {"model": "mobl26", "task": "pointing", "budget": 1, "defaults": {"a": 1}}
    amd, intel = {**base, "cpu": "AMD EPYC", "share": 0.5}, {**base, "cpu": "Intel", "share": 1}
    other = {**base, "defaults": {"a": 2}, "cpu": "Intel", "share": 0.0}
    for line in (amd, intel, other, {**intel, "share": 0.75}):
        reliability.merge(path, line)
    lines = [json.loads(s) for s in path.read_text().splitlines()]
    assert lines == [amd, other, {**intel, "share": 0.75}]
