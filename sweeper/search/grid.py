"""Grid search: every combination of the spec's reward axes, with every seed."""

from __future__ import annotations

from sweeper.axes import RewardSpace, is_distribution
from sweeper.expand import TrialConfig, expand
from sweeper.search.base import SearchPolicy


class GridPolicy(SearchPolicy):
    """Enqueues the whole grid first and runs it; nothing is asked."""

    name = "grid"

    def check(self) -> None:
        reward = self.spec.reward
        found = [f for f in RewardSpace.model_fields if is_distribution(getattr(reward, f))]
        if found:
            raise ValueError(
                f"reward.{found[0]}: a distribution needs search: random or tpe "
                "(grid search takes lists)"
            )

    def first_trials(self) -> list[TrialConfig]:
        return expand(self.spec)

    def planned(self, first: list[TrialConfig]) -> int | None:
        return len(first)


__all__ = ["GridPolicy"]
