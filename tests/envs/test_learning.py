"""PPO learns pointing on the compact arm: distance (exponential) + bonus, no effort."""

import pytest
import torch
from stable_baselines3 import PPO

import envs
from envs.evaluation import evaluate
from envs.rewards import RewardConfig
from envs.vector import BatchedVecEnv
from sweeper.trial import PPO_DEFAULTS, without_log_files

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
    model = without_log_files(PPO("MlpPolicy", venv, seed=0, verbose=0, **PPO_DEFAULTS))
    history = []
    while model.num_timesteps < BUDGET:
        model.learn(100_000, reset_num_timesteps=False)
        history.append((model.num_timesteps, success_rate(model)))
        if history[-1][1] >= TARGET:
            break
    assert history[-1][1] >= TARGET, f"success by steps: {history}"
