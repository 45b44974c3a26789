"""Offscreen pictures of every task: not blank, and showing what moves."""

import numpy as np
import pytest

import envs
from envs.render import SimRenderer


@pytest.mark.parametrize("task", ["pointing", "tracking", "choice_reaction"])
def test_frames_show_the_scene_and_its_changes(task):
    env = envs.make(task)
    env.reset(seed=0)
    renderer = SimRenderer(env.sim, 160, 120)
    first = renderer.frame()
    for _ in range(20):
        env.step(np.ones(env.action_space.shape))
    later = renderer.frame()
    renderer.close()
    assert first.shape == (120, 160, 3) and first.dtype == np.uint8
    assert first.std() > 20
    assert np.abs(later.astype(int) - first.astype(int)).mean() > 0.5


def test_the_target_marker_is_drawn():
    env = envs.make("pointing")
    env.reset(seed=0)
    renderer = SimRenderer(env.sim, 160, 120)
    with_target = renderer.frame()
    env.sim.markers = lambda i: []
    without = renderer.frame()
    renderer.close()
    assert np.abs(with_target.astype(int) - without.astype(int)).sum(axis=2).max() > 100
