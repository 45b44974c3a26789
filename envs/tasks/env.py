"""`HCIEnv`: the gymnasium env of a task, a `TaskSim` with a single simulation."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from envs.models import ArmModel
from envs.rewards import RewardConfig
from envs.tasks.base import TaskSim
from envs.tasks.declaration import TaskDeclaration


class HCIEnv(gym.Env):
    """A gymnasium env of one task: a `TaskSim` with a single simulation."""

    metadata: ClassVar[dict] = {"render_modes": []}
    task_class: ClassVar[type[TaskSim]]
    declaration: ClassVar[TaskDeclaration]  # the task class's, set for each subclass

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.declaration = cls.task_class.declaration

    def __init__(
        self,
        model: str | dict | ArmModel = "arm",
        reward: RewardConfig | dict | None = None,
        **task_kwargs: Any,
    ) -> None:
        self.task_class.check_kwargs(task_kwargs)
        self._args = (model, reward, task_kwargs)
        self.sim = self.task_class(1, model=model, reward=reward, **task_kwargs)
        self.observation_space = self.sim.observation_space
        self.action_space = self.sim.action_space
        self.reward_config = self.sim.reward_config

    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if seed is not None:
            self.sim.rngs[0] = np.random.default_rng(seed)
        return self.sim.reset()[0], {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        reward, terminated, truncated, info = self.sim.step_one(action)
        return self.sim.observation()[0], reward, terminated, truncated, info

    def __getstate__(self) -> dict:
        return {"args": self._args}

    def __setstate__(self, state: dict) -> None:
        model, reward, kwargs = state["args"]
        self.__init__(model, reward, **kwargs)
