"""End-to-end sweeps: real Ray, real SQLite, real (tiny) PPO training."""

import csv
import io
import json
import os
import signal
import subprocess
import time

import optuna
import pytest

from envs.models import ARM_EFFORT
from sweeper.study.store import open_storage
from sweeper.tasks import RAY_MAX_RETRIES
from tests.conftest import ROOT, SWEEPER, run_cli, write_spec

# starts Ray and trains: `make test-fast` leaves it out
pytestmark = pytest.mark.slow


def load(db, study):
    return optuna.load_study(study_name=study, storage=open_storage(f"sqlite:///{db}"))


def results_json(db, study, *args):
    """`sweeper results STUDY --format json [args]` on the test's SQLite store, parsed."""
    proc = run_cli(
        "results", study, "--storage", f"sqlite:///{db}", "--format", "json", *args, check=True
    )
    return json.loads(proc.stdout)


def trial_states(db, study):
    """States of the study's trials, [] while the driver has not created it yet."""
    try:
        return [t.state.name for t in load(db, study).get_trials()]
    except KeyError:
        return []


def test_four_trial_sweep_and_results_match_the_store(tmp_path):
    db = tmp_path / "s.db"
    path = write_spec(tmp_path, study="four")
    proc = run_cli("submit", path, "--storage", f"sqlite:///{db}", check=True)
    assert "4 complete" in proc.stdout
    # stderr is a pipe here, as a nohup log is: progress comes as plain lines, one per change
    progress = [line for line in proc.stderr.splitlines() if " trials " in line]
    assert progress and "trials 4/4 done  running 0  failed 0" in progress[-1], proc.stderr
    counts = [line.split(" trials ")[1].split("  ETA")[0] for line in progress]
    assert len(counts) == len(set(counts)), proc.stderr
    study = load(db, "four")
    trials = study.get_trials()
    assert [t.state.name for t in trials] == ["COMPLETE"] * 4
    for t in trials:
        attrs = t.user_attrs
        assert attrs["steps"] >= 1024 and attrs["wall_s"] > 0 and attrs["node"]
        assert attrs["applied_weights"] == {
            "bonus": t.params["bonus_weight"],
            "distance": t.params["distance_weight"],
            "effort": t.params["effort_weight"],
        }
        assert attrs["effort_coefficients"] == ARM_EFFORT.to_dict()
        assert set(t.intermediate_values) == {1024}
        assert os.path.exists(attrs["artifacts"]["model"])
        assert "success_rate" in attrs["metrics"] and "tremor" in attrs["diagnostics"]
    out = results_json(db, "four")
    assert out["study"] == "four"
    by_number = {t.number: t for t in trials}
    for row in out["trials"]:
        t = by_number[row["number"]]
        assert row["state"] == "COMPLETE" and row["seed"] == t.user_attrs["seed"]
        assert row["metrics"] == t.user_attrs["metrics"]
        assert row["params"] == {k: v for k, v in t.params.items() if k != "seed"}
    grouped = results_json(db, "four", "--by-config")
    assert len(grouped["configs"]) == 4
    assert all(
        c["n_seeds"] == 1 and "sem" in c["metrics"]["success_rate"] for c in grouped["configs"]
    )
    table = run_cli(
        "results",
        "four",
        "--storage",
        f"sqlite:///{db}",
        "--format",
        "csv",
        "--by-config",
        check=True,
    )
    rows = list(csv.DictReader(io.StringIO(table.stdout)))  # numbers, not "mean ± sem" text
    assert len(rows) == 4
    assert all(float(r["success_rate_mean"]) >= 0 for r in rows)
    assert all(r["success_rate_sem"] == "" for r in rows)  # one seed each: undefined
    filtered = results_json(db, "four", "--where", "bonus_weight > 1")
    assert len(filtered["trials"]) == 2
    # the same spec again: nothing new to run; a changed spec is refused with the difference
    again = run_cli("submit", path, "--storage", f"sqlite:///{db}", check=True)
    assert "4 complete" in again.stdout and len(load(db, "four").get_trials()) == 4
    path.write_text(path.read_text().replace("seeds: 1", "seeds: 2"))
    refused = run_cli("submit", path, "--storage", f"sqlite:///{db}")
    assert refused.returncode == 2 and "--extend" in refused.stderr


@pytest.mark.serial
def test_resume_after_sigkill_completes_each_trial_once(tmp_path, ray_cluster):
    db = tmp_path / "r.db"
    path = write_spec(tmp_path, study="crash", seeds=2, steps=4096)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    log = open(tmp_path / "driver.log", "w")
    driver = subprocess.Popen(
        [
            *SWEEPER,
            "submit",
            str(path),
            "--storage",
            f"sqlite:///{db}",
            "--address",
            ray_cluster,
            "--max-parallel",
            "2",
        ],
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    deadline = time.time() + 300
    while time.time() < deadline and driver.poll() is None:  # kill mid-sweep
        time.sleep(1)
        states = trial_states(db, "crash")
        if states.count("COMPLETE") >= 1 and "RUNNING" in states:
            break
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    states = trial_states(db, "crash")
    assert states, (tmp_path / "driver.log").read_text()
    before = [t for t in load(db, "crash").get_trials() if t.state.name == "COMPLETE"]
    assert 1 <= len(before) < 8
    proc = run_cli(  # the killed driver's trials are taken over once 5 s without heartbeat
        "resume",
        "crash",
        "--storage",
        f"sqlite:///{db}",
        "--address",
        ray_cluster,
        "--stale-after",
        "5",
        check=True,
    )
    assert "8 complete" in proc.stdout
    trials = load(db, "crash").get_trials()
    complete = [
        (t.user_attrs["config_id"], t.user_attrs["seed"])
        for t in trials
        if t.state.name == "COMPLETE"
    ]
    assert len(complete) == len(set(complete)) == 8
    # finished trials were not run again: their records are untouched
    for t in before:
        assert load(db, "crash").trials[t.number].user_attrs == t.user_attrs


@pytest.mark.serial
def test_killed_worker_is_retried_from_its_checkpoint(tmp_path, ray_cluster):
    db = tmp_path / "w.db"
    budget, every = 8192, 2048
    path = write_spec(tmp_path, study="worker", steps=budget, checkpoint=every)
    path.write_text(
        path.read_text()
        .replace("bonus_weight: [0, 8]", "bonus_weight: [8]")
        .replace("distance_weight: [0, 1]", "distance_weight: [1]")
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    driver = subprocess.Popen(
        [*SWEEPER, "submit", str(path), "--storage", f"sqlite:///{db}", "--address", ray_cluster],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    runs = tmp_path / "runs" / "worker"
    deadline = time.time() + 300
    killed = False
    while time.time() < deadline and not killed and driver.poll() is None:
        time.sleep(0.5)
        for trial_dir in runs.glob("*") if runs.exists() else []:
            if (trial_dir / "checkpoint.zip").exists() and (trial_dir / "worker.pid").exists():
                os.kill(int((trial_dir / "worker.pid").read_text()), signal.SIGKILL)
                killed = True
    assert killed
    out, _ = driver.communicate(timeout=400)
    assert driver.returncode == 0, out
    (trial,) = load(db, "worker").get_trials()
    assert trial.state.name == "COMPLETE", trial.user_attrs
    resumed = trial.user_attrs["resumed_from"]
    assert resumed > 0 and resumed % every == 0
    assert trial.user_attrs["steps"] >= budget
    # steps trained over both attempts: up to the kill (< resumed + every) plus the rest
    assert (resumed + every) + (trial.user_attrs["steps"] - resumed) <= budget + every + 512


def test_trial_fails_when_env_ignores_a_swept_weight(tmp_path, ray_cluster):
    db = tmp_path / "b.db"
    path = write_spec(
        tmp_path, study="broken", task="tests.helpers.broken_env:IgnoresBonusWeightEnv"
    )
    path.write_text(
        path.read_text().replace("distance_weight: [0, 1]", "distance_weight: [1]")
        + "objective: success_rate\n"
    )
    proc = run_cli(
        "submit", path, "--storage", f"sqlite:///{db}", "--address", ray_cluster, check=True
    )
    trials = {t.params["bonus_weight"]: t for t in load(db, "broken").get_trials()}
    assert trials[0.0].state.name == "FAIL" and trials[8.0].state.name == "FAIL"
    for t in trials.values():
        assert "swept weights did not reach the reward" in t.user_attrs["fail_reason"]
        assert "bonus" in t.user_attrs["fail_reason"]
    assert "2 failed" in proc.stdout


def test_a_trial_that_keeps_crashing_fails_with_its_reason_and_the_sweep_goes_on(
    tmp_path, ray_cluster
):
    db = tmp_path / "c.db"
    path = write_spec(
        tmp_path, study="crashing", task="tests.helpers.broken_env:CrashesWithBigBonusEnv"
    )
    crashes = tmp_path / "crashes.txt"
    path.write_text(
        path.read_text().replace("distance_weight: [0, 1]", "distance_weight: [1]")
        + f"objective: success_rate\ntask_kwargs: {{crash_log: {crashes}}}\n"
    )
    proc = run_cli(
        "submit", path, "--storage", f"sqlite:///{db}", "--address", ray_cluster, check=True
    )
    assert "1 complete, 1 failed" in proc.stdout
    trials = {t.params["bonus_weight"]: t for t in load(db, "crashing").get_trials()}
    assert trials[0.0].state.name == "COMPLETE"
    crashed = trials[8.0]
    assert crashed.state.name == "FAIL"
    assert "worker failed" in crashed.user_attrs["fail_reason"]
    # Ray ran it 1 + RAY_MAX_RETRIES times before giving up, and the driver did not re-enqueue it
    assert len(crashes.read_text().split()) == 1 + RAY_MAX_RETRIES
    assert len(load(db, "crashing").get_trials()) == 2


def test_typing_sweep_evaluates_two_hands_typing_phrases(tmp_path, ray_cluster):
    db = tmp_path / "t.db"
    path = write_spec(tmp_path, study="typing", task="typing")
    path.write_text(
        path.read_text()
        .replace("bonus_weight: [0, 8]", "bonus_weight: [30]")
        .replace("distance_weight: [0, 1]", "distance_weight: [1]")
        .replace("  episodes: 1\n", "  episodes: 1\n  task_kwargs: {phrase: true, hands: 2}\n")
    )
    run_cli("submit", path, "--storage", f"sqlite:///{db}", "--address", ray_cluster, check=True)
    (trial,) = load(db, "typing").get_trials()
    assert trial.state.name == "COMPLETE"
    metrics = trial.user_attrs["metrics"]
    assert {"cer", "success_rate"} <= set(metrics) and metrics["cer"] > 0.5  # untrained
    evaluation = json.loads(open(trial.user_attrs["artifacts"]["evaluation"]).read())
    typed = evaluation[0]["typed"]
    assert isinstance(typed, str)  # what both hands typed, key by key


def test_resume_runs_again_a_trial_that_only_failed(tmp_path, ray_cluster):
    """A trial whose worker died more often than Ray retries is FAIL; resume runs it again
    (here it crashes again), and never the completed one."""
    db = tmp_path / "f.db"
    storage = f"sqlite:///{db}"
    crashes = tmp_path / "crashes.txt"
    path = write_spec(
        tmp_path, study="refail", task="tests.helpers.broken_env:CrashesWithBigBonusEnv"
    )
    path.write_text(
        path.read_text().replace("distance_weight: [0, 1]", "distance_weight: [1]")
        + f"objective: success_rate\ntask_kwargs: {{crash_log: {crashes}}}\n"
    )
    run_cli("submit", path, "--storage", storage, "--address", ray_cluster, check=True)
    proc = run_cli("resume", "refail", "--storage", storage, "--address", ray_cluster, check=True)
    assert "1 complete, 1 failed (1 earlier attempts ran again)" in proc.stdout
    trials = load(db, "refail").get_trials()
    by_bonus = {b: [t.state.name for t in trials if t.params["bonus_weight"] == b] for b in (0, 8)}
    assert by_bonus == {0: ["COMPLETE"], 8: ["FAIL", "FAIL"]}
    assert len(crashes.read_text().split()) == 2 * (1 + RAY_MAX_RETRIES)
