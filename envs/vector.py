"""A stable-baselines3 VecEnv on `mujoco.batch`: n simulations of one task stepped together.

Simulation i runs exactly what a single env seeded with `seed + i` runs (same `TaskSim` code),
with SB3's auto-reset convention: a finished simulation is reset at once and its last
observation is in `info["terminal_observation"]`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from envs import task_class
from envs.models import ArmModel
from envs.rewards import RewardConfig
from envs.tasks.env import HCIEnv


class BatchedVecEnv(VecEnv):
    """`n_envs` simulations of `task` (a name, an entry point or an `HCIEnv` class) in one
    `mujoco.batch.Batch`."""

    def __init__(
        self,
        task: str | type[HCIEnv],
        n_envs: int = 16,
        model: str | dict | ArmModel = "arm",
        reward: RewardConfig | dict | None = None,
        seed: int | None = None,
        **task_kwargs: Any,
    ) -> None:
        sim_class = task_class(task).task_class
        sim_class.check_kwargs(task_kwargs)
        self.task = task
        self.sim = sim_class(n_envs, model=model, reward=reward, seed=seed, **task_kwargs)
        self.reward_config = self.sim.reward_config
        super().__init__(n_envs, self.sim.observation_space, self.sim.action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        for i, seed in enumerate(self._seeds):
            if seed is not None:
                self.sim.rngs[i] = np.random.default_rng(seed)
        self._reset_seeds()
        return self.sim.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        reward, terminated, truncated, infos = self.sim.step(self._actions)
        obs = self.sim.observation()
        done = terminated | truncated
        finished = np.flatnonzero(done)
        if len(finished):
            for i in finished:
                infos[i]["terminal_observation"] = obs[i]
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            obs = self.sim.reset(finished)
        return obs, reward.astype(np.float32), done, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.sim, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.sim, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list:
        result = getattr(self.sim, method_name)(*args, **kwargs)
        return [result] * len(self._get_indices(indices))

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(self._get_indices(indices))

    def _get_indices(self, indices: Any) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
