"""The study store: one Optuna study per sweep on RDB storage (SQLite file or PostgreSQL).

The spec is saved with the study, so everything later (resume, status, results) needs only the
study name and the storage URL.
"""

from __future__ import annotations

import functools
import logging
import re
import time
from collections.abc import Callable
from typing import Any

import optuna
from optuna.distributions import BaseDistribution, CategoricalDistribution, FloatDistribution
from optuna.trial import FrozenTrial, TrialState
from sqlalchemy import event
from sqlalchemy import exc as sa_exc
from sqlalchemy.engine import make_url

from envs.rewards import DISTANCE_KINDS, EFFORT_MODELS
from sweeper import sql
from sweeper.errors import SpecError, StoreError
from sweeper.expand import REWARD_FIELDS, TrialConfig
from sweeper.spec import Choice, LogUniform, SweepSpec, Uniform, parse_spec

optuna.logging.set_verbosity(optuna.logging.WARNING)

SQLITE_BUSY_TIMEOUT_S = 60
RETRY_ATTEMPTS = 7  # waits 0.5, 1, 2, 4, 8, 16 s: a database restart of up to ~30 s
RETRY_FIRST_WAIT_S = 0.5
APPLICATION_NAME = "reward-sweeper"  # how our PostgreSQL connections name themselves
log = logging.getLogger(__name__)
WIDE = FloatDistribution(0.0, 1e9)
OPEN_ATTEMPTS = 5
# what SQLAlchemy says when two processes create a fresh database's tables at once
SCHEMA_RACE = ("UNIQUE constraint", "already exists", "database is locked")


def redact(url: str) -> str:
    """The URL with any password replaced by ***."""
    return re.sub(r"(://[^:/@]+:)[^@]*@", r"\1***@", url)


def describe_failure(url: str, exc: Exception) -> str:
    """Why a storage URL cannot be opened: host, port and database, never the password."""
    first_line = redact(str(exc)).splitlines()[0] if str(exc) else type(exc).__name__
    if password := _password(url):
        first_line = first_line.replace(password, "***")
    try:
        u = make_url(url)
    except Exception:
        return f"storage URL {redact(url)!r} is not valid: {first_line}"
    where = f"database {u.database!r}"
    if u.host:
        where = f"host {u.host}, port {u.port or 'default'}, {where}"
    return f"cannot open storage {redact(url)} ({where}): {first_line}"


def _password(url: str) -> str | None:
    try:
        return make_url(url).password
    except Exception:
        return None


def _connection_lost(exc: BaseException) -> bool:
    """True when an error (or what caused it) is the database connection failing."""
    seen: BaseException | None = exc
    while seen is not None:
        if isinstance(seen, (sa_exc.OperationalError, sa_exc.InterfaceError)):
            return True
        if isinstance(seen, sa_exc.DBAPIError) and seen.connection_invalidated:
            return True
        seen = seen.__cause__ or seen.__context__
    return False


def retrying(name: str, method: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(method)
    def call(self: optuna.storages.RDBStorage, *args: Any, **kwargs: Any) -> Any:
        for attempt in range(RETRY_ATTEMPTS):
            try:
                return method(self, *args, **kwargs)
            except optuna.exceptions.UpdateFinishedTrialError:
                # a retried state change whose first try committed before the connection broke
                if attempt > 0 and name == "set_trial_state_values":
                    return True
                raise
            except Exception as exc:
                if attempt + 1 == RETRY_ATTEMPTS or not _connection_lost(exc):
                    raise
                wait = RETRY_FIRST_WAIT_S * 2**attempt
                log.warning(
                    "storage %s failed (%s); retrying in %.1f s",
                    name,
                    redact(str(exc).splitlines()[0]),
                    wait,
                )
                time.sleep(wait)
        raise AssertionError("unreachable")

    return call


class RetryingRDBStorage(optuna.storages.RDBStorage):
    """RDB storage whose every operation is retried with exponential backoff when the database
    connection drops (a restarted server, a killed backend, a network blip). Reads and updates
    are safe to repeat; a state change that did commit before the error is recognised."""


# the storage API, plus the internals that Optuna's caching layer calls directly
_INTERNAL = ("_create_new_trial", "_set_trial_param", "_get_trials", "_get_best_trial_id")
for _name in [*dir(optuna.storages.BaseStorage), *_INTERNAL]:
    _method = getattr(optuna.storages.RDBStorage, _name, None)
    if callable(_method) and (not _name.startswith("_") or _name in _INTERNAL):
        if _name not in ("remove_session", "check_trial_is_updatable"):
            setattr(RetryingRDBStorage, _name, retrying(_name, _method))


def _serialise_sqlite(storage: optuna.storages.RDBStorage) -> None:
    """SQLite in WAL mode (a commit costs microseconds instead of an fsync; a process killed
    meanwhile loses nothing, a power cut may lose the last commits, never the database), with
    every transaction `BEGIN IMMEDIATE`: Optuna's read-then-update steps (a state change
    checks the current state first) are atomic across processes, as FOR UPDATE makes them on
    PostgreSQL. WAL needs the file on a local disk; several machines share PostgreSQL."""
    engine = storage.engine

    @event.listens_for(engine, "connect")
    def _pragmas(dbapi_conn: Any, _record: Any) -> None:
        dbapi_conn.execute("PRAGMA journal_mode=WAL")
        dbapi_conn.execute("PRAGMA synchronous=NORMAL")

    @event.listens_for(engine, "begin")
    def _begin(conn: Any) -> None:
        conn.exec_driver_sql("BEGIN IMMEDIATE")

    engine.dispose()  # connections opened before the listeners get them on reconnecting


def open_storage(url: str) -> optuna.storages.RDBStorage:
    """RDB storage for a URL, retrying dropped connections; SQLite gets a generous busy
    timeout and serialised transactions, PostgreSQL checks pooled connections before use."""
    kwargs: dict[str, Any] = {}
    if url.startswith("sqlite"):
        # isolation_level None: the "begin" listener, not pysqlite, opens transactions
        kwargs = {"connect_args": {"timeout": SQLITE_BUSY_TIMEOUT_S, "isolation_level": None}}
    else:
        kwargs = {"pool_pre_ping": True}
        if url.startswith("postgresql"):
            kwargs["connect_args"] = {"application_name": APPLICATION_NAME}
    for attempt in range(OPEN_ATTEMPTS):
        try:
            storage = RetryingRDBStorage(url, engine_kwargs=kwargs)
        except Exception as exc:
            # two processes creating a fresh database race on its schema, or the connection
            # dropped while checking it: try again
            again = any(m in str(exc) for m in SCHEMA_RACE) or _connection_lost(exc)
            if attempt + 1 < OPEN_ATTEMPTS and again:
                time.sleep(0.2 * (attempt + 1))
                continue
            raise StoreError(describe_failure(url, exc)) from None
        if url.startswith("sqlite"):
            _serialise_sqlite(storage)
        return storage
    raise AssertionError("unreachable")


def sampler_for(spec: SweepSpec) -> optuna.samplers.BaseSampler:
    seed = spec.seeds[0]  # repeated studies with other seeds sample other points
    if spec.search == "tpe":
        return optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(5, spec.budget or 5))
    return optuna.samplers.RandomSampler(seed=seed)


def pruner_for(spec: SweepSpec) -> optuna.pruners.BasePruner:
    if spec.pruner == "median":
        return optuna.pruners.MedianPruner(n_startup_trials=2)
    if spec.pruner == "hyperband":
        return optuna.pruners.HyperbandPruner(
            min_resource=spec.train.eval_every, max_resource=spec.train.total_timesteps
        )
    return optuna.pruners.NopPruner()


def study_exists(storage: optuna.storages.BaseStorage, name: str) -> bool:
    return any(s.study_name == name for s in storage.get_all_studies())


def create_study(spec: SweepSpec, storage: optuna.storages.BaseStorage) -> optuna.Study:
    study = optuna.create_study(
        study_name=spec.study,
        storage=storage,
        direction="maximize",
        sampler=sampler_for(spec),
        pruner=pruner_for(spec),
    )
    save_spec(study, spec)
    return study


def save_spec(study: optuna.Study, spec: SweepSpec) -> None:
    """Store the spec with the study (so resume needs only its name), password redacted."""
    data = spec.model_dump(mode="json")
    data["storage"] = redact(data["storage"])
    study.set_user_attr("spec", data)


def load_study(name: str, storage: optuna.storages.BaseStorage) -> tuple[optuna.Study, SweepSpec]:
    """A stored study with its spec, and the sampler and pruner the spec asks for."""
    if not study_exists(storage, name):
        names = [s.study_name for s in storage.get_all_studies()]
        from envs.errors import nearest

        raise StoreError(
            f"no study {name!r} in this storage; studies: {', '.join(names) or 'none'}"
            f"{nearest(name, names)}"
        )
    raw = optuna.load_study(study_name=name, storage=storage)
    spec = parse_spec(raw.user_attrs["spec"], f"study {name}", stored=True)
    study = optuna.load_study(
        study_name=name, storage=storage, sampler=sampler_for(spec), pruner=pruner_for(spec)
    )
    return study, spec


# the params of an enqueued (grid or guideline) trial
QUEUED: dict[str, BaseDistribution] = {
    "bonus_weight": WIDE,
    "distance_weight": WIDE,
    "effort_weight": WIDE,
    "distance_kind": CategoricalDistribution(DISTANCE_KINDS),
    "effort_model": CategoricalDistribution(EFFORT_MODELS),
    "seed": optuna.distributions.IntDistribution(-(2**31), 2**31),
}


def check_same_spec(old: SweepSpec, new: SweepSpec, extend: bool) -> None:
    """Refuse a different spec under an existing study name, unless --extend only adds to it."""
    a, b = old.model_dump(mode="json"), new.model_dump(mode="json")
    # where the study is stored is not part of the experiment
    differ = sorted(k for k in a if a[k] != b[k] and k != "storage")
    if not differ:
        return
    growable = {"reward", "seeds"}
    if extend and set(differ) <= growable:
        return
    shown = "; ".join(f"{k}: stored {a[k]!r}, file {b[k]!r}" for k in differ)
    hint = (
        "use --extend to add grid points or seeds"
        if set(differ) <= growable
        else "use a new study name (only reward axes and seeds can be extended)"
    )
    raise SpecError(f"study {new.study!r} exists with a different spec ({shown}); {hint}")


def distributions(spec: SweepSpec) -> dict[str, BaseDistribution]:
    """The distributions of a trial's params; the same for every trial of a study."""
    if spec.search in ("grid", "guideline"):
        return dict(QUEUED)
    dists: dict[str, BaseDistribution] = {}
    for field in REWARD_FIELDS:
        axis = getattr(spec.reward, field)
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
    dists["seed"] = CategoricalDistribution(spec.seeds)
    return dists


def rdb(study: optuna.Study) -> optuna.storages.RDBStorage:
    """The RDB storage under a study (Optuna wraps it in a cache)."""
    return getattr(study._storage, "_backend", study._storage)


def enqueue(study: optuna.Study, trials: list[TrialConfig], **attrs: Any) -> int:
    """Enqueue trials not yet in the study; returns how many were added.

    A trial that only ever FAILed (a worker that died more often than Ray retries, a driver
    killed while re-enqueueing it) counts as not yet in the study, so `resume` runs it again;
    one that is complete, pruned, running or waiting is never enqueued twice, also when several
    drivers enqueue at once (the check and the inserts are one transaction under the study's
    lock). `attrs` are extra user attributes of the new trials (the guideline tuner's round)."""
    rows = [
        (t.params, {"config_id": t.config_id, "seed": t.seed, "reward": t.reward, **attrs})
        for t in trials
    ]
    return len(enqueue_rows(study, rows, QUEUED))


def enqueue_rows(
    study: optuna.Study,
    rows: list[tuple[dict[str, Any], dict[str, Any]]],
    dists: dict[str, BaseDistribution],
) -> list[int]:
    """Enqueue (params, user attrs) rows in one transaction, skipping any whose (config_id,
    seed) a trial that is not FAIL already has (and repeats within `rows`). Returns the new
    trial ids."""

    def insert(storage: optuna.storages.RDBStorage) -> list[int]:
        with sql.study_lock(storage, study._study_id) as conn:
            known = sql.known_keys(conn, study._study_id)
            new = []
            for params, attrs in rows:
                k = (attrs["config_id"], int(attrs["seed"])) if "config_id" in attrs else None
                if k is None or k not in known:
                    new.append((params, attrs))
                if k is not None:
                    known.add(k)
            return sql.insert_waiting(conn, study._study_id, new, dists)

    return retrying("enqueue", insert)(rdb(study))


def key(trial: FrozenTrial) -> tuple[str, int] | None:
    attrs = trial.user_attrs
    if "config_id" in attrs:
        return (attrs["config_id"], attrs["seed"])
    return None


def counts(study: optuna.Study) -> dict[str, int]:
    """Trials by state, lower-case state names (one GROUP BY, not a read of every trial)."""
    found = retrying("counts", sql.state_counts)(rdb(study), study._study_id)
    return {s.name.lower(): found.get(s.name, 0) for s in TrialState}


def best_value(study: optuna.Study) -> float | None:
    """The best objective so far (one indexed query, not a read of every trial)."""
    try:
        return float(study.best_value)
    except ValueError:  # no trial completed yet
        return None


RECORD_ATTRS = (
    "config_id",
    "seed",
    "metrics",
    "diagnostics",
    "steps",
    "wall_s",
    "node",
    "fail_reason",
)


def trial_record(trial: FrozenTrial) -> dict[str, Any]:
    """A trial as `sweeper results --format json` prints it."""
    return record(trial.number, trial.state.name, trial.value, trial.params, trial.user_attrs)


def record(
    number: int, state: str, value: float | None, params: dict[str, Any], attrs: dict[str, Any]
) -> dict[str, Any]:
    """A trial's record from its number, state name, objective, params and user attrs."""
    return {
        "number": number,
        "state": state,
        "config_id": attrs.get("config_id"),
        "seed": attrs.get("seed"),
        "params": {k: v for k, v in params.items() if k != "seed"},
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
    rows = retrying("records", sql.study_rows)(rdb(study), study._study_id, RECORD_ATTRS)
    return [record(*row) for row in rows]
