"""The driver: enqueue or ask trials, dispatch them as Ray tasks, wait, tell the study.

Nothing lives only in the driver: every trial it runs holds a lease with a heartbeat in the
store (`sweeper.study.lease`), so several drivers drain one study together and a killed driver's
trials are failed and re-enqueued by any driver once their heartbeat is older than
--stale-after; finished trials are never asked again, and every trial continues from its
checkpoint. Per trial the driver reads only the rows it needs, never the whole study.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from typing import Any

import ray

from sweeper.expand import trial_for
from sweeper.result import TrialResult
from sweeper.search import SearchPolicy, policy_for
from sweeper.spec import DEFAULT_STORAGE, SweepSpec, check_same_spec
from sweeper.study import artifacts
from sweeper.study.lease import DEFAULT_STALE_AFTER_S, Lease
from sweeper.study.store import (
    Claimed,
    Study,
    attach_artifacts,
    best_value,
    counts,
    create_or_load,
    enqueue,
    finish,
    identify,
    load_study,
    open_storage,
    retried,
    save_spec,
    split_failures,
    use_sampler,
)
from sweeper.tasks import (
    Trainer,
    check_reachable,
    run_remote,
    start_ray,
    stop_on_sigterm,
    warm_workers,
)

Progress = Callable[[dict[str, Any]], None]
log = logging.getLogger(__name__)


def trial_dir(spec: SweepSpec, config_id: str, seed: int) -> str:
    """Where a trial keeps its checkpoints and results: an absolute path (Ray workers run
    elsewhere) or a URL."""
    return artifacts.join(spec.artifacts, spec.study, f"{config_id}-seed{seed}")


class Driver:
    """Runs one study to completion on Ray, side by side with any other drivers of it; its
    search policy (by default the spec's) says which trials to run."""

    def __init__(
        self,
        study: Study,
        spec: SweepSpec,
        storage_url: str,
        max_parallel: int | None = None,
        progress: Progress | None = None,
        stop_at: float | None = None,
        stale_after: float = DEFAULT_STALE_AFTER_S,
        trainer: Trainer | None = None,
        policy: SearchPolicy | None = None,
    ) -> None:
        self.policy = policy or policy_for(spec)
        self.stop_at = stop_at
        self.study = study
        self.spec = spec
        self.spec_dict = spec.model_dump(mode="json")
        self.storage_url = storage_url
        self.max_parallel = max_parallel
        self.progress = progress
        self.trainer = trainer
        self.dists = self.policy.distributions()
        self.lease = Lease(study, stale_after)
        self.in_flight: dict[ray.ObjectRef, Claimed] = {}
        self.started = time.time()
        self.done_at_start = counts(study)["complete"]
        self.last_recovery = -math.inf
        self.retried_at: tuple[tuple[int, int], int] = ((0, -1), 0)  # (fail, trials): retried

    def recover(self) -> int:
        """Fail and re-enqueue the trials whose heartbeat is older than --stale-after (a
        killed driver's); a live driver's trials are never touched."""
        self.last_recovery = time.monotonic()
        return len(self.lease.recover())

    def _can_ask(self, c: dict[str, int]) -> bool:
        return not self._stopped() and self.policy.may_ask(c)

    def _next_trial(self) -> Claimed | None:
        """A claimed waiting trial, or one the policy asks for; None when another driver
        claimed the waiting ones first."""
        got = self.lease.claim()
        if got is not None:
            return got
        got = self.policy.ask(self.study)
        if got is not None:
            self.lease.hold(got.trial_id, got.number, new=True)
        return got

    def _identity(self, params: dict[str, Any]) -> dict[str, Any]:
        """A trial's identity from its params (an asked one, or one an older version
        enqueued)."""
        seed = int(params.pop("seed"))
        config = trial_for(self.spec, self.policy.reward_of(params), seed)
        return {"config_id": config.config_id, "seed": config.seed, "reward": config.reward}

    def _dispatch(self) -> bool:
        run = self._next_trial()
        if run is None:
            return False
        identify(self.study, run, self.dists, self._identity)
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

    def _tell(self, run: Claimed, result: dict[str, Any]) -> None:
        try:
            if not record_result(self.study, self.spec, run, result, self.lease.name):
                log.warning(
                    "trial %d was taken over by another driver (no heartbeat for %g s); its "
                    "result is dropped, the re-enqueued trial continues from its checkpoint",
                    run.number,
                    self.lease.stale_after,
                )
        finally:
            self.lease.release(run.trial_id)

    def split(self, c: dict[str, int]) -> dict[str, int]:
        """The study's counts `c` with its FAIL trials split into failed for good and
        `retried`; those that ran again are read again only when the FAIL or trial count
        changed."""
        now = (c["fail"], sum(c.values()))
        if self.retried_at[0] != now:
            self.retried_at = (now, retried(self.study, c["fail"]))
        return split_failures(c, self.retried_at[1])

    def _report(self, c: dict[str, int]) -> None:
        if not self.progress:
            return
        s = self.split(c)
        done_now = c["complete"] - self.done_at_start
        elapsed = time.time() - self.started
        left = self.policy.left(c)
        eta = elapsed / done_now * left if done_now else None
        self.progress(
            {
                "done": c["complete"],
                "running": len(self.in_flight),
                "failed": s["fail"],
                "retried": s["retried"],
                "pruned": c["pruned"],
                "left": left,
                "eta_s": eta,
            }
        )

    def parallel_limit(self) -> int:
        cpus = ray.cluster_resources().get("CPU", 1)  # all of them: warm-up tasks may hold some
        return self.max_parallel or max(1, int(cpus // self.spec.resources.cpus))

    def run(self) -> dict[str, int]:
        """Run the study to its end; Ctrl-C re-enqueues the running trials. Returns the study's
        trials by state, `fail` those that failed for good and `retried` those that ran again."""
        if counts(self.study)["waiting"] or self.policy.proposes:
            warm_workers(self.parallel_limit(), self.spec.resources.cpus)
        self.lease.start()
        try:
            while True:
                final = self.drain()
                if not self.policy.after_round(self.study, self.stop_at):
                    return final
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
        """Dispatch until the policy asks for no more trials, every one is told and no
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
        return self.split(final)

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
            self.lease.give_up(run.trial_id, "interrupted by the user; re-enqueued")
        self.in_flight.clear()


def record_result(
    study: Study, spec: SweepSpec, run: Claimed, outcome: dict[str, Any], by: str
) -> bool:
    """Write a worker's outcome ({'state': 'complete', 'result': TrialResult}, or a state
    'fail'/'pruned' with its 'reason') and `by`, the driver that ran it, to the study and finish
    the trial, in one transaction; False when it was no longer RUNNING (taken over)."""
    state = outcome.get("state")
    result: TrialResult | None = outcome.get("result")
    if state == "complete" and not (
        isinstance(result, TrialResult) and math.isfinite(result.objective)
    ):
        objective = getattr(result, "objective", None)
        state, outcome = "fail", {"reason": f"the objective is {objective!r}, not a number"}
    if state != "complete" or result is None:
        name = "PRUNED" if state == "pruned" else "FAIL"
        reason = {"fail_reason": outcome.get("reason", "unknown error")}
        return finish(study, run.trial_id, name, attrs=reason)
    art = result.artifacts
    files = [f for f in (art.get("evaluation"), art.get("model")) if f and artifacts.exists(f)]
    if files:  # for optuna-dashboard
        attach_artifacts(study, run, files, spec.artifacts)
    attrs = result.attrs() | {"driver": by}
    curve = [(int(step), float(v)) for step, v in result.curve]
    return finish(study, run.trial_id, "COMPLETE", result.objective, attrs, curve)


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
    check_reachable(address)
    study = prepare(spec, url, extend, local_workers=address is None)
    options = {"stop_at": stop_at, "stale_after": stale_after, "trainer": trainer}
    return _run(study, spec, url, address, max_parallel, progress, **options)


def prepare(spec: SweepSpec, url: str, extend: bool = False, local_workers: bool = True) -> Study:
    """The study of `spec` in the storage, created or checked against the stored spec (and
    extended with `extend`), with its search policy's first trials enqueued."""
    policy = policy_for(spec)
    artifacts.check_writable(spec.artifacts, local_workers)  # before the storage is made
    storage = open_storage(url)
    study, old = create_or_load(spec, storage, policy.sampler())
    if old is not None:
        check_same_spec(old, spec, extend)
        save_spec(study, spec)
    enqueue(study, policy.first_trials())  # any number of drivers at once: each trial once
    return study


def resume(
    name: str,
    storage_url: str = DEFAULT_STORAGE,
    address: str | None = None,
    max_parallel: int | None = None,
    progress: Progress | None = None,
    *,
    stale_after: float = DEFAULT_STALE_AFTER_S,
    trainer: Trainer | None = None,
) -> dict[str, int]:
    """Finish a stored study, or help the drivers already running it: leftover trials run
    again, finished ones never, live drivers' trials are left to them."""
    check_reachable(address)
    study, spec = load_study(name, open_storage(storage_url))
    policy = policy_for(spec)
    use_sampler(study, policy.sampler())
    enqueue(study, policy.first_trials())
    options = {"stale_after": stale_after, "trainer": trainer}
    return _run(study, spec, storage_url, address, max_parallel, progress, **options)


def _run(
    study: Study,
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
