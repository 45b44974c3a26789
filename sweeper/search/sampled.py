"""Random and TPE search: Optuna's samplers propose rewards and seeds, up to the budget."""

from __future__ import annotations

from optuna.distributions import BaseDistribution, CategoricalDistribution, FloatDistribution
from optuna.samplers import BaseSampler, TPESampler

from sweeper.expand import REWARD_FIELDS
from sweeper.search.base import Counts, SearchPolicy
from sweeper.spec import Choice, LogUniform, Uniform
from sweeper.store import Claimed, Study, ask

TPE_STARTUP_TRIALS = 5


class RandomPolicy(SearchPolicy):
    """Asks the study's sampler for new trials until `budget` trials were made (failed ones
    are asked again)."""

    name = "random"
    proposes = True

    def check(self) -> None:
        if self.spec.budget is None:
            raise ValueError(f"budget: search {self.name!r} needs a number of trials")

    def distributions(self) -> dict[str, BaseDistribution]:
        dists: dict[str, BaseDistribution] = {}
        for field in REWARD_FIELDS:
            axis = getattr(self.spec.reward, field)
            if isinstance(axis, LogUniform):
                dists[field] = FloatDistribution(*axis.loguniform, log=True)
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

    def sampler(self) -> BaseSampler:
        startup = min(TPE_STARTUP_TRIALS, self.spec.budget or TPE_STARTUP_TRIALS)
        return TPESampler(seed=self.spec.seeds[0], n_startup_trials=startup)


__all__ = ["RandomPolicy", "TPEPolicy"]
