"""Expansion of a sweep's reward grid × seeds into trial configurations."""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from typing import Any

from envs.rewards import REWARD_FIELDS, canonical_reward
from sweeper.axes import axis_values, is_distribution
from sweeper.errors import SpecError
from sweeper.spec import SweepSpec


@dataclass(frozen=True)
class TrialConfig:
    """One training: a reward configuration and a seed, plus everything needed to run it."""

    config_id: str
    seed: int
    reward: dict[str, Any]

    @property
    def params(self) -> dict[str, Any]:
        """The Optuna params of this trial: the reward fields and the seed."""
        return {**self.reward, "seed": self.seed}

    @property
    def key(self) -> tuple[str, int]:
        return (self.config_id, self.seed)


def config_id(spec: SweepSpec, reward: dict[str, Any]) -> str:
    """A stable hash of everything that defines a training except the seed."""
    payload = {
        "task": spec.task,
        "model": spec.model,
        "task_kwargs": spec.task_kwargs,
        "reward": canonical_reward(reward),
        # unset options added later (None) leave the ids of existing studies as they were
        "train": spec.train.model_dump(exclude_none=True),
        "evaluation": spec.evaluation.model_dump(),
    }
    digest = hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode())
    return digest.hexdigest()[:12]


def trial_for(spec: SweepSpec, reward: dict[str, Any], seed: int) -> TrialConfig:
    reward = canonical_reward(reward)
    return TrialConfig(config_id(spec, reward), seed, reward)


def check_grid(spec: SweepSpec) -> None:
    """Refuse (SpecError) a reward axis that is a distribution: a grid takes lists."""
    for field in REWARD_FIELDS:
        if is_distribution(getattr(spec.reward, field)):
            raise SpecError(
                f"reward.{field}: a distribution needs search: random or tpe "
                "(grid search takes lists)"
            )


def excluded(spec: SweepSpec, reward: dict[str, Any]) -> bool:
    """Whether a canonical reward matches every field of one of the spec's `exclude` entries."""
    return any(all(reward[k] == v for k, v in entry.items()) for entry in spec.exclude)


def expand(spec: SweepSpec) -> list[TrialConfig]:
    """The grid × seeds, with combinations that are the same reward collapsed to one and the
    spec's `exclude` entries left out."""
    check_grid(spec)
    axes = [axis_values(getattr(spec.reward, f)) for f in REWARD_FIELDS]
    trials: dict[tuple[str, int], TrialConfig] = {}
    for values in itertools.product(*axes):
        reward = canonical_reward(dict(zip(REWARD_FIELDS, values)))
        if excluded(spec, reward):
            continue
        for seed in spec.seeds:
            trial = trial_for(spec, reward, seed)
            trials.setdefault(trial.key, trial)
    return list(trials.values())


def summary(spec: SweepSpec, trials: list[TrialConfig], planned: int | None) -> dict[str, Any]:
    """Counts of a sweep, as `sweeper validate` prints them: the trials enqueued first and
    how many the search plans in all."""
    configs = {t.config_id for t in trials}
    return {
        "study": spec.study,
        "task": spec.task,
        "search": spec.search,
        "configs": len(configs),
        "seeds": len(spec.seeds),
        "trials": planned,
        "total_steps": (planned or 0) * spec.train.total_timesteps,
    }
