"""Adding a task is one new file: this module's toy task is validated by the spec, trained,
reported, filmed and auto-tuned through the CLI with no other module touched (on a user model
written in the test, as researchers have them)."""

from __future__ import annotations

import json
from typing import Any

import mujoco
import numpy as np
import pytest
import yaml

from envs.tasks.base import Marker, StepOutcome, TaskSim
from envs.tasks.declaration import PER_STEP, TaskDeclaration
from envs.tasks.env import HCIEnv
from envs.tasks.records import row_norm
from tests.conftest import run_cli
from tests.helpers.user_model import write_user_model
from tests.sweeper.test_sweep_e2e import load

# starts Ray and trains: `make test-fast` leaves it out
pytestmark = pytest.mark.slow

TASK = "tests.test_new_task:ToyEnv"


class ToySim(TaskSim):
    """Hold the fingertip inside a sphere at the workspace's centre; bonus every step inside."""

    declaration = TaskDeclaration(
        name="toy_hold",
        gym_id="test/ToyHold-v0",
        main_metric="time_inside",
        bonus=PER_STEP,
        report_metrics=("time_inside", "mean_distance"),
        option_docs={"radius": "the target sphere's radius (m)"},
    )
    episode_seconds = 2.0
    task_obs_parts = (3,)  # target - fingertip

    def __init__(self, n: int = 1, *, radius: float = 0.08, **kwargs: Any) -> None:
        self.radius = radius
        super().__init__(n, **kwargs)
        self.target = np.tile(self.arm.workspace_center, (n, 1))

    def build_scene(self, spec: mujoco.MjSpec) -> None:
        spec.worldbody.add_site(name="toy_target", pos=self.arm.workspace_center, size=[0.01] * 3)

    def task_observation(self, parts: tuple[np.ndarray, ...]) -> None:
        np.subtract(self.target, self.ee_xpos, out=parts[0])

    def update(self, tip: np.ndarray, sensors: np.ndarray | None) -> StepOutcome:
        d = row_norm(tip - self.target)
        surface = np.maximum(d - self.radius, self.zeros)
        inside = d < self.radius
        return StepOutcome(inside.astype(float), surface, surface, inside)

    def markers(self, i: int) -> list[Marker]:
        return [Marker(self.target[i].copy(), self.radius, (0.2, 0.8, 0.3, 0.5))]


class ToyEnv(HCIEnv):
    task_class = ToySim


def test_a_task_in_one_file_is_validated_trained_reported_and_tuned(tmp_path, ray_cluster):
    db, runs = f"sqlite:///{tmp_path / 'toy.db'}", tmp_path / "runs"
    spec = {
        "study": "toy",
        "task": TASK,
        "model": write_user_model(tmp_path),
        "task_kwargs": {"radius": 0.1},
        "reward": {"bonus_weight": [0.5, 4], "effort_model": "DC", "effort_weight": 0.1},
        "train": {
            "total_timesteps": 2048,
            "n_envs": 4,
            "eval_every": 1024,
            "checkpoint_every": 2048,
            "hyperparameters": {"n_steps": 128, "batch_size": 128, "n_epochs": 2},
        },
        "evaluation": {"episodes": 1},
        "artifacts": str(runs),
    }
    path = tmp_path / "toy.yaml"
    path.write_text(yaml.safe_dump(spec))
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**spec, "task_kwargs": {"radios": 0.1}}))
    assert "did you mean 'radius'" in " ".join(run_cli("validate", bad).stderr.split())
    assert "trials       2" in run_cli("validate", path, check=True).stdout

    run_cli("submit", path, "--storage", db, "--address", ray_cluster, check=True)
    trials = load(tmp_path / "toy.db", "toy").get_trials()
    assert [t.state.name for t in trials] == ["COMPLETE"] * 2
    for t in trials:  # the toy's main metric is the objective; the effort name canonical
        assert t.value == t.user_attrs["metrics"]["time_inside"]
        assert t.params["effort_model"] == "dc"

    out = tmp_path / "report"
    run_cli("report", "toy", "--out", out, "--storage", db, check=True)
    figures = {f["name"] for f in json.loads((out / "figures.json").read_text())}
    assert {"config_time_inside", "config_mean_distance"} <= figures  # its report_metrics
    assert "lab_arm.xml" in (out / "index.html").read_text()
    video = tmp_path / "toy.mp4"
    run_cli(
        "video",
        "toy",
        "0",
        "--out",
        video,
        "--storage",
        db,
        "--width",
        "64",
        "--height",
        "48",
        check=True,
    )
    assert video.stat().st_size > 0

    tune = ["autotune", "--task", TASK, "--study", "toy_tune", "--budget", "1", "--steps", "1024"]
    run_cli(*tune, "--storage", db, "--address", ray_cluster, cwd=tmp_path, check=True)
    study = load(tmp_path / "toy.db", "toy_tune")
    decisions = study.user_attrs["decisions"]
    assert decisions[0]["reward"]["bonus_weight"] == 0.5  # its bonus is earned every step
    assert decisions[-1]["guideline"] == "stop"
