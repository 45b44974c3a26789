"""The deployment files: Docker image, compose file, SLURM template (no Docker engine here)."""

import os
import shutil
import subprocess

import pytest
import yaml

from tests.conftest import ROOT


def tool(name):
    path = shutil.which(name)
    if path is None:
        if os.environ.get("REQUIRE_SYSTEM_DEPS"):
            pytest.fail(f"{name} is missing: `make system-deps` installs it")
        pytest.skip(f"{name} not installed (make system-deps)")
    return path


def test_shell_scripts_pass_shellcheck():
    scripts = ["cluster/slurm_sweep.sbatch", "docker/install.sh", ".ci/run"]
    proc = subprocess.run([tool("shellcheck"), *scripts], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout


def compose_config(**env):
    return subprocess.run(
        [tool("docker-compose"), "-f", "docker/compose.yaml", "config"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={k: v for k, v in os.environ.items() if k != "RAY_AUTH_TOKEN"} | env,
    )


def test_compose_file_refuses_to_start_a_cluster_without_a_token():
    proc = compose_config()
    assert proc.returncode != 0
    assert "set RAY_AUTH_TOKEN" in proc.stderr


def test_compose_file_is_valid_and_shares_storage_artifacts_and_token():
    proc = compose_config(RAY_AUTH_TOKEN="0123abcd")
    assert proc.returncode == 0, proc.stderr
    services = yaml.safe_load(proc.stdout)["services"]
    assert set(services) == {
        "postgres",
        "minio",
        "minio-bucket",
        "ray-head",
        "ray-worker",
        "dashboard",
    }
    assert any(p["published"] == 8265 for p in services["ray-head"]["ports"])
    assert "--address=ray-head:6379" in services["ray-worker"]["command"]
    for name in ("ray-head", "ray-worker", "dashboard"):
        service = services[name]
        assert service["environment"]["SWEEPER_STORAGE"].startswith("postgresql+psycopg://")
        assert service["environment"]["RAY_AUTH_TOKEN"] == "0123abcd"
        assert any(v.startswith("artifacts:/work/runs") for v in service["volumes"])
        assert service["environment"]["AWS_ENDPOINT_URL"] == "http://minio:9000"
        assert service["depends_on"]["minio-bucket"]["condition"] == (
            "service_completed_successfully"
        )


def test_image_installs_with_the_script_ci_runs():
    dockerfile = (ROOT / "docker/Dockerfile").read_text()
    assert "RUN apt-get update && docker/install.sh" in dockerfile
    assert "docker/install.sh" in (ROOT / ".ci/run").read_text()
