"""Opening an Optuna RDB storage: retries of dropped connections, SQLite in WAL mode with
serialised transactions, errors that name the database but never its password."""

from __future__ import annotations

import functools
import logging
import re
import time
from collections.abc import Callable
from typing import Any

import optuna
from sqlalchemy import event
from sqlalchemy import exc as sa_exc
from sqlalchemy.engine import make_url

from sweeper.errors import StoreError

SQLITE_BUSY_TIMEOUT_S = 60
RETRY_ATTEMPTS = 7  # waits 0.5, 1, 2, 4, 8, 16 s: a database restart of up to ~30 s
RETRY_FIRST_WAIT_S = 0.5
APPLICATION_NAME = "reward-sweeper"  # how our PostgreSQL connections name themselves
log = logging.getLogger(__name__)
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
