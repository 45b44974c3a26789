"""benchmarks/learn_core_tasks.py: which stored runs a restart keeps."""

from __future__ import annotations

from sweeper.trial import model_defaults
from tests.helpers.benchmark_module import benchmark_module

learn_core_tasks = benchmark_module("learn_core_tasks")


def test_a_restart_keeps_only_the_runs_trained_under_the_models_defaults_now():
    under_arms = {"seed": 0, "defaults": model_defaults("arm")}
    out = {"pointing": {"runs": [under_arms, {"seed": 1}]}}  # seed 1: recorded no defaults
    assert learn_core_tasks.kept_run(out, "pointing", 0, "arm") == under_arms
    assert learn_core_tasks.kept_run(out, "pointing", 1, "arm") is None
    assert learn_core_tasks.kept_run(out, "pointing", 0, "mobl26") is None
    assert learn_core_tasks.kept_run(out, "tracking", 0, "arm") is None
    folders = {learn_core_tasks.state_folder("pointing_0", m) for m in ("arm", "mobl26")}
    assert len(folders) == 2  # a checkpoint under other defaults is not continued


def test_runs_under_other_hyperparameters_are_kept_and_checkpointed_apart():
    hyper = {"ent_coef": 0.01}
    under_hyper = {"seed": 0, "defaults": model_defaults("mobl26", hyper)}
    out = {"pointing": {"runs": [under_hyper]}}
    assert learn_core_tasks.kept_run(out, "pointing", 0, "mobl26", hyper) == under_hyper
    assert learn_core_tasks.kept_run(out, "pointing", 0, "mobl26") is None
    plain = learn_core_tasks.state_folder("pointing_0", "mobl26")
    assert learn_core_tasks.state_folder("pointing_0", "mobl26", hyper) != plain
