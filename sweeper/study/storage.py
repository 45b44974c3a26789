"""Opening an Optuna RDB storage: retries of transient database errors, SQLite in WAL mode
with serialised transactions, errors that name the database but never its password.

`RetryingStorage` is an Optuna `BaseStorage` that hands every call to a plain `RDBStorage`
(behind the trial cache Optuna puts in front of every RDB storage) and repeats it, through
tenacity (`transient_retry`), when the database fails in a way that can pass: a dropped
connection, SQLite's "database is locked", a PostgreSQL serialisation failure or deadlock.
Other errors are raised at once; after `RETRY_ATTEMPTS` tries or `GIVE_UP_AFTER_S` seconds a
`StoreError` says which operation gave up and why. The queries of `sweeper.study.sql` use the same
decorator. Nothing here subclasses or patches Optuna's classes.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Container, Sequence
from typing import Any, NoReturn

import optuna
import tenacity
from optuna.distributions import BaseDistribution
from optuna.study import StudyDirection
from optuna.trial import FrozenTrial, TrialState
from sqlalchemy import event
from sqlalchemy import exc as sa_exc
from sqlalchemy.engine import Engine, make_url

from sweeper.errors import StoreError

SQLITE_BUSY_TIMEOUT_S = 60
RETRY_ATTEMPTS = 7  # waits 0.5, 1, 2, 4, 8, 16 s: a database restart of up to ~30 s
RETRY_FIRST_WAIT_S = 0.5
GIVE_UP_AFTER_S = 150  # also bounds SQLite, whose every try may wait its busy timeout
APPLICATION_NAME = "reward-sweeper"  # how our PostgreSQL connections name themselves
log = logging.getLogger(__name__)
OPEN_ATTEMPTS = 5
# Optuna's schema revisions (alembic) that the SQL of `sweeper.study.sql` and `records` was
# written for and tested on; a storage with another revision is refused, not written
KNOWN_SCHEMAS = ("v3.2.0.a",)
# what SQLAlchemy says when two processes create a fresh database's tables at once
SCHEMA_RACE = ("UNIQUE constraint", "already exists", "database is locked")


def redact(url: str) -> str:
    """The URL with any password replaced by ***."""
    return re.sub(r"(://[^:/@]+:)[^@]*@", r"\1***@", url)


def describe_failure(url: str, exc: Exception) -> str:
    """Why a storage URL cannot be opened: host, port and database, never the password."""
    first_line = _first_line(exc)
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


def _first_line(exc: BaseException | None) -> str:
    text = str(exc) if exc is not None else ""
    return redact(text).splitlines()[0] if text else type(exc).__name__


def transient(exc: BaseException) -> bool:
    """True when an error (or what caused it: Optuna wraps SQLAlchemy's) can pass if the call
    is repeated: the connection failing, a lock or serialisation conflict (SQLAlchemy's
    OperationalError and InterfaceError), or a connection SQLAlchemy found invalidated.
    Integrity and programming errors, and Optuna's own (a finished trial, a missing study),
    are not."""
    seen: BaseException | None = exc
    while seen is not None:
        if isinstance(seen, (sa_exc.OperationalError, sa_exc.InterfaceError)):
            return True
        if isinstance(seen, sa_exc.DBAPIError) and seen.connection_invalidated:
            return True
        seen = seen.__cause__ or seen.__context__
    return False


def _log_retry(state: tenacity.RetryCallState) -> None:
    assert state.outcome is not None and state.next_action is not None
    log.warning(
        "storage %s failed (%s); retrying in %.1f s",
        getattr(state.fn, "__name__", "call"),
        _first_line(state.outcome.exception()),
        state.next_action.sleep,
    )


def _give_up(state: tenacity.RetryCallState) -> NoReturn:
    assert state.outcome is not None
    exc = state.outcome.exception()
    raise StoreError(
        f"storage {getattr(state.fn, '__name__', 'call')} failed {state.attempt_number} times "
        f"in {state.seconds_since_start or 0:.0f} s, giving up (is the database up and "
        f"reachable?): {_first_line(exc)}"
    ) from exc


transient_retry = tenacity.retry(
    retry=tenacity.retry_if_exception(transient),
    stop=tenacity.stop_after_attempt(RETRY_ATTEMPTS) | tenacity.stop_after_delay(GIVE_UP_AFTER_S),
    wait=tenacity.wait_exponential(multiplier=RETRY_FIRST_WAIT_S),
    before_sleep=_log_retry,
    retry_error_callback=_give_up,
)
"""Repeat a storage call on transient errors (exponential backoff, bounded); for calls that
are safe to repeat: reads, upserts, and writes that check first what they change."""


class RetryingStorage(optuna.storages.BaseStorage):
    """An RDB storage whose every call is repeated on transient database errors.

    Reads and attribute or value writes are safe to repeat. Two writes are not, and are
    recognised: a state change whose first try committed before its connection broke finds
    the trial finished on the retry (that counts as done); a study created so finds its name
    taken (`DuplicatedStudyError`: `sweeper.study.store.create_or_load` then loads it, as when
    another process created it at the same moment, and reports its spec missing). A retried
    `create_new_trial` whose first try committed leaves one extra RUNNING trial without a
    heartbeat, which stale recovery fails later.

    `rdb` is the RDB storage, whose `engine` `sweeper.study.sql` queries; calls go to `backend`,
    the cache that Optuna's `get_storage` puts in front of an RDB storage (it keeps finished
    trials, so a sampler's read of the study costs what the new trials cost, not the
    study)."""

    def __init__(self, rdb: optuna.storages.RDBStorage) -> None:
        self.rdb = rdb
        self.backend = optuna.storages.get_storage(rdb)

    @property
    def engine(self) -> Engine:
        return self.rdb.engine

    @transient_retry
    def create_new_study(
        self, directions: Sequence[StudyDirection], study_name: str | None = None
    ) -> int:
        return self.backend.create_new_study(directions, study_name)

    @transient_retry
    def delete_study(self, study_id: int) -> None:
        self.backend.delete_study(study_id)

    @transient_retry
    def set_study_user_attr(self, study_id: int, key: str, value: Any) -> None:
        self.backend.set_study_user_attr(study_id, key, value)

    @transient_retry
    def set_study_system_attr(self, study_id: int, key: str, value: Any) -> None:
        self.backend.set_study_system_attr(study_id, key, value)

    @transient_retry
    def get_study_id_from_name(self, study_name: str) -> int:
        return self.backend.get_study_id_from_name(study_name)

    @transient_retry
    def get_study_name_from_id(self, study_id: int) -> str:
        return self.backend.get_study_name_from_id(study_id)

    @transient_retry
    def get_study_directions(self, study_id: int) -> list[StudyDirection]:
        return self.backend.get_study_directions(study_id)

    @transient_retry
    def get_study_user_attrs(self, study_id: int) -> dict[str, Any]:
        return self.backend.get_study_user_attrs(study_id)

    @transient_retry
    def get_study_system_attrs(self, study_id: int) -> dict[str, Any]:
        return self.backend.get_study_system_attrs(study_id)

    @transient_retry
    def get_all_studies(self) -> list[Any]:  # FrozenStudy, which Optuna does not export
        return self.backend.get_all_studies()

    @transient_retry
    def create_new_trial(self, study_id: int, template_trial: FrozenTrial | None = None) -> int:
        return self.backend.create_new_trial(study_id, template_trial)

    @transient_retry
    def set_trial_param(
        self,
        trial_id: int,
        param_name: str,
        param_value_internal: float,
        distribution: BaseDistribution,
    ) -> None:
        self.backend.set_trial_param(trial_id, param_name, param_value_internal, distribution)

    @transient_retry
    def get_trial_id_from_study_id_trial_number(self, study_id: int, trial_number: int) -> int:
        return self.backend.get_trial_id_from_study_id_trial_number(study_id, trial_number)

    @transient_retry
    def get_trial_param(self, trial_id: int, param_name: str) -> float:
        return self.backend.get_trial_param(trial_id, param_name)

    def set_trial_state_values(
        self, trial_id: int, state: TrialState, values: Sequence[float] | None = None
    ) -> bool:
        tries = 0

        @transient_retry
        def set_trial_state_values() -> bool:
            nonlocal tries
            tries += 1
            try:
                return self.backend.set_trial_state_values(trial_id, state, values)
            except optuna.exceptions.UpdateFinishedTrialError:
                if tries == 1:
                    raise
                return True  # an earlier try committed before its connection broke

        return set_trial_state_values()

    @transient_retry
    def set_trial_intermediate_value(
        self, trial_id: int, step: int, intermediate_value: float
    ) -> None:
        self.backend.set_trial_intermediate_value(trial_id, step, intermediate_value)

    @transient_retry
    def set_trial_user_attr(self, trial_id: int, key: str, value: Any) -> None:
        self.backend.set_trial_user_attr(trial_id, key, value)

    @transient_retry
    def set_trial_system_attr(self, trial_id: int, key: str, value: Any) -> None:
        self.backend.set_trial_system_attr(trial_id, key, value)

    @transient_retry
    def get_trial(self, trial_id: int) -> FrozenTrial:
        return self.backend.get_trial(trial_id)

    @transient_retry
    def get_all_trials(
        self,
        study_id: int,
        deepcopy: bool = True,
        states: Container[TrialState] | None = None,
    ) -> list[FrozenTrial]:
        return self.backend.get_all_trials(study_id, deepcopy, states)

    @transient_retry
    def get_best_trial(self, study_id: int) -> FrozenTrial:
        return self.backend.get_best_trial(study_id)

    @transient_retry
    def get_trial_user_attrs(self, trial_id: int) -> dict[str, Any]:
        return self.backend.get_trial_user_attrs(trial_id)

    @transient_retry
    def get_trial_system_attrs(self, trial_id: int) -> dict[str, Any]:
        return self.backend.get_trial_system_attrs(trial_id)

    def remove_session(self) -> None:
        self.backend.remove_session()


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


def _may_open_on_retry(exc: BaseException) -> bool:
    """Two processes creating a fresh database race on its schema, or the connection dropped
    while creating or reading it."""
    return any(m in str(exc) for m in SCHEMA_RACE) or transient(exc)


def open_storage(url: str) -> RetryingStorage:
    """The storage at a URL, retrying transient errors; SQLite gets a generous busy timeout
    and serialised transactions, PostgreSQL checks pooled connections before use."""
    kwargs: dict[str, Any] = {}
    if url.startswith("sqlite"):
        # isolation_level None: the "begin" listener, not pysqlite, opens transactions
        kwargs = {"connect_args": {"timeout": SQLITE_BUSY_TIMEOUT_S, "isolation_level": None}}
    else:
        kwargs = {"pool_pre_ping": True}
        if url.startswith("postgresql"):
            kwargs["connect_args"] = {"application_name": APPLICATION_NAME}
    opening = tenacity.Retrying(
        retry=tenacity.retry_if_exception(_may_open_on_retry),
        stop=tenacity.stop_after_attempt(OPEN_ATTEMPTS),
        wait=tenacity.wait_incrementing(start=0.2, increment=0.2),
        reraise=True,
    )
    try:
        rdb = opening(optuna.storages.RDBStorage, url, engine_kwargs=kwargs)
        version = opening(rdb.get_current_version)
    except Exception as exc:
        raise StoreError(describe_failure(url, exc)) from None
    check_schema(url, version)
    if url.startswith("sqlite"):
        _serialise_sqlite(rdb)
    return RetryingStorage(rdb)


def check_schema(url: str, version: str) -> None:
    """Refuse a storage whose Optuna schema revision this sweeper's SQL does not know."""
    if version not in KNOWN_SCHEMAS:
        raise StoreError(
            f"{redact(url)}: Optuna schema {version!r} is not one the sweeper's SQL "
            f"(sweeper/study/sql.py) was written for ({', '.join(KNOWN_SCHEMAS)}); install "
            f"the Optuna of pyproject.toml (optuna {optuna.__version__} is installed), or "
            "check sql.py against the new schema and add it to KNOWN_SCHEMAS"
        )
