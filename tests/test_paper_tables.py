"""The paper's tables as ready studies (studies/paper_*.yaml) and their collection into
benchmarks/results/paper_tables.json (benchmarks/paper_tables.py)."""

from __future__ import annotations

import json

import pytest
import yaml

from sweeper.expand import expand
from sweeper.spec import load_spec
from tests.helpers.benchmark_module import benchmark_module
from tests.helpers.made_study import made_study

paper_tables = benchmark_module("paper_tables")

# the issue's configurations per table: (bonus weight, distance kind or None)
KINDS = ("absolute", "squared", "exponential")
CONFIGS = {
    "pointing": {(0.0, k) for k in KINDS} | {(8.0, k) for k in KINDS} | {(8.0, None)},
    "tracking": {(0.0, "exponential"), (0.5, "exponential"), (8.0, "exponential")},
    "remote_control": {(1.0, "exponential"), (0.0, "exponential"), (1.0, None)},
    "typing": {(30.0, "exponential"), (0.0, "exponential"), (30.0, None)},
}
CONFIGS["choice_reaction"] = CONFIGS["pointing"]


@pytest.mark.parametrize("model", paper_tables.MODELS)
@pytest.mark.parametrize("task", paper_tables.TASKS)
def test_each_table_is_a_study_of_the_issue_s_configurations(model, task):
    spec = load_spec(paper_tables.study_file(model, task))
    assert (spec.model, spec.task) == (model, task)
    trials = expand(spec)
    configs = {
        (
            t.reward["bonus_weight"],
            t.reward["distance_kind"] if t.reward["distance_weight"] else None,
        )
        for t in trials
    }
    assert configs == CONFIGS[task]
    assert all(t.reward["effort_model"] == "zero" for t in trials)
    assert len(spec.seeds) >= 2 and len(trials) == len(configs) * len(spec.seeds)
    # nothing tuned per configuration: the model's PPO defaults, one budget, no early stop
    assert spec.train.hyperparameters == {} and spec.train.stop_at is None


def test_collect_writes_one_line_per_configuration_and_keeps_other_tables(tmp_path, monkeypatch):
    path = paper_tables.study_file("arm", "pointing")
    spec = yaml.safe_load(path.read_text())

    def outcome(reward, seed):  # success only with both terms, seed 1 a little better
        both = reward["bonus_weight"] > 0 and reward["distance_weight"] > 0
        return {"metrics": {"success_rate": (0.8 + 0.1 * seed) if both else 0.0}}

    url = made_study(tmp_path, spec, outcome)
    results = tmp_path / "paper_tables.json"
    other = {"model": "mobl26", "task": "tracking", "reward": {"bonus_weight": 0.5}, "seeds": [0]}
    results.write_text(json.dumps(other) + "\n")
    monkeypatch.setattr(paper_tables, "RESULTS", results)
    monkeypatch.setattr("sys.argv", ["paper_tables.py", "--storage", url])
    paper_tables.main()
    lines = [json.loads(s) for s in results.read_text().splitlines()]
    assert other in lines
    mine = [x for x in lines if x["model"] == "arm"]
    assert len(mine) == 7
    for line in mine:
        assert set(line) == {"model", "task", "reward", "seeds", "steps", "metric", "mean", "sem"}
        assert set(line["reward"]) == {
            "bonus_weight",
            "distance_kind",
            "distance_weight",
            "effort_model",
            "effort_weight",
        }
        assert line["seeds"] == [0, 1] and line["steps"] == spec["train"]["total_timesteps"]
        assert line["metric"] == "success_rate" and line["task"] == "pointing"
    both = [x for x in mine if x["reward"]["bonus_weight"] and x["reward"]["distance_weight"]]
    assert len(both) == 3
    assert all(x["mean"] == pytest.approx(0.85) and x["sem"] == pytest.approx(0.05) for x in both)


def test_findings_table_names_each_configuration_and_its_seeds():
    def line(model, task, bonus, kind, distance, mean, sem):
        reward = {
            "bonus_weight": bonus,
            "distance_kind": kind,
            "distance_weight": distance,
            "effort_model": "zero",
            "effort_weight": 0.0,
        }
        return {
            "model": model,
            "task": task,
            "reward": reward,
            "seeds": [0, 1],
            "mean": mean,
            "sem": sem,
        }

    lines = [
        line("arm", "pointing", 8.0, "absolute", 1.0, 0.99, 0.01),
        line("arm", "pointing", 8.0, "squared", 1.0, 0.5, 0.5),
        line("arm", "pointing", 0.0, "squared", 1.0, 0.1, 0.0),
        line("mobl26", "tracking", 0.5, "exponential", 1.0, 0.81, 0.02),
    ]
    rows = paper_tables.findings_table(lines).splitlines()
    assert rows[0] == "| finding | the paper | `arm` | `mobl26` |"
    assert len(rows) == 2 + len(paper_tables.FINDINGS)
    both = next(r for r in rows if r.startswith("| pointing: distance + bonus"))
    assert both.endswith("| abs 0.99 ± 0.01, sq 0.50 ± 0.50 (2 seeds) | not run yet |")
    alone = next(r for r in rows if r.startswith("| pointing: distance alone"))
    assert "| sq 0.10 ± 0.00 (2 seeds) |" in alone  # bonus 8 lines are not distance alone
    tracking = next(r for r in rows if r.startswith("| tracking"))
    assert tracking.endswith("| not run yet | bonus 0.5 0.81 ± 0.02 (2 seeds) |")


def test_readme_shows_the_findings_of_the_committed_results():
    lines = paper_tables.read_lines(paper_tables.RESULTS)
    readme = (paper_tables.REPO / "README.md").read_text()
    assert paper_tables.findings_table(lines) in readme, "run paper_tables.py --findings"
