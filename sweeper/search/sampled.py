"""Random and TPE search: Optuna's samplers propose rewards and seeds, up to the budget."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from optuna import Study as OptunaStudy
from optuna.distributions import BaseDistribution, CategoricalDistribution, FloatDistribution
from optuna.samplers import BaseSampler, RandomSampler, TPESampler
from optuna.trial import FrozenTrial, TrialState

from sweeper.axes import Choice, LogUniform, Uniform, ZeroOrLogUniform
from sweeper.expand import REWARD_FIELDS
from sweeper.search.base import Counts, SearchPolicy
from sweeper.study.store import Claimed, Study, ask

TPE_STARTUP_TRIALS = 5
IS_ZERO = "_is_zero"
"""Suffix of the switch param of a `zero_or_loguniform` weight: `bonus_weight_is_zero` True
trains the weight 0, False the log-uniform `bonus_weight`."""


class SeededPerTrial(BaseSampler):
    """A sampler made anew for each trial, seeded from the study's seed and the trial's number.

    Optuna keeps no sampler state in the storage: a study resumed by a new process with a
    sampler seeded once would start its random sequence over and propose the first trials
    again. Seeded per trial, a resumed study proposes what an uninterrupted one would have (TPE
    reads the finished trials from the storage either way)."""

    def __init__(self, make: Callable[[int], BaseSampler], seed: int) -> None:
        self._make = make
        self._seed = seed
        self._sampler = make(seed)

    def seed_of(self, number: int) -> int:
        """The seed of trial `number` (well mixed, so that nearby studies do not overlap)."""
        return int(np.random.SeedSequence([self._seed, number]).generate_state(1)[0])

    def before_trial(self, study: OptunaStudy, trial: FrozenTrial) -> None:
        self._sampler = self._make(self.seed_of(trial.number))
        self._sampler.before_trial(study, trial)

    def infer_relative_search_space(
        self, study: OptunaStudy, trial: FrozenTrial
    ) -> dict[str, BaseDistribution]:
        return self._sampler.infer_relative_search_space(study, trial)

    def sample_relative(
        self, study: OptunaStudy, trial: FrozenTrial, search_space: dict[str, BaseDistribution]
    ) -> dict[str, Any]:
        return self._sampler.sample_relative(study, trial, search_space)

    def sample_independent(
        self,
        study: OptunaStudy,
        trial: FrozenTrial,
        param_name: str,
        param_distribution: BaseDistribution,
    ) -> Any:
        return self._sampler.sample_independent(study, trial, param_name, param_distribution)

    def after_trial(
        self,
        study: OptunaStudy,
        trial: FrozenTrial,
        state: TrialState,
        values: list[float] | None,
    ) -> None:
        self._sampler.after_trial(study, trial, state, values)


class RandomPolicy(SearchPolicy):
    """Asks the study's sampler for new trials until `budget` trials were made (failed ones
    are asked again)."""

    name = "random"
    proposes = True

    def check(self) -> None:
        if self.spec.budget is None:
            raise ValueError(f"budget: search {self.name!r} needs a number of trials")

    def make_sampler(self, seed: int) -> BaseSampler:
        return RandomSampler(seed=seed)

    def sampler(self) -> BaseSampler:
        return SeededPerTrial(self.make_sampler, self.spec.seeds[0])

    def distributions(self) -> dict[str, BaseDistribution]:
        dists: dict[str, BaseDistribution] = {}
        for field in REWARD_FIELDS:
            axis = getattr(self.spec.reward, field)
            if isinstance(axis, LogUniform):
                dists[field] = FloatDistribution(*axis.loguniform, log=True)
            elif isinstance(axis, ZeroOrLogUniform):
                dists[field + IS_ZERO] = CategoricalDistribution([True, False])
                dists[field] = FloatDistribution(*axis.zero_or_loguniform, log=True)
            elif isinstance(axis, Uniform):
                dists[field] = FloatDistribution(*axis.uniform)
            elif isinstance(axis, Choice):
                dists[field] = CategoricalDistribution(axis.choice)
            elif isinstance(axis, list):
                dists[field] = CategoricalDistribution(axis)
            else:
                dists[field] = CategoricalDistribution([axis])
        dists["seed"] = CategoricalDistribution(self.spec.seeds)
        return dists

    def reward_of(self, params: dict[str, Any]) -> dict[str, Any]:
        """A weight whose switch says zero is 0; the switches are not part of the reward."""
        reward = {k: v for k, v in params.items() if not k.endswith(IS_ZERO)}
        for field in REWARD_FIELDS:
            if params.get(field + IS_ZERO):
                reward[field] = 0.0
        return reward

    def may_ask(self, c: Counts) -> bool:
        made = sum(c.values()) - c["fail"]
        return c["waiting"] > 0 or made < (self.spec.budget or 0)

    def ask(self, study: Study) -> Claimed | None:
        return ask(study, self.distributions())

    def left(self, c: Counts) -> int:
        return max(super().left(c), (self.spec.budget or 0) - c["complete"] - c["pruned"])


class TPEPolicy(RandomPolicy):
    """As random search, with Optuna's TPE sampler after a few random trials."""

    name = "tpe"

    def make_sampler(self, seed: int) -> BaseSampler:
        startup = min(TPE_STARTUP_TRIALS, self.spec.budget or TPE_STARTUP_TRIALS)
        return TPESampler(seed=seed, n_startup_trials=startup)


__all__ = ["IS_ZERO", "RandomPolicy", "SeededPerTrial", "TPEPolicy"]
