"""Artifacts at an fsspec URL: bad locations refused clearly, a trial's files stored on a local
S3-compatible server (moto), a retried trial continuing from the stored checkpoint."""

import fsspec
import optuna
import pytest
from optuna.artifacts import get_all_artifact_meta

from sweeper.expand import expand
from sweeper.spec import load_spec
from sweeper.study.artifacts import artifact_store, attach_artifacts
from sweeper.trial import run_trial
from tests.conftest import S3_SECRET, run_cli, write_spec


@pytest.mark.parametrize(
    "url, says",
    [
        ("s4://bucket/runs", "has the unknown scheme 's4'"),
        ("s3://", "names no bucket or folder"),
        ("s3://AKIAKEY:pw-in-url-9@bucket/runs", "carries credentials in the URL"),
    ],
)
def test_validate_refuses_a_bad_artifacts_url_naming_the_field_and_the_fix(tmp_path, url, says):
    path = write_spec(tmp_path, artifacts=url)
    proc = run_cli("validate", path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    line = " ".join(proc.stderr.split())
    assert f"{path.name}:15: artifacts:" in line and says in line
    assert "s3://bucket/prefix" in line or "AWS_ACCESS_KEY_ID" in line
    assert "pw-in-url-9" not in proc.stdout + proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_a_trial_stores_its_files_and_a_retry_elsewhere_continues_from_them(tmp_path, s3_bucket):
    url = f"{s3_bucket}/runs"
    path = write_spec(tmp_path, steps=1024, checkpoint=512, artifacts=url)
    spec = load_spec(path)
    config = expand(spec)[0]
    where = f"{url}/one"
    first = run_trial(spec, config.reward, 0, where)
    fs = fsspec.filesystem("s3")
    stored = {p.rsplit("/", 1)[-1] for p in fs.find(where.removeprefix("s3://"))}
    assert {"checkpoint.zip", "curve.json", "attempts.json", "final_model.zip"} <= stored
    assert "evaluation.json" in stored and any(n.startswith("events.out.tfevents") for n in stored)
    assert first.artifacts["model"] == f"{where}/final_model.zip"
    train = spec.train.model_copy(update={"total_timesteps": 2048})
    longer = spec.model_copy(update={"train": train})
    again = run_trial(longer, config.reward, 0, where)  # a fresh local folder: from the store
    assert again.resumed_from == first.steps and again.steps >= 2048
    assert again.attempts[0] == [0, first.steps]
    assert S3_SECRET not in str(again)


def test_the_dashboard_s_artifact_store_is_in_the_bucket(tmp_path, s3_bucket):
    model = f"{s3_bucket}/runs/x/final_model.zip"
    fsspec.filesystem("s3").pipe_file(model.removeprefix("s3://"), b"PK model bytes")
    storage = optuna.storages.RDBStorage(f"sqlite:///{tmp_path / 'a.db'}")
    trial = optuna.create_study(storage=storage).ask()
    attach_artifacts(trial, [model, f"{s3_bucket}/runs/x/missing.json"], f"{s3_bucket}/runs")
    (meta,) = get_all_artifact_meta(trial, storage=storage)
    assert meta.filename == "final_model.zip"
    reader = artifact_store(f"{s3_bucket}/runs").open_reader(meta.artifact_id)
    assert reader.read() == b"PK model bytes"


def test_submit_to_a_missing_bucket_stops_before_any_trial(tmp_path, s3_bucket):
    path = write_spec(tmp_path, artifacts="s3://no-such-bucket-0/runs")
    proc = run_cli("submit", path, "--storage", f"sqlite:///{tmp_path / 'm.db'}")
    assert proc.returncode == 2, proc.stdout + proc.stderr
    line = " ".join(proc.stderr.split())
    assert "artifacts 's3://no-such-bucket-0/runs': cannot write there" in line
    assert "check that the bucket exists" in line and S3_SECRET not in line
