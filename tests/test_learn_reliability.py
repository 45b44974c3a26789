"""benchmarks/learn_reliability.py's summary lines (the issue's JSON format) and their merge."""

from __future__ import annotations

import json

import pytest

from tests.helpers.benchmark_module import benchmark_module

reliability = benchmark_module("learn_reliability")


def run(seed, curve):
    return {"seed": seed, "curve": curve, "steps_to_90": reliability.steps_to(curve, 0.9)}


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


def test_a_later_session_trains_only_the_seeds_the_results_do_not_hold(tmp_path, monkeypatch):
    monkeypatch.setattr(reliability, "RESULTS", tmp_path / "lines.json")
    monkeypatch.setattr(reliability, "RUNS", tmp_path / "runs.json")
    defaults = reliability.defaults_for("arm", {}, {})
    line = {"model": "arm", "task": "pointing", "budget": 1000, "defaults": defaults}
    done = [run(0, [[1000, 0.95]]), run(1, [[1000, 0.1]])]
    other_cpu = {**line, "cpu": "another CPU", "runs": [run(2, [[1000, 1.0]])]}
    reliability.merge(reliability.RUNS, {**line, "cpu": reliability.cpu_name(), "runs": done})
    reliability.merge(reliability.RUNS, other_cpu)
    submitted = []

    def run_study(path, name, failed):  # the sweeper's submit: which seeds it was given
        submitted.append(__import__("yaml").safe_load(path.read_text())["seeds"])

    monkeypatch.setattr(reliability, "run_study", run_study)
    argv = ["learn_reliability.py", "--model", "arm", "--budget", "1000", "--state", str(tmp_path)]
    monkeypatch.setattr("sys.argv", [*argv, "--seeds", "2"])
    reliability.main()
    assert submitted == []  # both seeds held: nothing to train
    monkeypatch.setattr("sys.argv", [*argv, "--seeds", "4"])
    reliability.main()
    assert submitted == [[2, 3]]  # seed 2 of another CPU is another sample: trained here
    (mine,) = [json.loads(s) for s in reliability.RESULTS.read_text().splitlines()]
    assert mine["seeds"] == [0, 1] and mine["steps_to_90"] == [1000, None]
    # --need: with 1 of 2 held seeds missed, 8 seeds can still give 7, but not 8
    monkeypatch.setattr("sys.argv", [*argv, "--seeds", "8", "--need", "7"])
    reliability.main()
    assert submitted[-1] == [2, 3, 4, 5, 6, 7]
    monkeypatch.setattr("sys.argv", [*argv, "--seeds", "8", "--need", "7", "--first", "7,4"])
    reliability.main()
    assert submitted[-1] == [4, 7, 2, 3, 5, 6]  # the seeds that failed elsewhere first
    monkeypatch.setattr("sys.argv", [*argv, "--seeds", "8", "--need", "8"])
    with pytest.raises(SystemExit, match="--need 8 of 8 is out of reach"):  # a failed status
        reliability.main()
    assert len(submitted) == 3  # out of reach already: nothing trained


def test_a_line_names_the_options_that_are_on_the_models_own_normalisation_included(
    monkeypatch,
):
    import dataclasses

    from envs.model_declarations import MODELS

    plain = reliability.defaults_for("arm", {}, {})
    normalised = reliability.defaults_for("arm", {}, {"normalize_observations": True})
    assert "normalize_observations" not in plain and normalised["normalize_observations"]
    declared = dataclasses.replace(MODELS["arm"], normalize_observations=True)
    monkeypatch.setitem(MODELS, "arm", declared)
    assert reliability.defaults_for("arm", {}, {}) == normalised
    # the model's normalisation switched off: the line of the defaults before it, continued
    assert reliability.defaults_for("arm", {}, {"normalize_observations": False}) == plain


def test_a_line_names_the_number_of_envs_unless_it_is_the_16_of_the_lines_before_it(
    monkeypatch,
):
    import dataclasses

    from envs.model_declarations import MODELS

    plain = reliability.defaults_for("arm", {}, {})
    wide = reliability.defaults_for("arm", {}, {"n_envs": 32})
    assert "n_envs" not in plain and wide["n_envs"] == 32
    monkeypatch.setitem(MODELS, "arm", dataclasses.replace(MODELS["arm"], n_envs=32))
    assert reliability.defaults_for("arm", {}, {}) == wide
    assert reliability.defaults_for("arm", {}, {"n_envs": 16}) == plain
