"""benchmarks/effort_sensitivity.py: which kept runs count for a model."""

from __future__ import annotations

import json

from tests.helpers.benchmark_module import benchmark_module

effort_sensitivity = benchmark_module("effort_sensitivity")


def test_a_kept_run_counts_only_under_the_ppo_defaults_it_trained_with():
    runs = effort_sensitivity.stored_runs()
    lines = (effort_sensitivity.RESULTS / "effort_sensitivity.json").read_text().splitlines()
    arm_line = next(d for d in map(json.loads, lines) if d["model"] == "arm")
    assert effort_sensitivity.summary("arm", runs, arm_line["steps"]) == arm_line

    in_use = effort_sensitivity.coefficients_in_use("arm", ["dc"])["dc"]
    kept = next(r for r in runs if r["model"] == "arm" and r["coefficients"] == in_use)
    other = {**kept, "defaults": {**kept["defaults"], "n_envs": 32}, "success": -1.0}
    assert effort_sensitivity.key(other) != effort_sensitivity.key(kept)
    summary = effort_sensitivity.summary("arm", [kept, other], kept["steps"])
    assert summary["runs"] == {kept["effort"]: {f"{kept['weight']:g}": [kept["success"]]}}
