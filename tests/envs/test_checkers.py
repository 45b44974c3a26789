"""Gymnasium's and SB3's own env checkers on every task, and infos that a user may keep."""

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import envs
from envs.tasks.declarations import BUILTIN
from envs.vector import BatchedVecEnv

TASKS = list(BUILTIN)


@pytest.mark.parametrize("task", TASKS)
def test_gymnasium_check_env_passes(task):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unbounded observations, [0, 1] actions: by design
        check_env(envs.make(task), skip_render_check=True)


@pytest.mark.parametrize("task", TASKS)
def test_sb3_check_env_passes(task):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sb3_check_env(envs.make(task), warn=True)


def _objects(value, found):
    """The ids of every dict and list inside an info."""
    if isinstance(value, (dict, list)):
        found.add(id(value))
        for v in value.values() if isinstance(value, dict) else value:
            _objects(v, found)
    return found


@pytest.mark.parametrize("task", ["pointing", "remote_control"])  # without and with extra terms
def test_kept_infos_do_not_change(task):
    env = envs.make(task)
    env.reset(seed=0)
    kept = [env.step(np.full(env.action_space.shape, 0.3))[-1] for _ in range(3)]
    first = repr(kept[0])
    env.step(np.full(env.action_space.shape, 0.6))
    assert repr(kept[0]) == first
    assert not _objects(kept[0], set()) & _objects(kept[1], set())

    vec = BatchedVecEnv(task, 2, seed=0)
    vec.reset()
    _, _, _, a = vec.step(np.full((2, *vec.action_space.shape), 0.3))
    _, _, _, b = vec.step(np.full((2, *vec.action_space.shape), 0.3))
    sets = [_objects(info, set()) for info in (*a, *b)]
    for i in range(len(sets)):
        for j in range(i):
            assert not sets[i] & sets[j]
