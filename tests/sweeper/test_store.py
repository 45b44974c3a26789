"""Storage URLs: redaction, clear connection errors, and a real sweep on PostgreSQL."""

import json
import uuid

import optuna
import pytest

from sweeper.errors import StoreError
from sweeper.store import open_storage, redact
from tests.conftest import run_cli, write_spec

PG = "postgresql+psycopg://postgres@127.0.0.1:5432/test"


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


@pytest.fixture
def pg_study():
    try:
        open_storage(PG)
    except StoreError as exc:  # pragma: no cover - .ci/run starts PostgreSQL
        pytest.skip(f"PostgreSQL is not running: {exc}")
    name = f"pg_{uuid.uuid4().hex[:8]}"
    yield name
    optuna.delete_study(study_name=name, storage=open_storage(PG))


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
