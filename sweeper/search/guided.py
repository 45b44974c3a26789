"""The paper's guidelines as a search policy: rounds that `GuidelineTuner` decides."""

from __future__ import annotations

from sweeper.autotune import GuidelineTuner
from sweeper.search.base import SearchPolicy
from sweeper.study.store import Study


class GuidelinePolicy(SearchPolicy):
    """Runs one round (a reward with every seed) at a time; when a round drains, the
    guidelines decide the next one from its results, or stop."""

    name = "guideline"
    proposes = True

    def after_round(self, study: Study, stop_at: float | None) -> bool:
        return GuidelineTuner(study, self.spec, stop_at).advance()


__all__ = ["GuidelinePolicy"]
