"""No command prints, logs or stores the storage password (PostgreSQL here accepts any)."""

import optuna
import pytest

from sweeper.study.store import open_storage
from tests.conftest import run_cli, write_spec

# starts Ray and trains: `make test-fast` leaves it out
pytestmark = pytest.mark.slow

PASSWORD = "pw-must-not-leak-42"
URL = f"postgresql+psycopg://postgres:{PASSWORD}@127.0.0.1:5432/test"


def test_no_output_of_any_command_contains_the_password(tmp_path, ray_cluster, pg_study):
    spec = write_spec(tmp_path, study=pg_study, extra=f"storage: {URL}\n")
    outputs = []

    def run(*args, code=0):
        proc = run_cli(*args)
        outputs.append(proc.stdout + proc.stderr)
        assert proc.returncode == code, (args[0], outputs[-1])

    run("validate", spec)
    run("submit", spec, "--address", ray_cluster)
    run("resume", pg_study, "--storage", URL, "--address", ray_cluster)
    run("status", pg_study, "--storage", URL)
    run("studies", "--storage", URL)
    for fmt in ("table", "csv", "json"):
        run("results", pg_study, "--storage", URL, "--format", fmt, "--by-config")
    run("report", pg_study, "--out", tmp_path / "report", "--storage", URL, "--no-frames")
    run("explain", pg_study, "--storage", URL, code=2)
    run("cancel", pg_study, "--storage", URL, code=2)
    run("status", "--storage", URL.replace("5432", "1"), code=2)
    run("submit", spec, "--storage", URL.replace("/test", "/no_such_db"), code=2)
    written = [p.read_text() for p in tmp_path.rglob("*") if p.suffix in (".html", ".json")]
    stored = optuna.load_study(study_name=pg_study, storage=open_storage(URL)).user_attrs
    assert "***" in str(stored["spec"]["storage"])
    everything = "\n".join([*outputs, *written, str(stored)])
    assert "4 complete" in everything and len(written) > 4
    assert PASSWORD not in everything
