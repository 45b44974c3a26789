"""A real SQLite study written by the sweeper's own path, with hand-made results (no
training): the driver's `prepare` creates the study and enqueues its grid, then each trial is
claimed under a driver's lease and finished with `record_result` from the outcome `outcome`
gives for its reward and seed, as a Ray worker's result is."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from sweeper.driver import prepare, record_result
from sweeper.result import TrialResult
from sweeper.spec import parse_spec
from sweeper.study.lease import Lease

Outcome = Callable[[dict[str, Any], int], dict[str, Any]]
"""(reward, seed) -> {"metrics", "diagnostics", optional "state" ("fail"), "curve"}."""


def made_result(metrics: dict[str, float], objective: str, **fields: Any) -> TrialResult:
    """A `TrialResult` of the given metrics, as a worker would send it (no files)."""
    defaults: dict[str, Any] = {
        "diagnostics": {},
        "applied_weights": {},
        "effort_coefficients": {},
        "curve": [],
        "steps": 0,
        "resumed_from": 0,
        "attempts": [],
        "wall_s": 0.0,
        "cpu_s": 0.0,
        "node": "made",
    }
    return TrialResult(objective=metrics[objective], metrics=metrics, **(defaults | fields))


def made_study(folder: Path, spec: dict[str, Any], outcome: Outcome) -> str:
    """Create the study of `spec` in `folder/s.db`, finish every trial; the storage URL."""
    url = f"sqlite:///{folder / 's.db'}"
    parsed = parse_spec({"artifacts": str(folder / "runs"), **spec}, "made_study")
    study = prepare(parsed, url)
    lease = Lease(study)
    while (claimed := lease.claim()) is not None:
        given = outcome(claimed.attrs["reward"], claimed.attrs["seed"])
        if given.get("state") == "fail":
            sent: dict[str, Any] = {"state": "fail", "reason": "made to fail"}
        else:
            result = made_result(
                given["metrics"],
                parsed.objective_metric,
                diagnostics=given.get("diagnostics", {}),
                curve=[list(point) for point in given.get("curve", [])],
            )
            sent = {"state": "complete", "result": result}
        record_result(study, parsed, claimed, sent, lease.name)
        lease.release(claimed.trial_id)
    return url
