"""A real SQLite study written by the store's own functions, with hand-made finished trials (no
training): its spec's grid is enqueued, then each trial is asked, given the results `outcome`
returns for its reward and seed, and told, as the driver's ask/tell path does."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from optuna.trial import TrialState

from sweeper.expand import expand
from sweeper.search import policy_for
from sweeper.spec import parse_spec
from sweeper.study.store import create_study, enqueue, open_storage

Outcome = Callable[[dict[str, Any], int], dict[str, Any]]
"""(reward, seed) -> {"metrics", "diagnostics", optional "state" ("fail"), "curve"}."""


def made_study(folder: Path, spec: dict[str, Any], outcome: Outcome) -> str:
    """Create the study of `spec` in `folder/s.db`, finish every trial; the storage URL."""
    url = f"sqlite:///{folder / 's.db'}"
    parsed = parse_spec(spec, "made_study")
    policy = policy_for(parsed)
    study = create_study(parsed, open_storage(url), policy.sampler())
    configs = expand(parsed)
    enqueue(study, configs)
    dists = policy.distributions()
    for _ in configs:
        trial = study.ask(fixed_distributions=dists)
        params = dict(trial.params)
        seed = int(params.pop("seed"))
        result = outcome(params, seed)
        trial.set_user_attr("reward", params)
        if result.get("state") == "fail":
            trial.set_user_attr("fail_reason", "made to fail")
            study.tell(trial, state=TrialState.FAIL)
            continue
        trial.set_user_attr("metrics", result["metrics"])
        trial.set_user_attr("diagnostics", result.get("diagnostics", {}))
        for step, value in result.get("curve", []):
            trial.report(value, step)
        study.tell(trial, result["metrics"][parsed.objective_metric])
    return url
