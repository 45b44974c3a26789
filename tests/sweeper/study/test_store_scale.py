"""The store's thin SQL (sweeper.study.sql) against Optuna's own API, on SQLite and PostgreSQL."""

import contextlib
import time

import optuna
import pytest
from optuna.trial import TrialState
from sqlalchemy import exc as sa_exc

from sweeper.expand import expand
from sweeper.spec import parse_spec
from sweeper.study import sql
from sweeper.study.lease import Lease
from sweeper.study.records import records, trial_record
from sweeper.study.storage import RetryingStorage
from sweeper.study.store import (
    counts,
    create_study,
    enqueue,
    open_storage,
    retried,
    split_failures,
    storage_of,
    study_id,
    trial_id,
)
from tests.conftest import PG


@pytest.fixture(params=["sqlite", "postgresql"])
def study(request, tmp_path):
    name = "scale" if request.param == "sqlite" else request.getfixturevalue("pg_study")
    url = f"sqlite:///{tmp_path / 's.db'}" if request.param == "sqlite" else PG
    spec = parse_spec(
        {"study": name, "task": "pointing", "reward": {"bonus_weight": [0, 1, 2]}, "seeds": [0, 1]}
    )
    s = create_study(spec, open_storage(url))
    s.spec = spec
    return s


def test_enqueue_twice_is_a_no_op_and_failed_trials_come_back(study):
    grid = expand(study.spec)
    assert enqueue(study, grid) == 6 and enqueue(study, grid + grid) == 0
    first = study.get_trials()[0]
    assert first.params["bonus_weight"] == 0.0 and first.system_attrs["fixed_params"]
    assert first.user_attrs["reward"] == grid[0].reward
    storage_of(study).set_trial_state_values(trial_id(study, 0), TrialState.RUNNING)
    storage_of(study).set_trial_state_values(trial_id(study, 0), TrialState.FAIL)
    assert enqueue(study, grid) == 1  # only the one that only ever failed
    assert counts(study) | {} == {
        "running": 0,
        "complete": 0,
        "pruned": 0,
        "fail": 1,
        "waiting": 6,
    }


def test_retried_counts_the_failed_attempts_that_ran_again_not_those_that_stand(study):
    grid = expand(study.spec)
    enqueue(study, grid)
    lease = Lease(study)
    interrupted, broken = lease.claim(), lease.claim()
    lease.give_up(interrupted.trial_id, "interrupted by the user; re-enqueued")
    assert sql.finish(storage_of(study), broken.trial_id, "FAIL", None, {}, [])
    assert counts(study)["fail"] == 2 and retried(study) == 1  # the broken one stands
    split = split_failures(counts(study), retried(study))
    assert (split["fail"], split["retried"], split["waiting"]) == (1, 1, 5)  # one re-enqueued
    assert enqueue(study, grid) == 1  # as resume does: the broken one runs again
    assert retried(study) == 2 and retried(study, 0) == 0  # no FAIL trials given: no query


def test_a_trial_is_claimed_once_and_finished_only_while_running(study):
    enqueue(study, expand(study.spec))
    storage = storage_of(study)
    tid, number, attrs = sql.claim(storage, study_id(study))
    assert number == 0 and attrs["seed"] == 0
    others = [sql.claim(storage, study_id(study)) for _ in range(6)]
    assert [o[1] for o in others[:5]] == [1, 2, 3, 4, 5] and others[5] is None
    curve = [(1024, 0.5), (2048, float("nan"))]
    assert sql.finish(storage, tid, "COMPLETE", 0.75, {"metrics": {"success_rate": 0.75}}, curve)
    assert not sql.finish(storage, tid, "FAIL", None, {"fail_reason": "late"}, [])
    t = storage.get_trial(tid)
    assert t.state == TrialState.COMPLETE and t.value == 0.75 and t.number == number
    assert t.intermediate_values == {1024: 0.5} and "fail_reason" not in t.user_attrs
    assert sql.finish(storage, others[0][0], "PRUNED", None, {"fail_reason": "pruned"}, [])
    assert records(study) == [trial_record(t) for t in study.get_trials()]


class CommitThenDrop:
    """An engine whose first transaction commits, then loses its connection."""

    def __init__(self, engine):
        self.engine, self.dialect, self.armed = engine, engine.dialect, True

    @contextlib.contextmanager
    def begin(self):
        with self.engine.begin() as conn:
            yield conn
        if self.armed:
            self.armed = False
            raise sa_exc.OperationalError("COMMIT", {}, Exception("server closed the connection"))


def test_a_finish_whose_commit_went_through_before_the_error_is_done_once(study, monkeypatch):
    enqueue(study, expand(study.spec))
    storage = storage_of(study)
    tid, _, _ = sql.claim(storage, study_id(study))
    dropping = CommitThenDrop(storage.engine)
    monkeypatch.setattr(RetryingStorage, "engine", property(lambda _: dropping))
    assert sql.finish(storage, tid, "COMPLETE", 0.5, {"metrics": {"x": 1}}, [(8, 0.25)])
    monkeypatch.undo()
    t = storage.get_trial(tid)
    assert t.state == TrialState.COMPLETE and t.value == 0.5 and t.intermediate_values == {8: 0.25}
    assert not sql.finish(storage, tid, "FAIL", None, {}, [])  # a first try: not RUNNING


def test_only_a_stale_heartbeat_lets_another_driver_take_a_trial_over(study):
    enqueue(study, expand(study.spec))
    owner, other = Lease(study, stale_after=60), Lease(study, stale_after=1.5)
    claimed = owner.claim()
    tid, number = claimed.trial_id, claimed.number
    assert other.recover() == []  # a fresh heartbeat
    time.sleep(3.2)  # SQLite's clock has whole seconds
    assert other.recover() == [number]
    assert storage_state(study, tid) == TrialState.FAIL
    retry = [t for t in study.get_trials() if t.user_attrs.get("retry_of") == number]
    assert len(retry) == 1 and retry[0].state == TrialState.WAITING
    assert not sql.finish(storage_of(study), tid, "COMPLETE", 1.0, {}, [])  # the owner comes back
    assert enqueue(study, expand(study.spec)) == 0


def storage_state(study: optuna.Study, tid: int) -> TrialState:
    return storage_of(study).get_trial(tid).state
