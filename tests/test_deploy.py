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
    proc = compose_config(**{k: v for k, v in SECRETS.items() if k != "RAY_AUTH_TOKEN"})
    assert proc.returncode != 0
    assert "set RAY_AUTH_TOKEN" in proc.stderr


def test_compose_file_is_valid_and_shares_storage_artifacts_and_token():
    proc = compose_config(**SECRETS)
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
    assert [port[1] for port in published_ports(services["ray-head"])] == [8265]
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


def published_ports(service):
    """(host interface, host port) of a service's published ports, as `config` prints them:
    'IP:HOST:CONTAINER/tcp' (docker-compose 1) or a mapping (Compose v2)."""
    out = []
    for port in service.get("ports", []):
        if isinstance(port, dict):
            out.append((port.get("host_ip", "0.0.0.0"), int(port["published"])))
        else:
            parts = str(port).split("/")[0].split(":")
            ip = parts[0] if len(parts) == 3 else "0.0.0.0"
            out.append((ip, int(parts[-2])))
    return out


SECRETS = {
    "RAY_AUTH_TOKEN": "0123abcd",
    "POSTGRES_PASSWORD": "pg-secret-4f2a",
    "MINIO_ROOT_PASSWORD": "minio-secret-9c1e",
}


@pytest.mark.parametrize("missing", ["POSTGRES_PASSWORD", "MINIO_ROOT_PASSWORD"])
def test_compose_file_refuses_to_start_without_each_password(missing):
    proc = compose_config(**{k: v for k, v in SECRETS.items() if k != missing})
    assert proc.returncode != 0
    assert f"set {missing}" in proc.stderr


def test_compose_file_has_no_default_secret_and_publishes_on_loopback_only():
    text = (ROOT / "docker/compose.yaml").read_text()
    for name in ("RAY_AUTH_TOKEN", "POSTGRES_PASSWORD", "MINIO_ROOT_PASSWORD"):
        assert f"${{{name}:-" not in text and f"${{{name}-" not in text  # no fallback value
    proc = compose_config(**SECRETS)
    assert proc.returncode == 0, proc.stderr
    config = yaml.safe_load(proc.stdout)
    published = [port for s in config["services"].values() for port in published_ports(s)]
    assert sorted(published) == [("127.0.0.1", 8080), ("127.0.0.1", 8265), ("127.0.0.1", 9001)]
    for service in config["services"].values():  # the secrets given, not a default, reach them
        env = service.get("environment") or {}
        for key in ("POSTGRES_PASSWORD", "MINIO_ROOT_PASSWORD", "AWS_SECRET_ACCESS_KEY"):
            if key in env:
                assert env[key] in SECRETS.values()
        if "SWEEPER_STORAGE" in env:
            assert ":pg-secret-4f2a@" in env["SWEEPER_STORAGE"]
    opened = yaml.safe_load(compose_config(**SECRETS, BIND_ADDRESS="0.0.0.0").stdout)
    ports = [port for s in opened["services"].values() for port in published_ports(s)]
    assert {ip for ip, _ in ports} == {"0.0.0.0"}  # opened only when asked
