"""A real two-node Ray cluster on loopback: trials on both nodes, a killed node (artifacts in a
folder and on S3), Ray Jobs. The nodes share no folder: each has its own temporary folder."""

import os
import re
import shutil
import signal
import subprocess
import tempfile
import time

import fsspec
import optuna
import pytest

from sweeper.study.store import open_storage
from tests.conftest import (
    ROOT,
    S3_SECRET,
    SWEEPER,
    free_port,
    run_cli,
    start_ray_node,
    stop_ray_node,
    wait_for_nodes,
    write_spec,
)

# starts Ray and trains: `make test-fast` leaves it out
pytestmark = [pytest.mark.slow, pytest.mark.serial]


@pytest.fixture(scope="module")
def head(s3_bucket):
    """A head with 1 CPU and the job service (dashboard), stopped by its PID at the end; its
    nodes can reach the test's S3 server (`s3_bucket`) with its AWS_* variables."""
    port, dashboard = free_port(), free_port()
    tmp = tempfile.mkdtemp(prefix="rs-head-", dir="/tmp")  # short: Ray's socket paths
    node = start_ray_node(
        "--head",
        f"--port={port}",
        "--num-cpus=1",
        "--include-dashboard=true",
        "--dashboard-host=127.0.0.1",
        f"--dashboard-port={dashboard}",
        tmp=tmp,
    )
    address = f"127.0.0.1:{port}"
    wait_for_nodes(address, 1)
    yield {"address": address, "jobs": f"http://127.0.0.1:{dashboard}"}
    stop_ray_node(node)
    shutil.rmtree(tmp, ignore_errors=True)


@pytest.fixture
def second_node(head):
    """A second node with its own CPU and temporary folder; the test may kill it."""
    tmp = tempfile.mkdtemp(prefix="rs-node-", dir="/tmp")
    node = start_ray_node(f"--address={head['address']}", "--num-cpus=1", tmp=tmp)
    wait_for_nodes(head["address"], 2)
    yield node
    stop_ray_node(node)
    shutil.rmtree(tmp, ignore_errors=True)


def trials(db, study):
    return optuna.load_study(study_name=study, storage=open_storage(f"sqlite:///{db}")).trials


def start_driver(cmd):
    """A `sweeper` command in the background, its output captured."""
    return subprocess.Popen(
        [*SWEEPER, *map(str, cmd)],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def node_ids(ts):
    return {re.search(r"\((\w+)\)", t.user_attrs["node"]).group(1) for t in ts}


def test_trials_run_on_both_nodes(tmp_path, head, second_node):
    db = tmp_path / "two.db"
    path = write_spec(tmp_path, study="two", seeds=2, steps=2048)
    run_cli(
        "submit", path, "--address", head["address"], "--storage", f"sqlite:///{db}", check=True
    )
    done = trials(db, "two")
    assert [t.state.name for t in done] == ["COMPLETE"] * 8
    assert len(node_ids(done)) == 2  # one CPU per node: both nodes trained


def test_a_driver_without_the_cluster_token_is_refused_clearly(tmp_path, head):
    db = tmp_path / "token.db"
    path = write_spec(tmp_path, study="token")
    proc = subprocess.run(
        [*SWEEPER, "submit", path, "--address", head["address"], "--storage", f"sqlite:///{db}"],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT), "RAY_AUTH_TOKEN": "not-the-token"},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2, proc.stderr
    assert f"the Ray cluster at {head['address']} refused this driver's token" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_killing_the_second_node_mid_trial_still_completes(tmp_path, head, second_node):
    db = tmp_path / "kill.db"
    path = write_spec(tmp_path, study="kill", seeds=1, steps=12288, checkpoint=2048)
    cmd = ("submit", path, "--address", head["address"], "--storage", f"sqlite:///{db}")
    driver = start_driver(cmd)
    # wait until both nodes train and both running trials wrote a checkpoint, then kill the
    # second node's raylet
    runs = tmp_path / "runs" / "kill"
    deadline = time.time() + 180
    while time.time() < deadline:
        try:
            running = sum(t.state.name == "RUNNING" for t in trials(db, "kill"))
        except KeyError:
            running = 0
        if running == 2 and len(list(runs.glob("*/checkpoint.zip"))) >= 2:
            break
        time.sleep(0.2)
    stop_ray_node(second_node, signal.SIGKILL)
    out, err = driver.communicate(timeout=600)
    assert driver.returncode == 0, err
    done = trials(db, "kill")
    assert sorted(t.state.name for t in done) == ["COMPLETE"] * 4, out
    keys = [(t.user_attrs["config_id"], t.user_attrs["seed"]) for t in done]
    assert len(set(keys)) == 4  # each config once
    # the trial of the dead node ran again on the head, from its last checkpoint
    assert any(t.user_attrs["resumed_from"] > 0 for t in done)
    assert all(t.user_attrs["steps"] == 12288 for t in done)


def test_with_s3_artifacts_a_killed_node_s_trial_continues_on_the_other_node(
    tmp_path, head, second_node, s3_bucket
):
    db = tmp_path / "s3.db"
    runs = f"{s3_bucket}/runs"
    # long enough after the first checkpoint that the kill lands before the trial ends
    path = write_spec(tmp_path, study="s3kill", steps=12288, checkpoint=2048, artifacts=runs)
    path.write_text(path.read_text().replace("distance_weight: [0, 1]", "distance_weight: [1]"))
    cmd = ("submit", path, "--address", head["address"], "--storage", f"sqlite:///{db}")
    driver = start_driver(cmd)
    # both trials (one per node) running with a checkpoint in the bucket: kill the second node
    s3 = fsspec.filesystem("s3", skip_instance_cache=True)
    stored = f"{runs.removeprefix('s3://')}/s3kill/*/checkpoint.zip"
    deadline = time.time() + 180
    while time.time() < deadline:
        try:
            running = sum(t.state.name == "RUNNING" for t in trials(db, "s3kill"))
        except KeyError:
            running = 0
        s3.invalidate_cache()
        if running == 2 and len(s3.glob(stored)) == 2:
            break
        time.sleep(0.2)
    stop_ray_node(second_node, signal.SIGKILL)
    out, err = driver.communicate(timeout=600)
    assert driver.returncode == 0, err
    done = trials(db, "s3kill")
    assert [t.state.name for t in done] == ["COMPLETE"] * 2, out
    # the dead node's trial ran again on the head, from the checkpoint it had stored
    assert len(node_ids(done)) == 1 and any(t.user_attrs["resumed_from"] > 0 for t in done)
    assert all(t.user_attrs["steps"] == 12288 for t in done)
    assert all(t.user_attrs["artifacts"]["model"].startswith(runs) for t in done)
    assert not (tmp_path / "runs").exists()  # nothing in a local folder
    report = run_cli(  # on the head: figures from the store, key frames from the bucket's models
        "report", "s3kill", "--out", tmp_path / "report", "--storage", f"sqlite:///{db}"
    )
    assert report.returncode == 0, report.stderr
    assert "frames 2/2" in report.stderr and "no frames" not in report.stderr
    assert (tmp_path / "report" / "index.html").is_file()
    everything = out + err + report.stdout + report.stderr + str([t.user_attrs for t in done])
    assert S3_SECRET not in everything  # the nodes' credentials reached no output or store


def test_cluster_job_completes_and_cancel_stops_it_cleanly(tmp_path, head):
    db = tmp_path / "job.db"
    storage = f"sqlite:///{db}"
    quick = write_spec(tmp_path, study="job_quick", steps=1024)
    proc = run_cli("submit", quick, "--cluster", head["jobs"], "--storage", storage, check=True)
    assert "Ray Job raysubmit_" in proc.stdout
    line = wait_status("job_quick", storage, "SUCCEEDED")
    assert "complete 4" in line
    # a long sweep (no trial can finish before the cancel, even on a busy machine): cancel
    # while trials run; they go back to the queue, none is lost
    slow = write_spec(tmp_path, study="job_slow", steps=400_000, checkpoint=2048)
    run_cli("submit", slow, "--cluster", head["jobs"], "--storage", storage, check=True)
    wait_status("job_slow", storage, "RUNNING", "running 1")
    proc = run_cli("cancel", "job_slow", "--storage", storage, check=True)
    assert "job STOPPED" in proc.stdout
    states = [t.state.name for t in trials(db, "job_slow")]
    assert "RUNNING" not in states and states.count("WAITING") == 4
    refused = run_cli("cancel", "job_slow", "--storage", f"sqlite:///{tmp_path / 'none.db'}")
    assert refused.returncode == 2


def wait_status(study, storage, *wanted, timeout=240):
    deadline = time.time() + timeout
    line = ""
    while time.time() < deadline:
        line = run_cli("status", study, "--storage", storage).stdout
        if all(w in line for w in wanted):
            return line
        time.sleep(2)
    raise AssertionError(f"status of {study} never showed {wanted}: {line}")
