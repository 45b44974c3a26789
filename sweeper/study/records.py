"""Trial records: a study's trials as `sweeper.results` reads them (tables, report, JSON).

A record is a plain dict (number, state, config_id, seed, params, objective, metrics,
diagnostics, ...); `records` reads every trial's in four queries over Optuna's RDB schema
(`trials`, `trial_values`, `trial_user_attributes`, `trial_params`; see `sweeper.study.sql`)
instead of loading Optuna's full trials. Part of the store layer with `sweeper.study.store`,
`sweeper.study.storage`, `sweeper.study.sql` and `sweeper.study.lease`.
"""

from __future__ import annotations

import json
import math
from typing import Any

import optuna
from optuna.distributions import BaseDistribution, json_to_distribution
from optuna.trial import FrozenTrial
from sqlalchemy import bindparam, text

from sweeper.result import RECORDED
from sweeper.study.storage import RetryingStorage, transient_retry
from sweeper.study.store import IDENTITY, storage_of, study_id

# what a record reads of a trial's user attributes: its identity, result fields, failure
RECORD_ATTRS = (*IDENTITY, *RECORDED, "fail_reason")


def trial_record(trial: FrozenTrial) -> dict[str, Any]:
    """A trial as `sweeper results --format json` prints it."""
    return record(trial.number, trial.state.name, trial.value, trial.params, trial.user_attrs)


def record(
    number: int, state: str, value: float | None, params: dict[str, Any], attrs: dict[str, Any]
) -> dict[str, Any]:
    """A trial's record from its number, state name, objective, params and user attrs; its
    params are the reward it trained (its `reward` attribute: a `zero_or_loguniform` weight
    switched to zero is 0 there, not its unused sampled value) once it has one."""
    reward = attrs.get("reward")
    if not isinstance(reward, dict):
        reward = {k: v for k, v in params.items() if k != "seed"}
    return {
        "number": number,
        "state": state,
        "config_id": attrs.get("config_id"),
        "seed": attrs.get("seed"),
        "params": dict(reward),
        "objective": value,
        "metrics": attrs.get("metrics", {}),
        "diagnostics": attrs.get("diagnostics", {}),
        "steps": attrs.get("steps"),
        "wall_s": attrs.get("wall_s"),
        "node": attrs.get("node"),
        # a trial taken over while it still finished may carry the reason: not a failure
        "fail_reason": attrs.get("fail_reason") if state != "COMPLETE" else None,
    }


def records(study: optuna.Study) -> list[dict[str, Any]]:
    """Every trial's record, read with a few queries (not Optuna's full trials)."""
    rows = study_rows(storage_of(study), study_id(study), RECORD_ATTRS)
    return [record(*row) for row in rows]


Row = tuple[int, str, float | None, dict[str, Any], dict[str, Any]]


@transient_retry
def study_rows(storage: RetryingStorage, study_id: int, attr_keys: tuple[str, ...]) -> list[Row]:
    """Every trial of a study as (number, state, objective, params, user attrs among
    `attr_keys`), in four reads instead of Optuna's full FrozenTrials."""
    where = "JOIN trials t ON t.trial_id = x.trial_id WHERE t.study_id = :s"
    with storage.engine.connect() as conn:
        trials = conn.execute(
            text("SELECT trial_id, number, state FROM trials WHERE study_id = :s ORDER BY number"),
            {"s": study_id},
        ).all()
        values = conn.execute(
            text(
                f"SELECT x.trial_id, x.value, x.value_type FROM trial_values x {where} "
                "AND x.objective = 0"
            ),
            {"s": study_id},
        ).all()
        attrs = conn.execute(
            text(
                f'SELECT x.trial_id, x."key", x.value_json FROM trial_user_attributes x {where} '
                'AND x."key" IN :keys'
            ).bindparams(bindparam("keys", expanding=True)),
            {"s": study_id, "keys": list(attr_keys)},
        ).all()
        params = conn.execute(
            text(
                f"SELECT x.trial_id, x.param_name, x.param_value, x.distribution_json "
                f"FROM trial_params x {where}"
            ),
            {"s": study_id},
        ).all()
    value_of = {tid: _stored_value(v, str(getattr(vt, "name", vt))) for tid, v, vt in values}
    attrs_of: dict[int, dict[str, Any]] = {}
    for tid, key, value_json in attrs:
        attrs_of.setdefault(tid, {})[key] = json.loads(value_json)
    dists: dict[str, BaseDistribution] = {}
    params_of: dict[int, dict[str, Any]] = {}
    for tid, name, internal, dist_json in params:
        dist = dists.get(dist_json) or dists.setdefault(dist_json, json_to_distribution(dist_json))
        params_of.setdefault(tid, {})[name] = dist.to_external_repr(internal)
    return [
        (
            int(n),
            str(getattr(st, "name", st)),
            value_of.get(tid),
            params_of.get(tid, {}),
            attrs_of.get(tid, {}),
        )
        for tid, n, st in trials
    ]


def _stored_value(value: float | None, value_type: str) -> float:
    return {"INF_POS": math.inf, "INF_NEG": -math.inf}.get(value_type, value)  # type: ignore
