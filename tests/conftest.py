import os
import socket
import subprocess
import sys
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
def ray_cluster(tmp_path_factory):
    """A Ray head of our own on 127.0.0.1, stopped with `ray stop` at the end."""
    ray_bin = Path(sys.executable).parent / "ray"
    port = free_port()
    subprocess.run(
        [
            str(ray_bin),
            "start",
            "--head",
            f"--port={port}",
            "--num-cpus=2",
            "--include-dashboard=false",
            "--node-ip-address=127.0.0.1",
            "--disable-usage-stats",
        ],
        check=True,
        capture_output=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    yield f"127.0.0.1:{port}"
    subprocess.run([str(ray_bin), "stop", "--force"], capture_output=True)
