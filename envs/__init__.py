"""Gymnasium + MuJoCo environments of the paper's HCI tasks on muscle-driven arms."""

from __future__ import annotations

import os
from typing import Any

# pictures and videos render offscreen; with no display, EGL (Mesa) unless the user chose
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym

from envs.errors import EnvConfigError
from envs.models import ArmModel, load_model
from envs.rewards import RewardConfig
from envs.tasks import TASKS, HCIEnv

GYM_IDS = {
    "pointing": "hci/Pointing-v0",
    "tracking": "hci/Tracking-v0",
    "choice_reaction": "hci/ChoiceReaction-v0",
    "typing": "hci/Typing-v0",
    "remote_control": "hci/RemoteControl-v0",
}


def task_class(task: str) -> type[HCIEnv]:
    """The env class of a built-in task name."""
    from envs.errors import unknown_name

    if task not in TASKS:
        raise unknown_name("task", task, TASKS)
    return TASKS[task]


def make(
    task: str,
    model: str | dict | ArmModel = "arm",
    reward: RewardConfig | dict | None = None,
    **task_kwargs: Any,
) -> HCIEnv:
    """One env of a built-in task: `make("pointing", model="arm", reward=RewardConfig(...))`."""
    return task_class(task)(model=model, reward=reward, **task_kwargs)


def _register() -> None:
    for task, gym_id in GYM_IDS.items():
        if gym_id not in gym.registry:
            cls = TASKS[task]
            gym.register(gym_id, entry_point=f"{cls.__module__}:{cls.__name__}")


_register()

__all__ = ["GYM_IDS", "EnvConfigError", "RewardConfig", "load_model", "make", "task_class"]
