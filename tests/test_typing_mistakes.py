"""benchmarks/typing_mistakes.py: presses sorted by where the pressed key lies from the asked one,
and a saved policy's evaluation episodes read press by press."""

from __future__ import annotations

import numpy as np
from stable_baselines3 import PPO

import envs
from envs.tasks.keyboard import KEYS
from tests.helpers.benchmark_module import benchmark_module

typing_mistakes = benchmark_module("typing_mistakes")


def test_presses_are_sorted_by_the_pressed_keys_place_from_the_asked_one():
    env = envs.make("typing", model="arm")
    env.reset(seed=0)
    sim = env.sim
    f = KEYS.index("f")
    asked = sim.site_xpos[0, sim.key_top[f]].copy()
    tip = asked + [0.0, 0.0, 0.004]

    def press(key: str) -> dict:
        return typing_mistakes.press_record(sim, f, KEYS.index(key), asked, True, tip, tip)

    right, beyond, aside, before, far = press("f"), press("r"), press("g"), press("v"), press("p")
    assert right["right"] and not beyond["right"]
    assert np.allclose(beyond["key_offset"], [1.0, 0.25], atol=0.01)  # one row away from the body
    assert np.allclose(aside["key_offset"], [0.0, -1.0], atol=0.01)  # one key to the right
    assert [r["neighbour"] for r in (beyond, aside, before, far)] == [True, True, True, False]
    assert right["tip_offset"] == [0.0, 0.0] and right["tip_height_mm"] == 4.0
    summary = typing_mistakes.summary([right, beyond, aside, before, far])
    assert (summary["right"], summary["wrong"], summary["wrong_neighbour"]) == (1, 4, 3)
    assert summary["wrong_direction"] == {"beyond": 2, "same row": 1, "before": 1}


def test_a_saved_policy_is_read_press_by_press(tmp_path):
    spec = typing_mistakes.load_spec("studies/paper_arm_typing.yaml")
    env = typing_mistakes.make_env(spec, envs.RewardConfig(), evaluation=True)
    path = tmp_path / "policy.zip"
    PPO("MlpPolicy", env, seed=0, device="cpu").save(path)
    records = typing_mistakes.presses(str(path), spec, episodes=1)
    for record in records:  # an untrained policy may press nothing; what it presses is recorded
        assert record["asked"] in KEYS and record["pressed"] in KEYS
    assert typing_mistakes.summary(records)["presses"] == len(records)
