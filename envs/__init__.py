"""Gymnasium + MuJoCo environments of the paper's HCI tasks on muscle-driven arms.

Importing the package registers the tasks' gymnasium ids and loads neither MuJoCo nor a task:
`make`, `task_class`, `load_model` and `RewardConfig` import what they need when called.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

# pictures and videos render offscreen; with no display, EGL (Mesa) unless the user chose
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

from envs.errors import EnvConfigError
from envs.rewards import RewardConfig
from envs.tasks.declarations import env_class, register_gym_ids

if TYPE_CHECKING:
    from envs.models import ArmModel
    from envs.tasks.env import HCIEnv


def task_class(task: str | type[HCIEnv]) -> type[HCIEnv]:
    """The env class of a task: a built-in name, an entry point or gymnasium id of an `HCIEnv`
    subclass, or such a class."""
    from envs.tasks.env import HCIEnv

    cls = env_class(task) if isinstance(task, str) else task
    if not (isinstance(cls, type) and issubclass(cls, HCIEnv)):
        raise EnvConfigError(f"task {task!r} is not an HCIEnv (envs.tasks.env)")
    return cls


def make(
    task: str | type[HCIEnv],
    model: str | dict | ArmModel = "arm",
    reward: RewardConfig | dict | None = None,
    **task_kwargs: Any,
) -> HCIEnv:
    """One env of a task: `make("pointing", model="arm", reward=RewardConfig(...))`."""
    return task_class(task)(model=model, reward=reward, **task_kwargs)


def load_model(model: str | dict | ArmModel) -> ArmModel:
    """A built-in model name, a `{xml: ..., end_effector: ...}` mapping, or a model."""
    from envs.models import load_model as load

    return load(model)


register_gym_ids()

__all__ = ["EnvConfigError", "RewardConfig", "load_model", "make", "task_class"]
