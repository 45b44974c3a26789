"""benchmarks/learn_case_studies.py: where runs are stored and when they are evaluated."""

from __future__ import annotations

from tests.helpers.benchmark_module import benchmark_module

learn_case_studies = benchmark_module("learn_case_studies")


def test_runs_under_other_hyperparameters_are_stored_apart_from_the_defaults_runs():
    key = learn_case_studies.result_key
    assert key("typing", "distance+bonus") == "typing"
    assert key("remote_control", "bonus") == "remote_control_bonus"
    assert key("typing", "distance+bonus", {"ent_coef": 0.01}) == 'typing {"ent_coef":0.01}'


def test_evaluations_fall_on_whole_rollouts_of_the_hyperparameters_trained_with():
    chunks = learn_case_studies.training_chunks
    assert chunks(2_000_000, 250_000) == [249_856] * 8  # arm: 16 envs x 256 steps
    assert chunks(1_000_000, 250_000, "arm", {"n_steps": 1024}) == [245_760] * 4 + [16_384]


def test_runs_under_other_typing_options_are_stored_apart():
    key = learn_case_studies.result_key
    home = {"start_over_home_row": True}
    assert key("typing", "distance", {}, home) == 'typing_distance {"start_over_home_row":true}'


def test_each_task_trains_with_its_own_options():
    args = learn_case_studies.argparse.Namespace(
        typing_options={"start_at_near_edge": True}, remote_options={"joystick_axis": "forward"}
    )
    assert learn_case_studies.task_options("typing", args) == {"start_at_near_edge": True}
    assert learn_case_studies.task_options("remote_control", args) == {"joystick_axis": "forward"}


def test_typing_options_override_the_practice():
    practice = learn_case_studies.practice_options({"keys_per_episode": 1, "desk": True})
    assert practice["keys_per_episode"] == 1 and practice["desk"] is True
    assert practice["keyboard_jitter"] == learn_case_studies.PRACTICE["keyboard_jitter"]
