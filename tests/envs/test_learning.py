"""PPO learns pointing on the compact arm: distance (exponential) + bonus, no effort."""

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO

import envs
from envs.rewards import RewardConfig
from envs.vector import BatchedVecEnv

BUDGET = 1_500_000
TARGET = 0.8


def success_rate(model, episodes=5, seed=12345):
    env = envs.make("pointing", reward=RewardConfig(bonus_weight=8, distance_weight=1))
    rates = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        rates.append(info["episode_metrics"]["success_rate"])
    return float(np.mean(rates))


@pytest.mark.slow
def test_ppo_learns_pointing_within_budget():
    torch.set_num_threads(1)
    venv = BatchedVecEnv(
        "pointing", 16, reward=RewardConfig(bonus_weight=8, distance_weight=1), seed=0
    )
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=256,
        batch_size=256,
        n_epochs=10,
        learning_rate=3e-4,
        policy_kwargs={"net_arch": [64, 64]},
        seed=0,
        verbose=0,
    )
    history = []
    while model.num_timesteps < BUDGET:
        model.learn(100_000, reset_num_timesteps=False)
        history.append((model.num_timesteps, success_rate(model)))
        if history[-1][1] >= TARGET:
            break
    assert history[-1][1] >= TARGET, f"success by steps: {history}"
