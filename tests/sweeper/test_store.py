"""Storage URLs: redaction, clear connection errors, and a real sweep on PostgreSQL."""

import json
import os
import subprocess
import sys
import threading

import optuna
import pytest

from sweeper.errors import StoreError
from sweeper.storage import APPLICATION_NAME, open_storage, redact
from tests.conftest import PG, ROOT, run_cli, write_spec
from tests.helpers.store_worker import N_CONFIGS, value_of


def test_redact_hides_passwords():
    assert redact("postgresql+psycopg://alice:s3cret@db:5432/sweeps") == (
        "postgresql+psycopg://alice:***@db:5432/sweeps"
    )
    assert redact("sqlite:///sweeps.db") == "sqlite:///sweeps.db"


def test_connection_error_names_host_port_database_not_password():
    url = "postgresql+psycopg://alice:s3cret@127.0.0.1:1/sweeps"
    with pytest.raises(StoreError) as err:
        open_storage(url)
    message = str(err.value)
    assert "host 127.0.0.1, port 1, database 'sweeps'" in message
    assert "s3cret" not in message


def test_cli_storage_error_exits_2_without_password(tmp_path):
    proc = run_cli("status", "--storage", "postgresql+psycopg://bob:hunter2@127.0.0.1:1/x")
    assert proc.returncode == 2
    assert "hunter2" not in proc.stderr + proc.stdout and "port 1" in proc.stderr


def test_sweep_on_postgresql(tmp_path, ray_cluster, pg_study):
    path = write_spec(tmp_path, study=pg_study)
    path.write_text(path.read_text().replace("distance_weight: [0, 1]", "distance_weight: [1]"))
    proc = run_cli("submit", path, "--storage", PG, "--address", ray_cluster, check=True)
    assert "2 complete" in proc.stdout
    out = json.loads(
        run_cli("results", pg_study, "--storage", PG, "--format", "json", check=True).stdout
    )
    assert [t["state"] for t in out["trials"]] == ["COMPLETE", "COMPLETE"]
    assert all("success_rate" in t["metrics"] for t in out["trials"])


def test_eight_processes_enqueue_and_complete_400_trials_on_postgresql(pg_study):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    script = [sys.executable, "-m", "tests.helpers.store_worker", PG, pg_study, "--of", "8"]
    procs = [
        subprocess.Popen(
            [*script, "--index", str(k)], cwd=ROOT, env=env, stderr=subprocess.PIPE, text=True
        )
        for k in range(8)
    ]
    errors = [p.communicate(timeout=600)[1] for p in procs]
    assert [p.returncode for p in procs] == [0] * 8, "\n".join(errors)
    trials = optuna.load_study(study_name=pg_study, storage=open_storage(PG)).trials
    keys = [(t.user_attrs["config_id"], t.user_attrs["seed"]) for t in trials]
    workers = {t.user_attrs["completed_by"] for t in trials}
    print(
        f"{len(trials)} trials, {len(set(keys))} distinct, completed by {len(workers)} processes"
    )
    assert len(trials) == N_CONFIGS and len(set(keys)) == N_CONFIGS  # none lost, no duplicate
    assert all(t.state.name == "COMPLETE" for t in trials)
    assert all(t.value == value_of(t.params) for t in trials)
    assert len(workers) > 1


def test_sweep_survives_dropped_database_connections(tmp_path, ray_cluster, pg_study):
    """A thread keeps terminating the sweeper's PostgreSQL connections while the sweep runs."""
    killer = optuna.storages.RDBStorage(PG).engine
    stop = threading.Event()
    killed = []

    def drop_connections():
        import sqlalchemy

        while not stop.wait(0.3):
            with killer.connect() as c:
                rows = c.execute(
                    sqlalchemy.text(
                        "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                        "WHERE application_name = :name"
                    ),
                    {"name": APPLICATION_NAME},
                ).fetchall()
                killed.extend(r[0] for r in rows if r[0])

    path = write_spec(tmp_path, study=pg_study, steps=2048)
    thread = threading.Thread(target=drop_connections, daemon=True)
    thread.start()
    try:
        proc = run_cli("submit", path, "--storage", PG, "--address", ray_cluster)
    finally:
        stop.set()
        thread.join()
    retries = proc.stderr.count("retrying in")
    print(f"terminated {len(killed)} connections; the driver retried {retries} operations")
    assert proc.returncode == 0, proc.stderr
    assert len(killed) >= 3  # the sweep really lost its connections, several times
    trials = optuna.load_study(study_name=pg_study, storage=open_storage(PG)).trials
    assert sorted(t.state.name for t in trials) == ["COMPLETE"] * 4
    assert len({(t.user_attrs["config_id"], t.user_attrs["seed"]) for t in trials}) == 4
