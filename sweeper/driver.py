"""The driver: enqueue or ask trials, dispatch them as Ray tasks, wait, tell the study.

Nothing lives only in the driver: every trial it runs holds a lease with a heartbeat in the
store (`sweeper.lease`), so several drivers drain one study together and a killed driver's
trials are failed and re-enqueued by any driver once their heartbeat is older than
--stale-after; finished trials are never asked again, and every trial continues from its
checkpoint. Per trial the driver reads only the rows it needs, never the whole study.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import optuna
import ray

from sweeper import artifacts, sql
from sweeper.expand import expand, trial_for
from sweeper.lease import DEFAULT_STALE_AFTER_S, Lease, requeue
from sweeper.spec import SweepSpec
from sweeper.store import (
    best_value,
    check_same_spec,
    counts,
    create_study,
    distributions,
    enqueue,
    load_study,
    open_storage,
    rdb,
    save_spec,
    study_exists,
)
from sweeper.tasks import (
    Trainer,
    run_remote,
    start_ray,
    stop_on_sigterm,
    warm_workers,
)

Progress = Callable[[dict[str, Any]], None]
RESULT_FIELDS = (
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
)
log = logging.getLogger(__name__)


def trial_dir(spec: SweepSpec, config_id: str, seed: int) -> str:
    """Where a trial keeps its checkpoints and results: an absolute path (Ray workers run
    elsewhere) or a URL."""
    return artifacts.join(spec.artifacts, spec.study, f"{config_id}-seed{seed}")


class Driver:
    """Runs one study to completion on Ray, side by side with any other drivers of it."""

    def __init__(
        self,
        study: optuna.Study,
        spec: SweepSpec,
        storage_url: str,
        max_parallel: int | None = None,
        progress: Progress | None = None,
        stop_at: float | None = None,
        stale_after: float = DEFAULT_STALE_AFTER_S,
        trainer: Trainer | None = None,
    ) -> None:
        self.stop_at = stop_at
        self.study = study
        self.spec = spec
        self.spec_dict = spec.model_dump(mode="json")
        self.storage_url = storage_url
        self.max_parallel = max_parallel
        self.progress = progress
        self.trainer = trainer
        self.dists = distributions(spec)
        self.lease = Lease(study, stale_after)
        self.in_flight: dict[ray.ObjectRef, Running] = {}
        self.started = time.time()
        self.done_at_start = counts(study)["complete"]
        self.last_recovery = -math.inf

    def recover(self) -> int:
        """Fail and re-enqueue the trials whose heartbeat is older than --stale-after (a
        killed driver's); a live driver's trials are never touched."""
        self.last_recovery = time.monotonic()
        return len(self.lease.recover())

    def _can_ask(self, c: dict[str, int]) -> bool:
        if self._stopped():
            return False
        if self.spec.search in ("grid", "guideline"):
            return c["waiting"] > 0
        made = sum(c.values()) - c["fail"]
        return c["waiting"] > 0 or made < (self.spec.budget or 0)

    def _next_trial(self) -> Running | None:
        """A claimed waiting trial, or (random/TPE) a new one; None when another driver
        claimed the waiting ones first."""
        got = self.lease.claim()
        if got is not None:
            return Running(*got)
        if self.spec.search not in ("random", "tpe"):
            return None
        trial = self.study.ask(fixed_distributions=self.dists)
        self.lease.hold(trial._trial_id, trial.number, new=True)
        return Running(trial._trial_id, trial.number, dict(trial.user_attrs), trial)

    def _dispatch(self) -> bool:
        run = self._next_trial()
        if run is None:
            return False
        if not {"config_id", "seed", "reward"} <= set(run.attrs):  # asked, or enqueued by an
            trial = run.live(self.study)  # older version: the identity comes from its params
            for name, dist in self.dists.items():
                if name not in trial.params:
                    trial._suggest(name, dist)
            params = dict(trial.params)
            config = trial_for(self.spec, params, int(params.pop("seed")))
            run.attrs.update(config_id=config.config_id, seed=config.seed, reward=config.reward)
            for k in ("config_id", "seed", "reward"):
                trial.set_user_attr(k, run.attrs[k])
        seed = int(run.attrs["seed"])
        directory = trial_dir(self.spec, run.attrs["config_id"], seed)
        ref = run_remote.options(
            num_cpus=self.spec.resources.cpus, num_gpus=self.spec.resources.gpus
        ).remote(
            self.spec_dict,
            run.attrs["reward"],
            seed,
            directory,
            self.storage_url,
            run.trial_id,
            self.trainer,
        )
        self.in_flight[ref] = run
        return True

    def _tell(self, run: Running, result: dict[str, Any]) -> None:
        try:
            if not _record_result(self.study, self.spec, run, result, self.lease.name):
                log.warning(
                    "trial %d was taken over by another driver (no heartbeat for %g s); its "
                    "result is dropped, the re-enqueued trial continues from its checkpoint",
                    run.number,
                    self.lease.stale_after,
                )
        finally:
            self.lease.release(run.trial_id)

    def _report(self, c: dict[str, int]) -> None:
        if not self.progress:
            return
        done_now = c["complete"] - self.done_at_start
        elapsed = time.time() - self.started
        left = c["waiting"] + c["running"]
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
        if counts(self.study)["waiting"] or self.spec.search != "grid":
            warm_workers(self.parallel_limit(), self.spec.resources.cpus)
        self.lease.start()
        try:
            if self.spec.search != "guideline":
                return self.drain()
            from sweeper.autotune import GuidelineTuner

            tuner = GuidelineTuner(self.study, self.spec, self.stop_at)
            while True:
                self.drain()
                if not tuner.advance():
                    return counts(self.study)
        finally:
            self.lease.stop()

    def _fill(self, limit: int) -> dict[str, int]:
        """Recover stale trials now and then, dispatch up to `limit`; the study's counts."""
        if time.monotonic() - self.last_recovery > self.lease.interval:
            self.recover()
        c = counts(self.study)
        while len(self.in_flight) < limit and self._can_ask(c):
            if not self._dispatch():
                break
            c["waiting"], c["running"] = max(0, c["waiting"] - 1), c["running"] + 1
        return c

    def drain(self) -> dict[str, int]:
        """Dispatch until every waiting (or, for random/TPE, budgeted) trial is told and no
        other driver still runs one (a killed driver's trials are taken over when stale)."""
        limit = self.parallel_limit()
        try:
            while True:
                c = self._fill(limit)
                self._report(c)
                if not self.in_flight:
                    if c["running"] == 0 or self._stopped():
                        break
                    time.sleep(self.lease.interval)  # other drivers' trials: wait for them
                    continue
                refs = list(self.in_flight)
                ready, _ = ray.wait(refs, num_returns=1, timeout=2.0)
                if ready:  # and any others that finished meanwhile
                    ready, _ = ray.wait(refs, num_returns=len(refs), timeout=0)
                for ref in ready:
                    run = self.in_flight.pop(ref)
                    try:
                        result = ray.get(ref)
                    except Exception as exc:  # the worker died more often than retried
                        result = {"state": "fail", "reason": f"worker failed: {exc}"[:500]}
                    self._tell(run, result)
        except KeyboardInterrupt:
            self.interrupt()
            raise
        final = counts(self.study)
        self._report(final)
        return final

    def _stopped(self) -> bool:
        """Whether a trial reached the sweep's stop_at (no new trial starts then)."""
        if self.stop_at is None:
            return False
        best = best_value(self.study)
        return best is not None and best >= self.stop_at

    def interrupt(self) -> None:
        """Stop running trials; mark them so that resume runs them again (from checkpoints)."""
        for ref, run in self.in_flight.items():
            ray.cancel(ref, force=True)
            reason = {"fail_reason": "interrupted by the user; re-enqueued"}
            if sql.finish(rdb(self.study), run.trial_id, "FAIL", None, reason, []):
                requeue(self.study, rdb(self.study).get_trial(run.trial_id))
            self.lease.release(run.trial_id)
        self.in_flight.clear()


@dataclass
class Running:
    """A trial this driver holds: its id, number and user attributes."""

    trial_id: int
    number: int
    attrs: dict[str, Any]
    trial: optuna.trial.Trial | None = None

    def live(self, study: optuna.Study) -> optuna.trial.Trial:
        """The Optuna trial (built when needed: it reads the whole trial back)."""
        if self.trial is None:
            self.trial = optuna.trial.Trial(study, self.trial_id)
        return self.trial


def _record_result(
    study: optuna.Study, spec: SweepSpec, run: Running, result: dict[str, Any], by: str
) -> bool:
    """Write a trial's result (and `by`, the driver that ran it) to the study and finish it,
    in one transaction; False when it was no longer RUNNING (taken over by another driver)."""
    state = result.get("state")
    objective = result.get("objective")
    if state == "complete" and not (
        isinstance(objective, (int, float)) and math.isfinite(objective)
    ):
        state, result = "fail", {"reason": f"the objective is {objective!r}, not a number"}
    if state != "complete":
        name = "PRUNED" if state == "pruned" else "FAIL"
        reason = {"fail_reason": result.get("reason", "unknown error")}
        return sql.finish(rdb(study), run.trial_id, name, None, reason, [])
    art = result["artifacts"]
    files = [f for f in (art["evaluation"], art["model"]) if artifacts.exists(f)]
    if files:  # for optuna-dashboard
        artifacts.attach_artifacts(run.live(study), files, spec.artifacts)
    attrs = {field: result[field] for field in RESULT_FIELDS} | {"driver": by}
    curve = [(int(step), float(v)) for step, v in result["curve"]]
    return sql.finish(rdb(study), run.trial_id, "COMPLETE", objective, attrs, curve)


def submit(
    spec: SweepSpec,
    storage_url: str | None = None,
    address: str | None = None,
    max_parallel: int | None = None,
    extend: bool = False,
    progress: Progress | None = None,
    stop_at: float | None = None,
    *,
    stale_after: float = DEFAULT_STALE_AFTER_S,
    trainer: Trainer | None = None,
) -> dict[str, int]:
    """Create (or extend) the study of `spec`, enqueue its grid and run it.

    With `stop_at`, no new trial starts once one reached that objective; trials of other
    drivers whose heartbeat is older than `stale_after` s are taken over; `trainer` replaces
    `run_trial` (benchmarks of the orchestration)."""
    url = storage_url or spec.storage
    study = prepare(spec, url, extend)
    options = {"stop_at": stop_at, "stale_after": stale_after, "trainer": trainer}
    return _run(study, spec, url, address, max_parallel, progress, **options)


def prepare(spec: SweepSpec, url: str, extend: bool = False) -> optuna.Study:
    """The study of `spec` in the storage, created or checked against the stored spec (and
    extended with `extend`), with its grid trials enqueued."""
    storage = open_storage(url)
    artifacts.check_writable(spec.artifacts)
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
    *,
    stale_after: float = DEFAULT_STALE_AFTER_S,
    trainer: Trainer | None = None,
) -> dict[str, int]:
    """Finish a stored study, or help the drivers already running it: leftover trials run
    again, finished ones never, live drivers' trials are left to them."""
    study, spec = load_study(name, open_storage(storage_url))
    if spec.search == "grid":
        enqueue(study, expand(spec))
    options = {"stale_after": stale_after, "trainer": trainer}
    return _run(study, spec, storage_url, address, max_parallel, progress, **options)


def _run(
    study: optuna.Study,
    spec: SweepSpec,
    url: str,
    address: str | None,
    max_parallel: int | None,
    progress: Progress | None,
    **options: Any,
) -> dict[str, int]:
    driver = Driver(study, spec, url, max_parallel, progress, **options)
    driver.recover()
    started = start_ray(address, spec)
    stop_on_sigterm()  # after ray.init, which installs its own SIGTERM handler
    try:
        return driver.run()
    finally:
        if started:
            ray.shutdown()


__all__ = ["Driver", "Trainer", "prepare", "resume", "submit"]
