"""Several drivers on one study: leases and heartbeats in the store (real Ray, SQLite and
PostgreSQL, tiny PPO trainings)."""

import os
import signal
import subprocess
import time
from collections import Counter

import optuna
import pytest

from sweeper.study.store import open_storage
from tests.conftest import PG, ROOT, SWEEPER, run_cli, write_spec

# starts Ray and trains: `make test-fast` leaves it out
pytestmark = [pytest.mark.slow, pytest.mark.serial]

STEPS, CHECKPOINT = 2048, 1024
STALE_AFTER = "6"


def start_driver(tmp_path, name, *args):
    """A `sweeper` driver process (its output in tmp_path/NAME.log)."""
    log = open(tmp_path / f"{name}.log", "w")
    return subprocess.Popen(
        [*SWEEPER, *map(str, args), "--stale-after", STALE_AFTER, "--max-parallel", "1"],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        stdout=log,
        stderr=subprocess.STDOUT,
    )


def trials_of(url, study):
    try:
        return optuna.load_study(study_name=study, storage=open_storage(url)).get_trials()
    except KeyError:  # not created yet
        return []


def wait_until(condition, timeout=240, what="condition"):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return
        time.sleep(0.5)
    raise AssertionError(f"timed out waiting for {what}")


def complete_once(trials, n):
    keys = [
        (t.user_attrs["config_id"], t.user_attrs["seed"])
        for t in trials
        if t.state.name == "COMPLETE"
    ]
    assert len(keys) == len(set(keys)) == n, Counter(keys)


@pytest.fixture(params=["sqlite", "postgresql"])
def storage(request, tmp_path):
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'd.db'}", "side"
    return PG, request.getfixturevalue("pg_study")


def test_two_drivers_20_s_apart_each_trial_complete_once(tmp_path, ray_cluster, storage):
    url, study = storage
    spec = write_spec(tmp_path, study=study, seeds=4, steps=8 * STEPS, checkpoint=CHECKPOINT)
    first = start_driver(
        tmp_path, "first", "submit", spec, "--storage", url, "--address", ray_cluster
    )
    # the second comes once the first runs trials (a fixed 20 s let an idle machine's first
    # driver finish all 16 before the second started)
    wait_until(
        lambda: any(t.state.name == "RUNNING" for t in trials_of(url, study)), what="a trial"
    )
    second = start_driver(
        tmp_path, "second", "resume", study, "--storage", url, "--address", ray_cluster
    )
    status = ""
    while second.poll() is None and first.poll() is None:  # both alive: status shows both
        status = run_cli("status", study, "--storage", url, check=True).stdout
        if status.count("driver ") == 2:
            break
        time.sleep(1)
    assert first.wait(timeout=600) == 0, (tmp_path / "first.log").read_text()
    assert second.wait(timeout=600) == 0, (tmp_path / "second.log").read_text()
    trials = trials_of(url, study)
    complete_once(trials, 16)
    assert [t for t in trials if t.state.name != "COMPLETE"] == []  # nothing failed or rerun
    by = Counter(t.user_attrs["driver"] for t in trials)
    assert len(by) == 2, by  # both drivers ran trials
    assert status.count("driver ") == 2 and "last heartbeat" in status, status


def test_killed_driver_s_trials_are_taken_over_after_the_timeout(tmp_path, ray_cluster):
    url, study = f"sqlite:///{tmp_path / 'k.db'}", "killed"
    # trials 8x longer than STEPS: at 2,048 steps (0.6 s a trial) an idle machine's victim
    # finished all 8 before the other driver ran one beside it
    steps = 8 * STEPS
    spec = write_spec(tmp_path, study=study, seeds=2, steps=steps, checkpoint=CHECKPOINT)
    victim = start_driver(
        tmp_path, "victim", "submit", spec, "--storage", url, "--address", ray_cluster
    )
    wait_until(
        lambda: any(t.state.name == "RUNNING" for t in trials_of(url, study)), what="a trial"
    )
    other = start_driver(
        tmp_path, "other", "resume", study, "--storage", url, "--address", ray_cluster
    )
    wait_until(
        lambda: sum(t.state.name == "RUNNING" for t in trials_of(url, study)) == 2,
        what="two running trials",
    )
    held = {t.number for t in trials_of(url, study) if t.state.name == "RUNNING"}
    victim.send_signal(signal.SIGKILL)
    victim.wait()
    killed_at = time.time()
    assert other.wait(timeout=600) == 0, (tmp_path / "other.log").read_text()
    trials = trials_of(url, study)
    complete_once(trials, 8)
    failed = [t for t in trials if t.state.name == "FAIL"]
    assert len(failed) == 1 and failed[0].number in held, [
        (t.number, t.user_attrs) for t in failed
    ]
    assert "--stale-after" in failed[0].user_attrs["fail_reason"]
    retry = [t for t in trials if t.user_attrs.get("retry_of") == failed[0].number]
    assert len(retry) == 1 and retry[0].state.name == "COMPLETE"
    assert retry[0].datetime_start.timestamp() >= killed_at + float(STALE_AFTER) - 2
    for t in trials:  # the work lost to the kill is at most one checkpoint interval
        if t.state.name == "COMPLETE":
            trained = sum(b - a for a, b in t.user_attrs["attempts"])
            assert trained <= steps + CHECKPOINT, t.user_attrs["attempts"]
