"""`search: guideline`: rounds of trainings driven by the guideline policy, all in the store.

Each round trains one reward configuration with every seed of the spec (in parallel). The
decision that produced a round is stored in the study (user attribute `decisions`) before the
round is enqueued, so a killed driver resumes the same trace: finished rounds are read back,
never retrained.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import numpy as np

from sweeper.expand import trial_for
from sweeper.guideline import Decision, GuidelineParams, Round, best_round, decide, story
from sweeper.spec import SweepSpec
from sweeper.study.store import StoredTrial, Study, enqueue, fail_waiting, trials

DEFAULT_ROUNDS = 10


class GuidelineTuner:
    """Advances a guideline study by one decision at a time."""

    def __init__(self, study: Study, spec: SweepSpec, stop_at: float | None = None) -> None:
        self.stop_at = stop_at
        self.study = study
        self.spec = spec
        self.params = GuidelineParams(**spec.guideline.params)
        self.metric = spec.objective_metric
        self.budget = spec.budget or DEFAULT_ROUNDS * len(spec.seeds)

    def decisions(self) -> list[dict[str, Any]]:
        return list(self.study.user_attrs.get("decisions", []))

    def _round_trials(self, k: int) -> list[StoredTrial]:
        return [t for t in trials(self.study) if t.user_attrs.get("round") == k]

    def _enqueue_round(self, k: int, reward: dict[str, Any]) -> None:
        configs = [trial_for(self.spec, reward, seed) for seed in self.spec.seeds]
        enqueue(self.study, configs, round=k)

    def history(self, n: int) -> list[Round]:
        rounds = []
        for k in range(n):
            done = [t for t in self._round_trials(k) if t.state.name == "COMPLETE"]
            if not done:
                break
            rounds.append(round_of(done, self.spec.train.total_timesteps))
        return rounds

    def trained(self, k: int) -> int:
        """Trainings of the first `k` rounds: each (configuration, seed) once, so that a trial
        run again after an interruption (a new trial of the same training, continued from its
        checkpoint) does not spend the budget twice."""
        keys = {
            (t.user_attrs.get("config_id"), t.user_attrs.get("seed"))
            for i in range(k)
            for t in self._round_trials(i)
        }
        return len(keys)

    def advance(self) -> bool:
        """Decide after the last finished round; False once the procedure has stopped."""
        decisions = self.decisions()
        if decisions and decisions[-1]["guideline"] == "stop":
            return False
        k = len(decisions)
        if decisions and not self._round_trials(k - 1):  # decided, but the driver died before
            self._enqueue_round(k - 1, decisions[-1]["reward"])
            return True
        history = self.history(k)
        trained = self.trained(k)
        reached = [
            r
            for r in history
            if self.stop_at is not None and r.metrics.get(self.metric, 0.0) >= self.stop_at
        ]
        if reached:
            decision = Decision(
                k,
                "stop",
                f"{self.metric} reached the sweep's stop_at {self.stop_at}",
                reached[0].metrics,
                best={"reward": reached[0].reward},
            )
            fail_waiting(self.study, "not run: stop_at reached")
        elif len(history) < k:
            failed = self._round_trials(len(history))
            reasons = {t.user_attrs.get("fail_reason", "") for t in failed}
            decision = Decision(
                k,
                "stop",
                f"round {len(history)} produced no completed "
                f"training ({'; '.join(sorted(reasons))})",
            )
        elif trained + len(self.spec.seeds) > self.budget and k > 0:
            decision = decide(
                self.spec.task, self.metric, history, self.params, [r.reward for r in history]
            )
            if decision.guideline != "stop":
                decision = Decision(
                    k,
                    "stop",
                    f"budget of {self.budget} trainings spent",
                    decision.evidence,
                    best=best_round(history, self.metric, self.params),
                )
        elif k == 0 and self.spec.guideline.start is not None:
            start = trial_for(self.spec, self.spec.guideline.start, 0).reward
            decision = Decision(
                0, "start", "the start configuration given in the spec", reward=start
            )
        else:
            decision = decide(
                self.spec.task, self.metric, history, self.params, [r.reward for r in history]
            )
        self.study.set_user_attr("decisions", [*decisions, decision.to_dict()])
        if decision.guideline == "stop":
            return False
        self._enqueue_round(k, decision.reward)
        return True


def trace(study: Study, spec: SweepSpec) -> str | None:
    """The decision trace of a guideline study as `sweeper explain` prints it (None when it
    has no decisions)."""
    decisions = study.user_attrs.get("decisions")
    if not decisions:
        return None
    return story(decisions, spec.objective_metric, GuidelineParams(**spec.guideline.params))


def round_of(done: list[StoredTrial], total_timesteps: int) -> Round:
    """A round's results averaged over its seeds."""

    def mean_of(key: str) -> dict[str, float]:
        values: dict[str, list[float]] = defaultdict(list)
        for t in done:
            for name, v in t.user_attrs.get(key, {}).items():
                if isinstance(v, (int, float)):
                    values[name].append(float(v))
        return {name: float(np.mean(v)) for name, v in values.items()}

    steps: dict[int, list[float]] = defaultdict(list)
    for t in done:
        for step, v in t.intermediate_values.items():
            steps[int(step)].append(v)
    curve = [(s, float(np.mean(v))) for s, v in sorted(steps.items())]
    return Round(
        reward=done[0].user_attrs["reward"],
        metrics=mean_of("metrics"),
        diagnostics=mean_of("diagnostics"),
        curve=curve,
        total_timesteps=total_timesteps,
    )


__all__ = ["GuidelineTuner", "trace"]
