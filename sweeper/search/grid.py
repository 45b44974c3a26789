"""Grid search: every combination of the spec's reward axes, with every seed."""

from __future__ import annotations

from sweeper.expand import TrialConfig, check_grid, expand
from sweeper.search.base import SearchPolicy


class GridPolicy(SearchPolicy):
    """Enqueues the whole grid first and runs it; nothing is asked."""

    name = "grid"

    def check(self) -> None:
        check_grid(self.spec)

    def first_trials(self) -> list[TrialConfig]:
        return expand(self.spec)

    def planned(self, first: list[TrialConfig]) -> int | None:
        return len(first)


__all__ = ["GridPolicy"]
