"""Thin SQL over Optuna's RDB schema, where Optuna's API would read the whole study.

Optuna's `study.ask()`, `get_trials()` and `enqueue_trial()` load every trial of a study (or
every waiting one) per call, so a driver's cost per trial grew with the study. These queries
touch only the rows they need. Tables and columns used (Optuna's schema, unchanged since 3.0):
`studies(study_id)`, `trials(trial_id, number, study_id, state, datetime_start,
datetime_complete)`, `trial_params(trial_id, param_name, param_value, distribution_json)`,
`trial_user_attributes` and `trial_system_attributes(trial_id, key, value_json)`,
`trial_values(trial_id, objective, value, value_type)`, `trial_heartbeats(trial_id, heartbeat)`.
States are stored by name ('WAITING', 'RUNNING', ...). Writes keep Optuna's invariants: a trial's
number is the count of the study's trials before it, and trials are created while holding the
study's row lock, as Optuna does (on SQLite every transaction is `BEGIN IMMEDIATE`).

Reads, and writes that check what they change, are repeated on transient database errors
(`transient_retry`; `finish` recognises its own earlier commit). `study_lock`, `known_keys`
and `insert_waiting` are steps of one transaction, which the caller repeats as a whole.
The read of every trial's record (`study_rows`) is in `sweeper.study.records`.
"""

from __future__ import annotations

import contextlib
import json
import math
from collections.abc import Iterator
from datetime import datetime, timedelta
from typing import Any

from optuna.distributions import BaseDistribution, distribution_to_json
from sqlalchemy import DateTime, bindparam, text
from sqlalchemy.engine import Connection

from sweeper.study.storage import RetryingStorage, transient_retry

Storage = RetryingStorage
Key = tuple[str, int]


@contextlib.contextmanager
def study_lock(storage: Storage, study_id: int) -> Iterator[Connection]:
    """A transaction holding the study's row lock (the one Optuna takes to create trials)."""
    with storage.engine.begin() as conn:
        if conn.dialect.name != "sqlite":  # SQLite: BEGIN IMMEDIATE already serialises
            conn.execute(
                text("SELECT study_id FROM studies WHERE study_id = :s FOR UPDATE"),
                {"s": study_id},
            )
        yield conn


@transient_retry
def state_counts(storage: Storage, study_id: int) -> dict[str, int]:
    """Trials of a study by state name (upper case), from one GROUP BY."""
    with storage.engine.connect() as conn:
        rows = conn.execute(
            text("SELECT state, COUNT(*) FROM trials WHERE study_id = :s GROUP BY state"),
            {"s": study_id},
        )
        return {str(getattr(state, "name", state)): int(n) for state, n in rows}


@transient_retry
def retried_failures(storage: Storage, study_id: int) -> int:
    """FAIL trials whose config and seed a later trial of the study has: attempts that ran
    again (an interrupted or stale trial re-enqueued, one `resume` ran again), not failures
    that stand (one read of two attrs per trial)."""
    with storage.engine.connect() as conn:
        rows = conn.execute(
            text(
                "SELECT t.number, t.state, c.value_json, s.value_json FROM trials t "
                "JOIN trial_user_attributes c ON c.trial_id = t.trial_id "
                "AND c.\"key\" = 'config_id' "
                "JOIN trial_user_attributes s ON s.trial_id = t.trial_id AND s.\"key\" = 'seed' "
                "WHERE t.study_id = :s"
            ),
            {"s": study_id},
        ).all()
    last: dict[Key, int] = {}
    failed: list[tuple[Key, int]] = []
    for number, state, c, s in rows:
        key = (json.loads(c), int(json.loads(s)))
        last[key] = max(last.get(key, number), number)
        if getattr(state, "name", state) == "FAIL":
            failed.append((key, number))
    return sum(last[key] > number for key, number in failed)


def known_keys(conn: Connection, study_id: int) -> set[Key]:
    """(config_id, seed) of the study's trials that are not FAIL (one read of two attrs)."""
    rows = conn.execute(
        text(
            "SELECT c.value_json, s.value_json FROM trials t "
            "JOIN trial_user_attributes c ON c.trial_id = t.trial_id AND c.\"key\" = 'config_id' "
            "JOIN trial_user_attributes s ON s.trial_id = t.trial_id AND s.\"key\" = 'seed' "
            "WHERE t.study_id = :s AND t.state <> 'FAIL'"
        ),
        {"s": study_id},
    )
    return {(json.loads(c), int(json.loads(s))) for c, s in rows}


def insert_waiting(
    conn: Connection,
    study_id: int,
    trials: list[tuple[dict[str, Any], dict[str, Any]]],
    dists: dict[str, BaseDistribution],
) -> list[int]:
    """Add waiting trials (params, user attrs) in one transaction, as `enqueue_trial` would
    (params fixed in `fixed_params`), with their params already set. Returns their ids."""
    if not trials:
        return []
    base = conn.execute(
        text("SELECT COUNT(*) FROM trials WHERE study_id = :s"), {"s": study_id}
    ).scalar_one()
    before = conn.execute(text("SELECT COALESCE(MAX(trial_id), 0) FROM trials")).scalar_one()
    conn.execute(
        text(
            "INSERT INTO trials (number, study_id, state, datetime_start, datetime_complete) "
            "VALUES (:n, :s, 'WAITING', NULL, NULL)"
        ),
        [{"n": base + i, "s": study_id} for i in range(len(trials))],
    )
    rows = conn.execute(
        text("SELECT trial_id, number FROM trials WHERE study_id = :s AND trial_id > :b"),
        {"s": study_id, "b": before},
    )
    ids = [tid for tid, _ in sorted(rows, key=lambda r: r[1])]
    if len(ids) != len(trials):
        raise RuntimeError(f"inserted {len(trials)} trials but found {len(ids)}")
    system, user, params = [], [], []
    for tid, (values, attrs) in zip(ids, trials):
        system.append({"t": tid, "k": "fixed_params", "v": json.dumps(values)})
        user.extend({"t": tid, "k": k, "v": json.dumps(v)} for k, v in attrs.items())
        params.extend(
            {
                "t": tid,
                "k": name,
                "v": dists[name].to_internal_repr(value),
                "d": distribution_to_json(dists[name]),
            }
            for name, value in values.items()
        )
    for table in ("trial_system_attributes", "trial_user_attributes"):
        rows_of = system if table == "trial_system_attributes" else user
        if rows_of:
            conn.execute(
                text(f'INSERT INTO {table} (trial_id, "key", value_json) VALUES (:t, :k, :v)'),
                rows_of,
            )
    if params:
        conn.execute(
            text(
                "INSERT INTO trial_params (trial_id, param_name, param_value, distribution_json)"
                " VALUES (:t, :k, :v, :d)"
            ),
            params,
        )
    return ids


def _stale(dialect: str) -> str:
    """SQL true for a RUNNING trial `t` (joined to its heartbeat `h`) whose heartbeat is older
    than :secs seconds by the database's clock; a trial without one (created by `ask`, or by
    a driver of an older version) by its start time on the clock of the driver (:cutoff)."""
    ago = (
        "datetime('now', :neg)"
        if dialect == "sqlite"
        else "(CURRENT_TIMESTAMP - make_interval(secs => :secs))"
    )
    return (
        f"((h.heartbeat IS NOT NULL AND h.heartbeat < {ago}) "
        "OR (h.heartbeat IS NULL AND t.datetime_start < :cutoff))"
    )


def _stale_params(stale_after: float) -> dict[str, Any]:
    return {
        "neg": f"-{stale_after:.3f} seconds",
        "secs": stale_after,
        "cutoff": datetime.now() - timedelta(seconds=stale_after),
    }


@transient_retry
def stale_running(storage: Storage, study_id: int, stale_after: float) -> list[int]:
    """The study's RUNNING trials whose heartbeat is older than `stale_after` seconds."""
    with storage.engine.connect() as conn:
        query = text(
            "SELECT t.trial_id FROM trials t "
            "LEFT JOIN trial_heartbeats h ON h.trial_id = t.trial_id "
            f"WHERE t.study_id = :s AND t.state = 'RUNNING' AND {_stale(conn.dialect.name)}"
        ).bindparams(bindparam("cutoff", type_=DateTime))
        rows = conn.execute(query, {"s": study_id, **_stale_params(stale_after)})
        return [int(r[0]) for r in rows]


def _beat(conn: Connection, trial_id: int) -> None:
    conn.execute(
        text(
            "INSERT INTO trial_heartbeats (trial_id, heartbeat) VALUES (:t, CURRENT_TIMESTAMP) "
            "ON CONFLICT (trial_id) DO UPDATE SET heartbeat = CURRENT_TIMESTAMP"
        ),
        {"t": trial_id},
    )


def _set_attrs(conn: Connection, trial_id: int, attrs: dict[str, Any]) -> None:
    """Upsert a trial's user attributes (one statement)."""
    conn.execute(
        text(
            'INSERT INTO trial_user_attributes (trial_id, "key", value_json) VALUES (:t, :k, :v) '
            'ON CONFLICT (trial_id, "key") DO UPDATE SET value_json = excluded.value_json'
        ),
        [{"t": trial_id, "k": k, "v": json.dumps(v)} for k, v in attrs.items()],
    )


@transient_retry
def claim(storage: Storage, study_id: int) -> tuple[int, int, dict[str, Any]] | None:
    """Move the study's first WAITING trial to RUNNING with a fresh heartbeat, in one
    transaction; returns its id, number and user attributes, or None when none is waiting.
    One conditional UPDATE decides (PostgreSQL skips rows another driver is claiming). A
    retry after a commit whose answer was lost claims the next trial; the first one, held by
    no driver, is taken over once its heartbeat is stale."""
    now = bindparam("now", type_=DateTime)
    with storage.engine.begin() as conn:
        skip = "" if conn.dialect.name == "sqlite" else " FOR UPDATE SKIP LOCKED"
        got = conn.execute(
            text(
                "UPDATE trials SET state = 'RUNNING', datetime_start = :now "
                "WHERE trial_id = (SELECT trial_id FROM trials WHERE study_id = :s "
                f"AND state = 'WAITING' ORDER BY number LIMIT 1{skip}) AND state = 'WAITING' "
                "RETURNING trial_id, number"
            ).bindparams(now),
            {"s": study_id, "now": datetime.now()},
        ).first()
        if got is None:
            return None
        trial_id, number = int(got[0]), int(got[1])
        _beat(conn, trial_id)
        rows = conn.execute(
            text('SELECT "key", value_json FROM trial_user_attributes WHERE trial_id = :t'),
            {"t": trial_id},
        )
        return trial_id, number, {k: json.loads(v) for k, v in rows}


FINISHED = {"COMPLETE", "PRUNED", "FAIL"}


def _value_type(value: float) -> str:
    return {math.inf: "INF_POS", -math.inf: "INF_NEG"}.get(value, "FINITE")


def finish(
    storage: Storage,
    trial_id: int,
    state: str,
    value: float | None,
    attrs: dict[str, Any],
    curve: list[tuple[int, float]],
) -> bool:
    """Write a trial's result (user attrs, curve as intermediate values, objective) and move
    it to `state`, in one transaction, only while it is RUNNING: False, and nothing written,
    when it is not (another driver took it over). What `set_user_attr`, `report` and `tell`
    do in ~15 transactions, each reading the whole trial back. Repeated on transient errors
    as Optuna's state changes are (`RetryingStorage.set_trial_state_values`): a retry that
    finds the trial already in `state` counts as done, since an earlier try committed before
    its connection broke (or, for FAIL, a driver taking it over failed it too)."""
    if state not in FINISHED:
        raise ValueError(f"state {state!r}: expected one of {sorted(FINISHED)}")
    now = bindparam("now", type_=DateTime)
    tries = 0

    @transient_retry
    def finish() -> bool:
        nonlocal tries
        tries += 1
        with storage.engine.begin() as conn:
            done = conn.execute(
                text(
                    f"UPDATE trials SET state = '{state}', datetime_complete = :now "
                    "WHERE trial_id = :t AND state = 'RUNNING'"
                ).bindparams(now),
                {"t": trial_id, "now": datetime.now()},
            )
            if done.rowcount != 1:
                return tries > 1 and _state(conn, trial_id) == state
            _write_result(conn, trial_id, value, attrs, curve)
            return True

    return finish()


def _state(conn: Connection, trial_id: int) -> str:
    got = conn.execute(text("SELECT state FROM trials WHERE trial_id = :t"), {"t": trial_id})
    return str(getattr(state := got.scalar_one(), "name", state))


def _write_result(
    conn: Connection,
    trial_id: int,
    value: float | None,
    attrs: dict[str, Any],
    curve: list[tuple[int, float]],
) -> None:
    if attrs:
        _set_attrs(conn, trial_id, attrs)
    if value is not None:
        conn.execute(
            text(
                "INSERT INTO trial_values (trial_id, objective, value, value_type) "
                "VALUES (:t, 0, :v, :vt)"
            ),
            {
                "t": trial_id,
                "v": value if math.isfinite(value) else None,
                "vt": _value_type(value),
            },
        )
    points = [(int(step), v) for step, v in curve if not math.isnan(v)]
    if points:
        conn.execute(
            text(
                "INSERT INTO trial_intermediate_values (trial_id, step, intermediate_value,"
                " intermediate_value_type) VALUES (:t, :s, :v, :vt) "
                "ON CONFLICT (trial_id, step) DO UPDATE SET intermediate_value = "
                "excluded.intermediate_value, intermediate_value_type = "
                "excluded.intermediate_value_type"
            ),
            [
                {
                    "t": trial_id,
                    "s": step,
                    "v": v if math.isfinite(v) else None,
                    "vt": _value_type(v),
                }
                for step, v in points
            ],
        )


@transient_retry
def start_heartbeat(storage: Storage, trial_id: int) -> None:
    """Give a trial that `ask` created a heartbeat row."""
    with storage.engine.begin() as conn:
        _beat(conn, trial_id)


@transient_retry
def renew(storage: Storage, trial_ids: list[int]) -> None:
    """Renew the heartbeats of these trials, in one statement."""
    if not trial_ids:
        return
    with storage.engine.begin() as conn:
        conn.execute(
            text(
                "UPDATE trial_heartbeats SET heartbeat = CURRENT_TIMESTAMP WHERE trial_id IN :ids"
            ).bindparams(bindparam("ids", expanding=True)),
            {"ids": list(trial_ids)},
        )


@transient_retry
def fail_if_stale(storage: Storage, trial_id: int, stale_after: float, reason: str) -> bool:
    """FAIL a RUNNING trial with `reason` only if its heartbeat is still stale (one
    conditional UPDATE: an owner that renewed meanwhile keeps it). True if this call failed it."""
    with storage.engine.begin() as conn:
        query = text(
            "UPDATE trials SET state = 'FAIL', datetime_complete = :now "
            "WHERE trial_id = :t AND state = 'RUNNING' AND trial_id IN ("
            "SELECT t.trial_id FROM trials t "
            "LEFT JOIN trial_heartbeats h ON h.trial_id = t.trial_id "
            f"WHERE t.trial_id = :t AND {_stale(conn.dialect.name)})"
        ).bindparams(bindparam("cutoff", type_=DateTime), bindparam("now", type_=DateTime))
        params = {"t": trial_id, "now": datetime.now(), **_stale_params(stale_after)}
        if conn.execute(query, params).rowcount != 1:
            return False
        _set_attrs(conn, trial_id, {"fail_reason": reason})
        return True


__all__ = [
    "claim",
    "fail_if_stale",
    "finish",
    "renew",
    "stale_running",
    "start_heartbeat",
    "insert_waiting",
    "known_keys",
    "retried_failures",
    "state_counts",
    "study_lock",
]
