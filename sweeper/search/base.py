"""The interface between the driver and a search policy."""

from __future__ import annotations

from typing import Any, ClassVar

from sweeper.expand import TrialConfig
from sweeper.spec import SweepSpec
from sweeper.study.store import QUEUED, Claimed, Distributions, Sampler, Study, random_sampler

Counts = dict[str, int]  # trials by lower-case state name, as `sweeper.study.store.counts` gives


class SearchPolicy:
    """How a study's trials are chosen: the only questions the driver asks about the search.

    An implementation keeps everything it decides in the store (a driver that takes over a
    study decides the same), may be asked from several drivers of one study at once, and
    sees `after_round` only once no trial is waiting or running. The base policy runs the
    trials enqueued before the run and nothing else."""

    name: ClassVar[str]
    proposes: ClassVar[bool] = False  # makes trials during the run, not only before it

    def __init__(self, spec: SweepSpec) -> None:
        self.spec = spec

    def check(self) -> None:
        """Refuse (ValueError) a spec this policy cannot search."""

    def sampler(self) -> Sampler:
        """The Optuna sampler of the study (repeated studies with other seeds sample other
        points)."""
        return random_sampler(self.spec.seeds[0])

    def distributions(self) -> Distributions:
        """The distributions of a trial's params; the same for every trial of a study."""
        return dict(QUEUED)

    def reward_of(self, params: dict[str, Any]) -> dict[str, Any]:
        """The reward a trial with these params (without the seed) trains."""
        return params

    def first_trials(self) -> list[TrialConfig]:
        """What to enqueue when the study is prepared or resumed (enqueueing is idempotent)."""
        return []

    def planned(self, first: list[TrialConfig]) -> int | None:
        """How many trials the sweep plans (None: as many as the policy decides)."""
        return self.spec.budget

    def may_ask(self, c: Counts) -> bool:
        """Whether another trial may start now."""
        return c["waiting"] > 0

    def ask(self, study: Study) -> Claimed | None:
        """A new trial when none is waiting (None: this policy only runs enqueued ones)."""
        return None

    def left(self, c: Counts) -> int:
        """Trials still to run, for progress and ETA."""
        return c["waiting"] + c["running"]

    def after_round(self, study: Study, stop_at: float | None) -> bool:
        """The study drained: True when the policy enqueued more trials to run."""
        return False


__all__ = ["Counts", "SearchPolicy"]
