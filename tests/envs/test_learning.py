"""PPO learns pointing on the compact arm: distance (exponential) + bonus, no effort."""

import pytest
import torch

import envs
from envs.evaluation import evaluate
from envs.rewards import RewardConfig
from envs.vector import BatchedVecEnv
from sweeper.trial import default_ppo, learn

BUDGET = 1_500_000
TARGET = 0.8


def success_rate(model):
    env = envs.make("pointing", reward=RewardConfig(bonus_weight=8, distance_weight=1))
    return evaluate(model, env, episodes=5, seed=12345)["metrics"]["success_rate"]


@pytest.mark.slow
def test_ppo_learns_pointing_within_budget():
    torch.set_num_threads(1)
    venv = BatchedVecEnv(
        "pointing", 16, reward=RewardConfig(bonus_weight=8, distance_weight=1), seed=0
    )
    model = default_ppo("arm", venv, seed=0)
    history = []
    while model.num_timesteps < BUDGET:
        learn(model, 100_000)
        history.append((model.num_timesteps, success_rate(model)))
        if history[-1][1] >= TARGET:
            break
    assert history[-1][1] >= TARGET, f"success by steps: {history}"
