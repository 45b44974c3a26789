"""What a task declares about itself, once: `TaskDeclaration`, read by the env registry, the
sweep validator, the report, the guideline tuner and the task table of docs/tasks-and-models.md.

This module and `envs.tasks.declarations` (the built-in tasks' declarations) import neither
MuJoCo nor the task classes, so `sweeper.spec` can read them cheaply. A task's options are
its simulation class's keyword-only `__init__` parameters (type and default from the signature)
with the one-line docs its declaration gives (`TaskSim.options()`).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from envs.errors import EnvConfigError, unknown_name

ONE_SHOT = "one_shot"  # the bonus ends a trial (pointing, choice reaction, typing)
PER_STEP = "per_step"  # the bonus can be earned every step (tracking, remote control)
BONUS_KINDS = (ONE_SHOT, PER_STEP)


@dataclass(frozen=True)
class Option:
    """One keyword option of a task: `task_kwargs: {name: value}` in a sweep."""

    name: str
    type: Any  # the annotation of the task's __init__ parameter (evaluated)
    default: Any
    doc: str


@dataclass(frozen=True)
class TaskDeclaration:
    """A task's facts: its name, gymnasium id, the metric a sweep optimises by default, whether
    its bonus ends a trial or is earned every step (the guidelines' G3), the metrics a report
    plots, a one-line doc per option, and the docs' description of it."""

    name: str
    gym_id: str
    main_metric: str
    bonus: str  # ONE_SHOT or PER_STEP
    report_metrics: tuple[str, ...]
    option_docs: Mapping[str, str] = field(default_factory=dict, hash=False)
    goal: str = ""  # the goal state (bonus), for the task table of docs/tasks-and-models.md
    episode: str = ""
    observation: str = ""  # the task's part of the observation
    entry_point: str = ""  # "module:EnvClass" of a built-in task (others are named by it)

    def __post_init__(self) -> None:
        if self.bonus not in BONUS_KINDS:
            raise unknown_name(f"task {self.name!r}: bonus", self.bonus, BONUS_KINDS)


def load_entry_point(entry_point: str) -> Any:
    """The object named by 'package.module:Name'."""
    module, _, name = entry_point.partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise EnvConfigError(
            f"task entry point {entry_point!r} cannot be imported ({exc})"
        ) from exc


def declaration_of(obj: Any) -> TaskDeclaration | None:
    """The declaration an env class (or its simulation class) carries, if any."""
    found = getattr(obj, "declaration", None)
    return found if isinstance(found, TaskDeclaration) else None


def check_options(options: tuple[Option, ...], kwargs: Mapping[str, Any], where: str) -> None:
    """Refuse option names the task does not declare, naming the nearest valid one."""
    valid = [o.name for o in options]
    for key in kwargs:
        if key not in valid:
            raise unknown_name(where, key, valid or ["<the task has no options>"])
