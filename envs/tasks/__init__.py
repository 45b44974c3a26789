"""The HCI tasks of the paper, each a `TaskSim` (batched core) and an `HCIEnv` (gymnasium)."""

from envs.tasks.base import HCIEnv, TaskSim
from envs.tasks.choice_reaction import ChoiceReactionEnv, ChoiceReactionSim
from envs.tasks.pointing import PointingEnv, PointingSim
from envs.tasks.remote_control import RemoteControlEnv, RemoteControlSim
from envs.tasks.tracking import TrackingEnv, TrackingSim
from envs.tasks.typing import TypingEnv, TypingSim

TASKS: dict[str, type[HCIEnv]] = {
    "pointing": PointingEnv,
    "tracking": TrackingEnv,
    "choice_reaction": ChoiceReactionEnv,
    "typing": TypingEnv,
    "remote_control": RemoteControlEnv,
}

__all__ = [
    "TASKS",
    "ChoiceReactionEnv",
    "ChoiceReactionSim",
    "HCIEnv",
    "PointingEnv",
    "PointingSim",
    "RemoteControlEnv",
    "RemoteControlSim",
    "TaskSim",
    "TrackingEnv",
    "TrackingSim",
    "TypingEnv",
    "TypingSim",
]
