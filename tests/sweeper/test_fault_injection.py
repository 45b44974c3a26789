"""Fault injection: kill workers and the driver of a 20-trial PostgreSQL sweep at random moments,
resume after each kill, until done; nothing is lost, nothing runs twice, little is retrained."""

import os
import random
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import optuna
import pytest

from sweeper.study.store import open_storage
from tests.conftest import PG, ROOT, SWEEPER, run_cli, write_spec

# starts Ray and trains: `make test-fast` leaves it out
pytestmark = [pytest.mark.slow, pytest.mark.serial]

STEPS, CHECKPOINT = 4096, 1024
MAX_KILLS = 6


def test_random_kills_of_workers_and_driver(tmp_path, ray_cluster, pg_study):
    spec = write_spec(tmp_path, study=pg_study, seeds=5, steps=STEPS, checkpoint=CHECKPOINT)
    runs = tmp_path / "runs" / pg_study
    storage = open_storage(PG)
    rng = random.Random(7)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    kills = {"worker": 0, "driver": 0}
    command = ["submit", str(spec)]
    for _ in range(40):
        driver = subprocess.Popen(
            [*SWEEPER, *command, "--storage", PG, "--address", ray_cluster, "--stale-after", "5"],
            cwd=ROOT,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        command = ["resume", pg_study]
        while driver.poll() is None:
            time.sleep(rng.uniform(2.0, 6.0))
            if driver.poll() is not None or sum(kills.values()) >= MAX_KILLS:
                continue
            if rng.random() < 0.5:
                pids = {int(p.read_text()) for p in runs.glob("*/worker.pid")}
                alive = sorted(p for p in pids if _is_ray_worker(p))
                if alive:
                    os.kill(rng.choice(alive), signal.SIGKILL)
                    kills["worker"] += 1
            else:
                driver.kill()
                kills["driver"] += 1
        _, err = driver.communicate(timeout=600)
        assert driver.returncode in (0, -signal.SIGKILL), err
        done = storage.get_all_trials(storage.get_study_id_from_name(pg_study), deepcopy=False)
        if driver.returncode == 0 and sum(t.state.name == "COMPLETE" for t in done) == 20:
            break  # else a trial failed more often than Ray retries: resume runs it again
    else:
        reasons = Counter(t.user_attrs.get("fail_reason", "")[:200] for t in done)
        raise AssertionError(f"the sweep did not finish after 40 driver runs: {dict(reasons)}")

    trials = optuna.load_study(study_name=pg_study, storage=storage).trials
    complete = [t for t in trials if t.state.name == "COMPLETE"]
    keys = [(t.user_attrs["config_id"], t.user_attrs["seed"]) for t in complete]
    retrained = sum(len(t.user_attrs["attempts"]) - 1 for t in complete)
    trained = sum(b - a for t in complete for a, b in t.user_attrs["attempts"])
    failed = [t for t in trials if t.state.name != "COMPLETE"]
    reasons = Counter(t.user_attrs.get("fail_reason", "")[:40] for t in failed)
    print(
        f"kills {kills}; trials {len(trials)} ({len(complete)} complete, "
        f"{len(trials) - len(complete)} interrupted and run again: {dict(reasons)}); "
        f"runs continued from a checkpoint {retrained}; "
        f"steps trained {trained} for a budget of {20 * STEPS}"
    )
    assert sum(kills.values()) >= 3
    status = run_cli("status", pg_study, "--storage", PG, check=True).stdout
    again = f", retried {len(failed)}" if failed else ""
    assert f"complete 20{again}" in status and "fail" not in status  # none failed for good
    assert len(complete) == 20 and len(set(keys)) == 20  # every trial complete exactly once
    for t in complete:
        art = t.user_attrs["artifacts"]
        assert Path(art["model"]).is_file() and Path(art["evaluation"]).is_file()
        assert t.user_attrs["steps"] == STEPS
    # the work lost per interruption is at most what came after the last checkpoint
    assert 20 * STEPS <= trained <= 20 * STEPS + CHECKPOINT * retrained


def _is_ray_worker(pid):
    """A live Ray worker (a PID in an old worker.pid may belong to another process by now)."""
    try:
        return b"ray" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
