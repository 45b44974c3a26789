"""A user model as researchers have them (tests/helpers/user_model.py) in every task."""

from pathlib import Path

import numpy as np
import pytest

import envs
from envs.errors import EnvConfigError
from envs.rewards import RewardConfig
from envs.tasks.declarations import BUILTIN
from tests.envs.test_tasks import press_correct_button
from tests.helpers.user_model import MUSCLES, write_user_model

VARIANTS = [(task, {}) for task in BUILTIN] + [("typing", {"hands": 2, "phrase": True})]


@pytest.fixture
def user_model(tmp_path):
    return write_user_model(tmp_path)


@pytest.mark.parametrize("task,kwargs", VARIANTS)
def test_every_task_runs_on_a_user_model(task, kwargs, user_model):
    reward = RewardConfig(effort_model="ejk", effort_weight=0.5)
    env = envs.make(task, model=user_model, reward=reward, **kwargs)
    assert env.action_space.shape == (MUSCLES,)  # its muscles; the motor and servo are not
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(40):
        obs, reward, terminated, truncated, info = env.step(
            rng.uniform(0, 1, env.action_space.shape).astype(np.float32)
        )
        assert env.observation_space.contains(obs)
        assert reward == sum(info["reward_terms"].values())
        assert "physics_error" not in info
        if terminated or truncated:
            env.reset()
    assert env.sim.ctrl[0, [2, 7]].tolist() == [0.0, 0.0]  # non-muscle actuators left at rest


def test_choice_reaction_reads_its_own_sensors_after_the_models(user_model):
    env = envs.make("choice_reaction", model=user_model)
    assert env.sim.task_sensors.start == 1 + 3 + 3 + 1  # elbow angle, tip, IMU, biceps force
    assert press_correct_button(env)


def test_two_hand_typing_on_a_user_model_needs_and_uses_its_midline(user_model):
    without = {k: v for k, v in user_model.items() if k != "midline_y"}
    with pytest.raises(EnvConfigError, match="midline"):
        envs.make("typing", model=without)
    env = envs.make("typing", model=user_model, hands=2)
    sim = env.sim
    left_tip = sim.site_xpos[0, sim.hand_list[1].proprioception.arm.end_effector]
    right_tip = sim.site_xpos[0, sim.hand_list[0].proprioception.arm.end_effector]
    env.reset(seed=0)
    np.testing.assert_allclose(left_tip[1] - 0.17, 0.17 - right_tip[1], atol=1e-9)


def test_a_user_model_key_that_does_not_exist_names_the_nearest(user_model):
    with pytest.raises(EnvConfigError, match="did you mean 'midline_y'"):
        envs.make("pointing", model={**user_model, "midline": 0.2})


@pytest.mark.parametrize("task", ["pointing", "typing"])
def test_a_model_object_passed_to_tasks_is_left_as_it_was(task):
    from envs.models import load_model

    arm = load_model("arm")
    before = arm.spec.to_xml()
    first = envs.make(task, model=arm)
    second = envs.make(task, model=arm)  # a second task on the same object: the same scene
    assert arm.spec.to_xml() == before
    assert first.unwrapped.sim.model.ngeom == second.unwrapped.sim.model.ngeom


def test_mobl26_without_myo_sim_says_how_to_install_it(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "myo_sim", None)  # `import myo_sim` raises ImportError
    with pytest.raises(EnvConfigError, match=r"pip install --no-deps 'myo-sim==0\.2\.4'"):
        envs.make("pointing", model="mobl26")
    makefile = (Path(__file__).parents[2] / "Makefile").read_text()
    assert "MYO_SIM_SPEC ?= myo-sim==0.2.4" in makefile  # the version the message names
