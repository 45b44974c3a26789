"""What runs on Ray for the driver: a trial in a worker, the workers' warm-up, Ray's start."""

from __future__ import annotations

import os
import signal
import socket
import threading
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import ray

from sweeper.errors import SweeperError
from sweeper.spec import SweepSpec

REACH_TIMEOUT_S = 10.0  # how long `--address` may take to accept a connection
RAY_MAX_RETRIES = 3  # a trial whose worker process dies runs again, from its checkpoint
# run_trial's signature: (spec, reward, seed, directory, reporter) -> result
Trainer = Callable[..., dict[str, Any]]


@ray.remote(max_retries=RAY_MAX_RETRIES)
def run_remote(
    spec_dict: dict,
    reward: dict,
    seed: int,
    directory: str,
    storage_url: str,
    trial_id: int,
    trainer: Trainer | None = None,
) -> dict[str, Any]:
    """A trial in a Ray worker (`trainer`: `run_trial` unless given). Returns a result, or
    {'state': 'fail'|'pruned', 'reason'}."""
    from sweeper.spec import parse_spec
    from sweeper.study.artifacts import local_path
    from sweeper.study.store import pruning_reporter
    from sweeper.trial import TrialFailed, TrialPruned, run_trial

    spec = parse_spec(spec_dict)
    reporter = None
    if spec.pruner != "none":
        reporter = pruning_reporter(storage_url, spec, trial_id)
    try:
        where = local_path(directory) or directory  # a Path, or the URL of remote artifacts
        result = (trainer or run_trial)(spec, reward, seed, where, reporter)
    except TrialPruned as exc:
        return {"state": "pruned", "reason": str(exc)}
    except TrialFailed as exc:
        return {"state": "fail", "reason": str(exc)}
    node = f"{result.node} ({ray.get_runtime_context().get_node_id()[:8]})"
    return {"state": "complete", "result": replace(result, node=node)}


@ray.remote
def _warm_up() -> int:
    """Import the trainer in a worker, so the first trial does not pay for it."""
    import sweeper.trial  # noqa: F401

    return os.getpid()


def warm_workers(n: int, cpus: float) -> None:
    """Start and warm `n` workers at once (a one-time cost of a sweep, not of each trial)."""
    ray.get([_warm_up.options(num_cpus=cpus).remote() for _ in range(n)])


def check_reachable(address: str | None, timeout_s: float = REACH_TIMEOUT_S) -> None:
    """Refuse, before a study is written, a Ray address HOST:PORT where nothing listens (Ray
    itself would wait a minute and end with its own traceback)."""
    if not address or address in ("auto", "local"):
        return
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not port.isdigit():
        raise SweeperError(f"--address {address!r}: give HOST:PORT of the Ray head (port 6379)")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise SweeperError(
            f"--address {address}: no Ray cluster answers there ({exc.strerror or exc}); start "
            "one with `ray start --head` (docs/cluster.md) or give the head's HOST:PORT"
        ) from None


def start_ray(address: str | None, spec: SweepSpec) -> bool:
    """Connect to a cluster at `address`, or start a local Ray with this machine's CPUs.

    Returns False when Ray was already initialised by the caller (who then stops it)."""
    if ray.is_initialized():
        return False
    env = {
        "env_vars": {
            "OMP_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1",
            "PYTHONPATH": os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")]),
        }
    }
    if address:
        try:
            ray.init(address=address, runtime_env=env, log_to_driver=False)
        except getattr(ray.exceptions, "AuthenticationError", ()) as exc:  # Ray >= 2.52
            raise SweeperError(
                f"the Ray cluster at {address} refused this driver's token: set RAY_AUTH_TOKEN "
                "(or ~/.ray/auth_token) to the cluster's token, which `ray get-auth-token` "
                f"prints on the head node ({exc})"
            ) from None
        except (ConnectionError, TimeoutError, RuntimeError) as exc:
            raise SweeperError(
                f"--address {address}: cannot join the Ray cluster ({exc})"
            ) from None
    else:
        ray.init(
            address="local",
            num_cpus=os.cpu_count(),
            include_dashboard=False,
            runtime_env=env,
            log_to_driver=False,
        )
    return True


def stop_on_sigterm() -> None:
    """SIGTERM (`sweeper cancel` of a Ray Job, SLURM's time-limit signal, `kill`) stops the
    driver like Ctrl-C: running trials are re-enqueued and keep their checkpoints."""

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, interrupt)


__all__ = [
    "RAY_MAX_RETRIES",
    "Trainer",
    "run_remote",
    "start_ray",
    "stop_on_sigterm",
    "warm_workers",
]
