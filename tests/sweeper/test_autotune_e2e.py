"""The guideline procedure end to end: real Ray, SQLite and (tiny) PPO trainings."""

import os
import signal
import subprocess
import time

import pytest

from tests.conftest import ROOT, SWEEPER, run_cli
from tests.sweeper.test_sweep_e2e import load

# starts Ray and trains: `make test-fast` leaves it out
pytestmark = pytest.mark.slow

TINY = ["--steps", "1024", "--seeds", "1"]


def decisions(db, study):
    try:
        return load(db, study).user_attrs.get("decisions", [])
    except KeyError:
        return []


def test_autotune_stops_at_budget_and_explains(tmp_path, ray_cluster):
    db = tmp_path / "a.db"
    proc = run_cli(
        "autotune",
        "--task",
        "pointing",
        "--budget",
        "2",
        *TINY,
        "--storage",
        f"sqlite:///{db}",
        "--address",
        ray_cluster,
        cwd=tmp_path,
        check=True,
    )
    trace = decisions(db, "autotune_pointing_arm")
    assert [d["guideline"] for d in trace][0] == "start" and trace[-1]["guideline"] == "stop"
    assert "budget of 2 trainings spent" in trace[-1]["action"]
    assert len(load(db, "autotune_pointing_arm").get_trials()) == 2
    assert trace[1]["reward"] != trace[0]["reward"]  # the second round changed the reward
    explained = run_cli(
        "explain", "autotune_pointing_arm", "--storage", f"sqlite:///{db}", check=True
    ).stdout
    assert "round 0: [start]" in explained and "[stop]" in explained
    assert proc.stdout.strip().endswith(explained.strip().splitlines()[-1].strip())


@pytest.mark.serial
def test_autotune_resume_after_sigkill_continues_the_same_trace(tmp_path, ray_cluster):
    db = tmp_path / "k.db"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    args = [
        *SWEEPER,
        "autotune",
        "--task",
        "pointing",
        "--budget",
        "4",
        *TINY,
        "--storage",
        f"sqlite:///{db}",
        "--address",
        ray_cluster,
    ]
    driver = subprocess.Popen(
        args, env=env, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.time() + 300
    while time.time() < deadline and driver.poll() is None:
        time.sleep(0.5)
        if len(decisions(db, "autotune_pointing_arm")) >= 2:
            break
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    before = decisions(db, "autotune_pointing_arm")
    assert 2 <= len(before) and before[-1]["guideline"] != "stop"
    done_before = {
        t.number: t.user_attrs
        for t in load(db, "autotune_pointing_arm").get_trials()
        if t.state.name == "COMPLETE"
    }
    run_cli(
        "resume",
        "autotune_pointing_arm",
        "--storage",
        f"sqlite:///{db}",
        "--address",
        ray_cluster,
        "--stale-after",
        "5",
        cwd=tmp_path,
        check=True,
    )
    after = decisions(db, "autotune_pointing_arm")
    assert after[: len(before)] == before and after[-1]["guideline"] == "stop"
    study = load(db, "autotune_pointing_arm")
    complete = [
        (t.user_attrs["round"], t.user_attrs["config_id"])
        for t in study.get_trials()
        if t.state.name == "COMPLETE"
    ]
    assert len(complete) == len(set(complete)) == len(after) - 1  # one training per round
    for number, attrs in done_before.items():
        assert study.trials[number].user_attrs == attrs  # finished rounds were not retrained
