"""The driver: enqueue or ask trials, dispatch them as Ray tasks, wait, tell the study.

Nothing lives only in the driver: a crashed driver's RUNNING trials are failed and re-enqueued
on the next start, finished trials are never asked again, and every trial continues from its
checkpoint.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import optuna
import ray
from optuna.trial import TrialState

from sweeper.errors import SpecError, SweeperError
from sweeper.expand import expand, trial_for
from sweeper.spec import SweepSpec
from sweeper.store import (
    attach_artifacts,
    counts,
    create_study,
    distributions,
    enqueue,
    load_study,
    open_storage,
    save_spec,
    study_exists,
)

Progress = Callable[[dict[str, Any]], None]
RAY_MAX_RETRIES = 3  # a trial whose worker process dies runs again, from its checkpoint


def trial_dir(spec: SweepSpec, config_id: str, seed: int) -> Path:
    """Where a trial keeps its checkpoints and results (absolute: Ray workers run elsewhere)."""
    return Path(spec.artifacts).resolve() / spec.study / f"{config_id}-seed{seed}"


@ray.remote(max_retries=RAY_MAX_RETRIES)
def _run_remote(
    spec_dict: dict,
    reward: dict,
    seed: int,
    directory: str,
    storage_url: str,
    trial_id: int,
) -> dict[str, Any]:
    """A trial in a Ray worker. Returns a result, or {'state': 'fail'|'pruned', 'reason'}."""
    from sweeper.spec import parse_spec
    from sweeper.store import open_storage as _open
    from sweeper.store import pruner_for
    from sweeper.trial import TrialFailed, TrialPruned, run_trial

    spec = parse_spec(spec_dict)
    reporter = None
    if spec.pruner != "none":
        storage = _open(storage_url)
        study = optuna.load_study(study_name=spec.study, storage=storage, pruner=pruner_for(spec))
        live = optuna.trial.Trial(study, trial_id)

        def reporter(step: int, value: float) -> bool:
            live.report(value, step)
            return live.should_prune()

    try:
        result = run_trial(spec, reward, seed, Path(directory), reporter)
    except TrialPruned as exc:
        return {"state": "pruned", "reason": str(exc)}
    except TrialFailed as exc:
        return {"state": "fail", "reason": str(exc)}
    result["node"] = f"{result['node']} ({ray.get_runtime_context().get_node_id()[:8]})"
    return {"state": "complete", **result}


@ray.remote
def _warm_up() -> int:
    """Import the trainer in a worker, so the first trial does not pay for it."""
    import sweeper.trial  # noqa: F401

    return os.getpid()


def warm_workers(n: int, cpus: float) -> None:
    """Start and warm `n` workers at once (a one-time cost of a sweep, not of each trial)."""
    ray.get([_warm_up.options(num_cpus=cpus).remote() for _ in range(n)])


def check_same_spec(old: SweepSpec, new: SweepSpec, extend: bool) -> None:
    """Refuse a different spec under an existing study name, unless --extend only adds to it."""
    a, b = old.model_dump(mode="json"), new.model_dump(mode="json")
    # where the study is stored is not part of the experiment
    differ = sorted(k for k in a if a[k] != b[k] and k != "storage")
    if not differ:
        return
    growable = {"reward", "seeds"}
    if extend and set(differ) <= growable:
        return
    shown = "; ".join(f"{k}: stored {a[k]!r}, file {b[k]!r}" for k in differ)
    hint = (
        "use --extend to add grid points or seeds"
        if set(differ) <= growable
        else "use a new study name (only reward axes and seeds can be extended)"
    )
    raise SpecError(f"study {new.study!r} exists with a different spec ({shown}); {hint}")


class Driver:
    """Runs one study to completion on Ray."""

    def __init__(
        self,
        study: optuna.Study,
        spec: SweepSpec,
        storage_url: str,
        max_parallel: int | None = None,
        progress: Progress | None = None,
        stop_at: float | None = None,
    ) -> None:
        self.stop_at = stop_at
        self.study = study
        self.spec = spec
        self.storage_url = storage_url
        self.max_parallel = max_parallel
        self.progress = progress
        self.dists = distributions(spec)
        self.in_flight: dict[ray.ObjectRef, optuna.trial.Trial] = {}
        self.started = time.time()
        self.done_at_start = counts(study)["complete"]

    def recover(self) -> int:
        """Fail the RUNNING trials a crashed driver left behind and enqueue them again."""
        leftovers = self.study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
        for t in leftovers:
            self.study._storage.set_trial_user_attr(
                t._trial_id, "fail_reason", "the driver stopped while this trial ran; re-enqueued"
            )
            self.study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
            self.study.enqueue_trial(
                t.params, user_attrs=_identity(t.user_attrs) | {"retry_of": t.number}
            )
        return len(leftovers)

    def _waiting(self) -> int:
        return len(self.study.get_trials(deepcopy=False, states=(TrialState.WAITING,)))

    def _can_ask(self) -> bool:
        if self.stop_at is not None and any(
            t.value is not None and t.value >= self.stop_at
            for t in self.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        ):
            return False
        if self.spec.search in ("grid", "guideline"):
            return self._waiting() > 0
        made = len(self.study.get_trials(deepcopy=False)) - counts(self.study)["fail"]
        return self._waiting() > 0 or made < (self.spec.budget or 0)

    def _dispatch(self) -> None:
        trial = self.study.ask(fixed_distributions=self.dists)
        params = dict(trial.params)
        seed = int(params.pop("seed"))
        config = trial_for(self.spec, params, seed)
        trial.set_user_attr("config_id", config.config_id)
        trial.set_user_attr("seed", seed)
        trial.set_user_attr("reward", config.reward)
        directory = trial_dir(self.spec, config.config_id, seed)
        ref = _run_remote.options(
            num_cpus=self.spec.resources.cpus, num_gpus=self.spec.resources.gpus
        ).remote(
            self.spec.model_dump(mode="json"),
            config.reward,
            seed,
            str(directory),
            self.storage_url,
            trial._trial_id,
        )
        self.in_flight[ref] = trial

    def _tell(self, trial: optuna.trial.Trial, result: dict[str, Any]) -> None:
        state = result.get("state")
        if state == "complete":
            for field in (
                "metrics",
                "diagnostics",
                "applied_weights",
                "effort_coefficients",
                "steps",
                "wall_s",
                "cpu_s",
                "node",
                "artifacts",
                "resumed_from",
                "attempts",
            ):
                trial.set_user_attr(field, result[field])
            art = result["artifacts"]
            attach_artifacts(trial, [art["evaluation"], art["model"]], self.spec.artifacts)
            for step, value in result["curve"]:
                if not math.isnan(value):
                    trial.report(value, int(step))
            self.study.tell(trial, result["objective"])
        elif state == "pruned":
            trial.set_user_attr("fail_reason", result["reason"])
            self.study.tell(trial, state=TrialState.PRUNED)
        else:
            trial.set_user_attr("fail_reason", result.get("reason", "unknown error"))
            self.study.tell(trial, state=TrialState.FAIL)

    def _report(self) -> None:
        if not self.progress:
            return
        c = counts(self.study)
        done_now = c["complete"] - self.done_at_start
        elapsed = time.time() - self.started
        left = c["waiting"] + len(self.in_flight)
        if self.spec.search in ("random", "tpe"):
            left = max(left, (self.spec.budget or 0) - c["complete"] - c["pruned"])
        eta = elapsed / done_now * left if done_now else None
        self.progress(
            {
                "done": c["complete"],
                "running": len(self.in_flight),
                "failed": c["fail"],
                "pruned": c["pruned"],
                "left": left,
                "eta_s": eta,
            }
        )

    def parallel_limit(self) -> int:
        cpus = ray.cluster_resources().get("CPU", 1)  # all of them: warm-up tasks may hold some
        return self.max_parallel or max(1, int(cpus // self.spec.resources.cpus))

    def run(self) -> dict[str, int]:
        """Run the study to its end; Ctrl-C re-enqueues the running trials."""
        if self._waiting() or self.spec.search != "grid":
            warm_workers(self.parallel_limit(), self.spec.resources.cpus)
        if self.spec.search != "guideline":
            return self.drain()
        from sweeper.autotune import GuidelineTuner

        tuner = GuidelineTuner(self.study, self.spec, self.stop_at)
        while True:
            self.drain()
            if not tuner.advance():
                return counts(self.study)

    def drain(self) -> dict[str, int]:
        """Dispatch until every waiting (or, for random/TPE, budgeted) trial is told."""
        limit = self.parallel_limit()
        try:
            while True:
                while len(self.in_flight) < limit and self._can_ask():
                    self._dispatch()
                self._report()
                if not self.in_flight:
                    break
                ready, _ = ray.wait(list(self.in_flight), num_returns=1, timeout=2.0)
                for ref in ready:
                    trial = self.in_flight.pop(ref)
                    try:
                        result = ray.get(ref)
                    except Exception as exc:  # the worker died more often than retried
                        result = {"state": "fail", "reason": f"worker failed: {exc}"[:500]}
                    self._tell(trial, result)
        except KeyboardInterrupt:
            self.interrupt()
            raise
        self._report()
        return counts(self.study)

    def interrupt(self) -> None:
        """Stop running trials; mark them so that resume runs them again (from checkpoints)."""
        for ref, trial in self.in_flight.items():
            ray.cancel(ref, force=True)
            trial.set_user_attr("fail_reason", "interrupted by the user; re-enqueued")
            self.study.tell(trial, state=TrialState.FAIL)
            self.study.enqueue_trial(trial.params, user_attrs=_identity(trial.user_attrs))
        self.in_flight.clear()


def _identity(attrs: dict[str, Any]) -> dict[str, Any]:
    """The user attributes that identify a trial (kept when it is enqueued again)."""
    return {k: attrs[k] for k in ("config_id", "seed", "round") if k in attrs}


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
    else:
        ray.init(
            address="local",
            num_cpus=os.cpu_count(),
            include_dashboard=False,
            runtime_env=env,
            log_to_driver=False,
        )
    return True


def submit(
    spec: SweepSpec,
    storage_url: str | None = None,
    address: str | None = None,
    max_parallel: int | None = None,
    extend: bool = False,
    progress: Progress | None = None,
    stop_at: float | None = None,
) -> dict[str, int]:
    """Create (or extend) the study of `spec`, enqueue its grid and run it.

    With `stop_at`, no new trial starts once one reached that objective."""
    url = storage_url or spec.storage
    study = prepare(spec, url, extend)
    return _run(study, spec, url, address, max_parallel, progress, stop_at)


def prepare(spec: SweepSpec, url: str, extend: bool = False) -> optuna.Study:
    """The study of `spec` in the storage, created or checked against the stored spec (and
    extended with `extend`), with its grid trials enqueued."""
    storage = open_storage(url)
    if study_exists(storage, spec.study):
        study, old = load_study(spec.study, storage)
        check_same_spec(old, spec, extend)
        save_spec(study, spec)
    else:
        study = create_study(spec, storage)
    enqueue(study, expand(spec) if spec.search == "grid" else [])
    return study


def resume(
    name: str,
    storage_url: str = "sqlite:///sweeps.db",
    address: str | None = None,
    max_parallel: int | None = None,
    progress: Progress | None = None,
) -> dict[str, int]:
    """Finish a stored study: leftover trials run again, finished ones never."""
    study, spec = load_study(name, open_storage(storage_url))
    if spec.search == "grid":
        enqueue(study, expand(spec))
    return _run(study, spec, storage_url, address, max_parallel, progress)


def stop_on_sigterm() -> None:
    """SIGTERM (`sweeper cancel` of a Ray Job, SLURM's time-limit signal, `kill`) stops the
    driver like Ctrl-C: running trials are re-enqueued and keep their checkpoints."""

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, interrupt)


def _run(
    study: optuna.Study,
    spec: SweepSpec,
    url: str,
    address: str | None,
    max_parallel: int | None,
    progress: Progress | None,
    stop_at: float | None = None,
) -> dict[str, int]:
    driver = Driver(study, spec, url, max_parallel, progress, stop_at)
    driver.recover()
    started = start_ray(address, spec)
    stop_on_sigterm()  # after ray.init, which installs its own SIGTERM handler
    try:
        return driver.run()
    finally:
        if started:
            ray.shutdown()


__all__ = ["prepare", "resume", "submit"]
