"""benchmarks/results_file.py: results files that invocations side by side add to."""

from __future__ import annotations

import json

from tests.helpers.benchmark_module import benchmark_module

results_file = benchmark_module("results_file")


def test_a_seed_run_again_replaces_its_earlier_run_and_the_summary_follows(tmp_path):
    path = tmp_path / "runs.json"

    def best(entry, runs):
        return {"best": max(r.get("score", 0) for r in runs)}

    results_file.merge_runs(path, "pointing", [{"seed": 1, "score": 3}], best)
    results_file.merge_runs(path, "tracking", [{"seed": 0, "score": 1}])
    out = results_file.merge_runs(path, "pointing", [{"seed": 1, "score": 2}, {"seed": 0}], best)
    assert out == json.loads(path.read_text())
    assert out["pointing"] == {"runs": [{"seed": 0}, {"seed": 1, "score": 2}], "best": 2}
    assert out["tracking"] == {"runs": [{"seed": 0, "score": 1}]}
    assert not list(tmp_path.glob("*.tmp")) and not list(tmp_path.glob(".*.tmp"))
