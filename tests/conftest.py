import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SWEEPER = [sys.executable, "-m", "sweeper.cli"]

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
    tmp_path: Path, study="tiny", task="pointing", seeds=1, steps=1024, checkpoint=1024, extra=""
) -> Path:
    path = tmp_path / f"{study}.yaml"
    path.write_text(
        TINY.format(
            study=study,
            task=task,
            seeds=seeds,
            steps=steps,
            checkpoint=checkpoint,
            artifacts=tmp_path / "runs",
        )
        + extra
    )
    return path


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


@pytest.fixture(scope="session")
def ray_cluster():
    """A Ray head of our own on 127.0.0.1, in its own process group; at the end the whole
    group (head, raylet, workers) is stopped by its PID, leaving other Ray instances alone."""
    ray_bin = Path(sys.executable).parent / "ray"
    port = free_port()
    head = subprocess.Popen(
        [
            str(ray_bin),
            "start",
            "--head",
            "--block",
            f"--port={port}",
            "--num-cpus=2",
            "--include-dashboard=false",
            "--node-ip-address=127.0.0.1",
            "--disable-usage-stats",
        ],
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    address = f"127.0.0.1:{port}"
    deadline = time.time() + 60
    while time.time() < deadline:
        status = subprocess.run(
            [str(ray_bin), "status", f"--address={address}"], capture_output=True
        )
        if status.returncode == 0:
            break
        time.sleep(1)
    yield address
    os.killpg(head.pid, signal.SIGTERM)
    try:
        head.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(head.pid, signal.SIGKILL)
    time.sleep(1)
    try:
        os.killpg(head.pid, signal.SIGKILL)  # anything of the group still alive
    except ProcessLookupError:
        pass
