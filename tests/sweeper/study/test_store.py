"""Storage URLs: redaction, clear connection errors, retries of transient errors, and real
sweeps on PostgreSQL, several processes at once."""

import json
import os
import subprocess
import sys
import threading

import optuna
import pytest
from optuna.exceptions import StorageInternalError, UpdateFinishedTrialError
from optuna.trial import TrialState
from sqlalchemy import exc as sa_exc

from sweeper.errors import StoreError
from sweeper.study import store
from sweeper.study.storage import (
    APPLICATION_NAME,
    RETRY_ATTEMPTS,
    RetryingStorage,
    open_storage,
    redact,
)
from sweeper.study.store import load_study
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


def dropped() -> StorageInternalError:
    """What Optuna raises when the database connection breaks during a call."""
    cause = sa_exc.OperationalError("SELECT 1", {}, Exception("server closed the connection"))
    err = StorageInternalError("An exception is raised during the commit.")
    err.__cause__ = cause
    return err


def failing(times, then, error=dropped):
    """A storage method that raises `error()` `times` times, then returns `then()`."""
    calls = []

    def method(*args, **kwargs):
        calls.append(args)
        if len(calls) <= times:
            raise error()
        return then(*args, **kwargs)

    return method, calls


def test_transient_errors_are_retried_and_others_raised_at_once(tmp_path, caplog):
    storage = open_storage(f"sqlite:///{tmp_path / 'r.db'}")
    method, calls = failing(2, storage.rdb.get_all_studies)
    storage.rdb.get_all_studies = method
    assert storage.get_all_studies() == [] and len(calls) == 3
    assert caplog.text.count("storage get_all_studies failed") == 2
    assert "retrying in 0.5 s" in caplog.text and "retrying in 1.0 s" in caplog.text
    method, calls = failing(5, lambda: [], error=lambda: KeyError("no such study"))
    storage.rdb.get_all_studies = method
    with pytest.raises(KeyError):
        storage.get_all_studies()
    assert len(calls) == 1


def test_storage_gives_up_after_bounded_retries_with_a_store_error(tmp_path, monkeypatch):
    storage = open_storage(f"sqlite:///{tmp_path / 'r.db'}")
    waits = []
    monkeypatch.setattr(RetryingStorage.get_all_studies.retry, "sleep", waits.append)
    method, calls = failing(100, lambda: [])
    storage.rdb.get_all_studies = method
    with pytest.raises(StoreError, match=r"get_all_studies failed 7 times .*giving up") as err:
        storage.get_all_studies()
    assert len(calls) == RETRY_ATTEMPTS and waits == [0.5, 1, 2, 4, 8, 16]
    assert isinstance(err.value.__cause__, StorageInternalError)


def test_a_state_change_whose_commit_went_through_before_the_error_counts_as_done(tmp_path):
    storage = open_storage(f"sqlite:///{tmp_path / 'r.db'}")
    study = optuna.create_study(storage=storage)
    trial = study.ask()
    tid = storage.get_trial_id_from_study_id_trial_number(
        storage.get_study_id_from_name(study.study_name), trial.number
    )
    real = storage.rdb.set_trial_state_values

    def commit_then_drop(*args, **kwargs):
        storage.rdb.set_trial_state_values = real  # the retry reaches the database
        real(*args, **kwargs)
        raise dropped()

    storage.rdb.set_trial_state_values = commit_then_drop
    assert storage.set_trial_state_values(tid, TrialState.COMPLETE, [1.0])
    assert storage.get_trial(tid).state == TrialState.COMPLETE
    with pytest.raises(UpdateFinishedTrialError):  # a first try that finds it finished
        storage.set_trial_state_values(tid, TrialState.FAIL)


def test_a_study_without_a_stored_spec_is_refused_naming_it(tmp_path, monkeypatch):
    storage = open_storage(f"sqlite:///{tmp_path / 'f.db'}")
    optuna.create_study(study_name="foreign", storage=storage).enqueue_trial({"x": 1})
    optuna.create_study(study_name="empty", storage=storage)
    with pytest.raises(StoreError, match="study 'foreign' has no stored spec"):
        load_study("foreign", storage)  # at once: it has trials, no creator is saving one
    monkeypatch.setattr(store, "SPEC_WAIT_S", 0.3)  # one just created waits for its spec
    with pytest.raises(StoreError, match="study 'empty' has no stored spec"):
        load_study("empty", storage)


def test_a_storage_of_an_unknown_optuna_schema_is_refused_naming_it(tmp_path, monkeypatch):
    url = f"sqlite:///{tmp_path / 'sweeps.db'}"
    open_storage(url)  # created by the installed Optuna: its schema is a known one
    monkeypatch.setattr("sweeper.study.storage.KNOWN_SCHEMAS", ("v0.0.0",))
    with pytest.raises(StoreError, match=r"Optuna schema 'v3\.2\.0\.a' is not one .*v0\.0\.0"):
        open_storage(url)


def test_cli_storage_error_exits_2_without_password(tmp_path):
    proc = run_cli("status", "--storage", "postgresql+psycopg://bob:hunter2@127.0.0.1:1/x")
    assert proc.returncode == 2
    assert "hunter2" not in proc.stderr + proc.stdout and "port 1" in proc.stderr


@pytest.mark.slow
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
    workers = {t.user_attrs["driver"] for t in trials}
    print(
        f"{len(trials)} trials, {len(set(keys))} distinct, completed by {len(workers)} processes"
    )
    assert len(trials) == N_CONFIGS and len(set(keys)) == N_CONFIGS  # none lost, no duplicate
    assert all(t.state.name == "COMPLETE" for t in trials)
    assert all(t.value == value_of(t.user_attrs["reward"]) for t in trials)
    assert len(workers) > 1


def test_three_drivers_preparing_one_fresh_study_at_once_enqueue_each_trial_once(
    tmp_path, pg_study
):
    """Three processes run `prepare` (create or load the study, enqueue the grid) for the
    same spec and study at the same moment: one creates it, the others load it, and every
    (config_id, seed) is in the study exactly once."""
    spec = write_spec(tmp_path, study=pg_study, seeds=5)  # 4 configs x 5 seeds
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    script = [sys.executable, "-m", "tests.helpers.prepare_worker", PG, str(spec)]
    pipes = {"stdin": subprocess.PIPE, "stdout": subprocess.PIPE, "stderr": subprocess.PIPE}
    procs = [subprocess.Popen(script, cwd=ROOT, env=env, text=True, **pipes) for _ in range(3)]
    try:
        assert [p.stdout.readline().strip() for p in procs] == ["ready"] * 3
        for p in procs:  # all three are past their imports: start them together
            p.stdin.write("go\n")
            p.stdin.flush()
        errors = [p.communicate(timeout=60)[1] for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    assert [p.returncode for p in procs] == [0] * 3, "\n".join(errors)
    trials = optuna.load_study(study_name=pg_study, storage=open_storage(PG)).trials
    keys = [(t.user_attrs["config_id"], t.user_attrs["seed"]) for t in trials]
    assert len(keys) == len(set(keys)) == 20
    assert all(t.state.name == "WAITING" for t in trials)
    assert sorted(t.number for t in trials) == list(range(20))


@pytest.mark.slow
@pytest.mark.serial  # it terminates every sweeper connection to the database, other tests' too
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
