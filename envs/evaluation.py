"""The paper's evaluation protocol: N deterministic episodes from a fixed seed."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from envs.errors import PhysicsError


def evaluate(
    model: Any, env: gym.Env, episodes: int, seed: int, deterministic: bool = True
) -> dict[str, Any]:
    """Run `episodes` episodes seeded seed, seed + 1, ... with `model.predict`.

    Returns the mean episode metrics and diagnostics, each episode's diagnostics and the
    reward weights the env applied; raises `PhysicsError` when a simulation diverges.
    """
    metrics, diagnostics, applied = [], [], None
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=deterministic)
            obs, _, terminated, truncated, info = env.step(action)
            applied = applied or info.get("reward_weights")
            if "physics_error" in info:
                raise PhysicsError(info["physics_error"])
            done = terminated or truncated
        metrics.append(info.get("episode_metrics", {}))
        diagnostics.append(info.get("episode_diagnostics", {}))
    return {
        "metrics": mean_of(metrics),
        "diagnostics": mean_of(diagnostics),
        "episodes": diagnostics,
        "applied_weights": applied,
    }


def mean_of(rows: list[dict]) -> dict[str, float]:
    """The mean of each numeric key that every row has."""
    keys = [k for k in rows[0] if all(isinstance(r.get(k), (int, float)) for r in rows)]
    return {k: float(np.mean([r[k] for r in rows])) for k in keys}
