"""Artifacts at an fsspec URL: bad locations refused clearly, a trial's files stored on a local
S3-compatible server (moto), a retried trial continuing from the stored checkpoint."""

import fsspec
import pytest

from sweeper.expand import expand
from sweeper.spec import load_spec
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
    assert first["artifacts"]["model"] == f"{where}/final_model.zip"
    train = spec.train.model_copy(update={"total_timesteps": 2048})
    longer = spec.model_copy(update={"train": train})
    again = run_trial(longer, config.reward, 0, where)  # a fresh local folder: from the store
    assert again["resumed_from"] == first["steps"] and again["steps"] >= 2048
    assert again["attempts"][0] == [0, first["steps"]]
    assert S3_SECRET not in str(again)
