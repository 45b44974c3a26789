import os
import signal
import socket
import subprocess
import sys
import time
import uuid
from pathlib import Path

import optuna
import pytest

from sweeper.errors import StoreError
from sweeper.study.store import open_storage

ROOT = Path(__file__).resolve().parents[1]
PG = "postgresql+psycopg://postgres@127.0.0.1:5432/test"  # the machine's PostgreSQL
SWEEPER = [sys.executable, "-m", "sweeper.cli"]
# Ray >= 2.61 requires a token on every cluster: our test clusters, their drivers and job
# clients share one per test session (inherited by every subprocess through the environment)
os.environ.setdefault("RAY_AUTH_TOKEN", uuid.uuid4().hex)

TINY = """\
study: {study}
task: {task}
reward:
  bonus_weight: [0, 8]
  distance_weight: [0, 1]
seeds: {seeds}
train:
  total_timesteps: {steps}
  n_envs: 4
  eval_every: 1024
  checkpoint_every: {checkpoint}
  hyperparameters: {{n_steps: 128, batch_size: 128, n_epochs: 2}}
evaluation:
  episodes: 1
artifacts: {artifacts}
"""


def write_spec(
    tmp_path: Path,
    study="tiny",
    task="pointing",
    seeds=1,
    steps=1024,
    checkpoint=1024,
    extra="",
    artifacts=None,
) -> Path:
    path = tmp_path / f"{study}.yaml"
    path.write_text(
        TINY.format(
            study=study,
            task=task,
            seeds=seeds,
            steps=steps,
            checkpoint=checkpoint,
            artifacts=artifacts or tmp_path / "runs",
        )
        + extra
    )
    return path


def invoke_cli(*args, cwd=None, check=False):
    """The CLI run in this process (no interpreter start-up and imports per call, for the many
    bad-input cases; `run_cli` runs it as a user does). Returns what `run_cli` returns."""
    import contextlib
    from types import SimpleNamespace

    from typer.testing import CliRunner

    from sweeper.cli import app

    with contextlib.chdir(cwd or ROOT):
        result = CliRunner().invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    if check and result.exit_code != 0:
        raise AssertionError(f"sweeper {args} failed ({result.exit_code}):\n{result.output}")
    return SimpleNamespace(returncode=result.exit_code, stdout=result.stdout, stderr=result.stderr)


def run_cli(*args, cwd=None, check=False, timeout=600):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [*SWEEPER, *map(str, args)],
        cwd=cwd or ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if check and proc.returncode != 0:
        raise AssertionError(
            f"sweeper {args} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
        )
    return proc


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


RAY = Path(sys.executable).parent / "ray"


def start_ray_node(*args: str, tmp: str | None = None) -> subprocess.Popen:
    """`ray start --block ARGS` in its own process group (so that it can be stopped by PID,
    leaving other Ray instances alone), with the venv on PATH for job entrypoints; with `tmp`,
    the node keeps its Ray session and its workers' temporary files there."""
    env = {
        **os.environ,
        **({"TMPDIR": tmp} if tmp else {}),
        "PYTHONPATH": str(ROOT),
        "PATH": f"{RAY.parent}{os.pathsep}{os.environ.get('PATH', '')}",
    }
    return subprocess.Popen(
        [
            str(RAY),
            "start",
            "--block",
            "--node-ip-address=127.0.0.1",
            "--disable-usage-stats",
            f"--dashboard-agent-listen-port={free_port()}",
            *([f"--temp-dir={tmp}"] if tmp else []),
            *args,
        ],
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def wait_for_nodes(address: str, n: int, timeout: float = 90) -> None:
    """Wait until the cluster at `address` has `n` alive nodes."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        status = subprocess.run(
            [str(RAY), "status", f"--address={address}"], capture_output=True, text=True
        )
        if status.returncode == 0 and status.stdout.count("node_") >= n:
            return
        time.sleep(1)
    raise AssertionError(f"Ray at {address} did not get {n} nodes in {timeout} s")


def stop_ray_node(node: subprocess.Popen, sig: int = signal.SIGTERM) -> None:
    """Stop a node started by `start_ray_node` and everything in its process group."""
    try:
        os.killpg(node.pid, sig)
        node.wait(timeout=5)  # `ray start --block` may take 20 s and more to stop its node
    except subprocess.TimeoutExpired:
        pass
    except ProcessLookupError:
        return
    time.sleep(1)
    try:
        os.killpg(node.pid, signal.SIGKILL)  # anything of the group still alive
    except ProcessLookupError:
        pass


@pytest.fixture(scope="session")
def ray_cluster():
    """A one-node Ray head of our own on 127.0.0.1 (2 CPUs), stopped by its PID at the end."""
    port = free_port()
    head = start_ray_node("--head", f"--port={port}", "--num-cpus=2", "--include-dashboard=false")
    address = f"127.0.0.1:{port}"
    wait_for_nodes(address, 1)
    yield address
    stop_ray_node(head)


S3_SECRET = "s3-secret-must-not-leak-7"


@pytest.fixture(scope="module")
def s3_bucket():
    """A local S3-compatible server (moto's) with one bucket; its endpoint and credentials in
    this process's environment, as a user's AWS_* variables (Ray nodes started later inherit
    them). Yields the bucket's s3:// URL."""
    import fsspec
    from moto.server import ThreadedMotoServer

    port = free_port()
    server = ThreadedMotoServer(ip_address="127.0.0.1", port=port, verbose=False)
    server.start()
    with pytest.MonkeyPatch.context() as env:
        env.setenv("AWS_ENDPOINT_URL", f"http://127.0.0.1:{port}")
        env.setenv("AWS_ACCESS_KEY_ID", "sweeper-test")
        env.setenv("AWS_SECRET_ACCESS_KEY", S3_SECRET)
        env.setenv("AWS_DEFAULT_REGION", "us-east-1")
        bucket = f"sweeps-{uuid.uuid4().hex[:6]}"
        fsspec.filesystem("s3", skip_instance_cache=True).mkdir(bucket)
        yield f"s3://{bucket}"
    server.stop()


@pytest.fixture
def pg_study():
    """A fresh study name on the machine's PostgreSQL, deleted afterwards."""
    try:
        open_storage(PG)
    except StoreError as exc:  # pragma: no cover - .ci/run starts PostgreSQL
        pytest.skip(f"PostgreSQL is not running: {exc}")
    name = f"pg_{uuid.uuid4().hex[:8]}"
    yield name
    try:
        optuna.delete_study(study_name=name, storage=open_storage(PG))
    except KeyError:  # the test failed before creating it
        pass
