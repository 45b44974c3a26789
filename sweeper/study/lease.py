"""Trial leases in the store, so that several drivers can drain one study together.

A driver claims a waiting trial with one conditional UPDATE (only one driver can win it) and
gives it a heartbeat in the store; a thread renews the heartbeats of every trial it holds every
few seconds. Recovery fails and re-enqueues only trials whose heartbeat is older than
`stale_after` seconds (by the database's clock), again with a conditional UPDATE, so a live
driver's trials are never failed and a killed driver's trials are taken over after the timeout.
Each driver also keeps a record (host, pid, last heartbeat, trials held) in the study's system
attributes, which `sweeper status` shows.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
import uuid
from typing import Any

import optuna

from sweeper.study import sql
from sweeper.study.store import IDENTITY, Claimed, enqueue_rows, finish, storage_of, study_id

DEFAULT_STALE_AFTER_S = 60.0
DRIVER_PREFIX = "sweeper:driver:"
log = logging.getLogger(__name__)


def heartbeat_interval(stale_after: float) -> float:
    """How often heartbeats are renewed: several times within `stale_after`, at most 5 s."""
    return max(0.2, min(5.0, stale_after / 6))


def identity(attrs: dict[str, Any]) -> dict[str, Any]:
    """The user attributes that identify a trial (kept when it is enqueued again)."""
    return {k: attrs[k] for k in (*IDENTITY, "round") if k in attrs}


def requeue(study: optuna.Study, trial: optuna.trial.FrozenTrial) -> None:
    """Enqueue a failed trial's params again (a no-op if its config and seed already have a
    trial that is not FAIL); it continues from its checkpoint."""
    if trial.params:  # else `ask` made it and died before its params: the budget asks again
        attrs = identity(trial.user_attrs) | {"retry_of": trial.number}
        enqueue_rows(study, [(trial.params, attrs)], trial.distributions)


class Lease:
    """One driver's trials in a study: claims, heartbeats, its record, stale recovery."""

    def __init__(self, study: optuna.Study, stale_after: float = DEFAULT_STALE_AFTER_S) -> None:
        if stale_after <= 0:
            raise ValueError(f"--stale-after must be positive, got {stale_after}")
        self.study = study
        self.storage = storage_of(study)
        self.stale_after = stale_after
        self.interval = heartbeat_interval(stale_after)
        self.host, self.pid = socket.gethostname(), os.getpid()
        self.name = f"{self.host}:{self.pid}"  # recorded with the trials it ran
        self.key = f"{DRIVER_PREFIX}{self.name}:{uuid.uuid4().hex[:6]}"
        self.held: dict[int, int] = {}  # trial id -> number
        self.started = time.time()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        """Record this driver and renew its heartbeats in a thread until `stop`."""
        self._record()
        self._thread = threading.Thread(target=self._beat, name="sweeper-heartbeat", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=30)
        self._record(ended="stopped")

    def claim(self) -> Claimed | None:
        """Claim the first waiting trial and hold it; None when none is waiting."""
        got = sql.claim(self.storage, study_id(self.study))
        if got is None:
            return None
        self.hold(got[0], got[1])
        return Claimed(*got)

    def hold(self, trial_id: int, number: int, new: bool = False) -> None:
        """Count a trial as held; `new`: one `ask` created, which has no heartbeat yet."""
        if new:
            sql.start_heartbeat(self.storage, trial_id)
        with self._lock:
            self.held[trial_id] = number

    def release(self, trial_id: int) -> None:
        with self._lock:
            self.held.pop(trial_id, None)

    def give_up(self, trial_id: int, reason: str) -> None:
        """Fail a held trial with `reason`, re-enqueue it (it continues from its checkpoint)
        and release it."""
        if finish(self.study, trial_id, "FAIL", attrs={"fail_reason": reason}):
            requeue(self.study, self.storage.get_trial(trial_id))
        self.release(trial_id)

    def recover(self) -> list[int]:
        """Fail and re-enqueue the study's trials whose heartbeat is older than stale_after;
        returns the numbers of those this driver took over."""
        sid = study_id(self.study)
        reason = (
            f"its driver sent no heartbeat for {self.stale_after:g} s (--stale-after); re-enqueued"
        )
        taken = []
        for tid in sql.stale_running(self.storage, sid, self.stale_after):
            if sql.fail_if_stale(self.storage, tid, self.stale_after, reason):
                trial = self.storage.get_trial(tid)
                requeue(self.study, trial)
                taken.append(trial.number)
        if taken:
            log.warning("took over stale trials %s", taken)
            self._end_stale_drivers()
        return taken

    def _beat(self) -> None:
        while not self._stop.wait(self.interval):
            try:
                with self._lock:
                    ids = list(self.held)
                sql.renew(self.storage, ids)
                self._record()
            except Exception as exc:  # the next beat tries again; stale_after allows several
                log.warning("heartbeat failed: %s", str(exc).splitlines()[0])

    def _record(self, ended: str | None = None) -> None:
        with self._lock:
            numbers = sorted(self.held.values())
        self.storage.set_study_system_attr(
            study_id(self.study),
            self.key,
            {
                "host": self.host,
                "pid": self.pid,
                "started": self.started,
                "heartbeat": time.time(),
                "stale_after": self.stale_after,
                "trials": numbers,
                "ended": ended,
            },
        )

    def _end_stale_drivers(self) -> None:
        """Mark the records of drivers that stopped sending heartbeats as ended."""
        for key, rec in drivers(self.study).items():
            if key != self.key and time.time() - rec["heartbeat"] > self.stale_after:
                rec = rec | {"ended": "no heartbeat: presumed dead, its trials taken over"}
                self.storage.set_study_system_attr(study_id(self.study), key, rec)


def drivers(study: optuna.Study, live_only: bool = True) -> dict[str, dict[str, Any]]:
    """The drivers recorded in a study (by default those that have not ended)."""
    attrs = storage_of(study).get_study_system_attrs(study_id(study))
    return {
        k: v
        for k, v in attrs.items()
        if k.startswith(DRIVER_PREFIX) and not (live_only and v.get("ended"))
    }


def describe_drivers(study: optuna.Study) -> list[str]:
    """One line per live driver of a study: host, pid, last heartbeat, trials held."""
    lines = []
    for rec in sorted(drivers(study).values(), key=lambda r: r["started"]):
        age = time.time() - rec["heartbeat"]
        late = " (late: presumed dead)" if age > rec["stale_after"] else ""
        held = rec["trials"]
        shown = ", ".join(map(str, held[:10])) + (", ..." if len(held) > 10 else "")
        lines.append(
            f"driver {rec['host']} pid {rec['pid']}: last heartbeat {age:.0f} s ago{late}, "
            f"holds {len(held)} trial(s)" + (f" ({shown})" if held else "")
        )
    return lines


__all__ = [
    "DEFAULT_STALE_AFTER_S",
    "Lease",
    "describe_drivers",
    "drivers",
    "identity",
    "requeue",
]
