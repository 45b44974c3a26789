"""The commands that run a study's trainings: validate (what a submit would run), submit,
resume, autotune and cancel; the sweep's live progress."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Iterator
from typing import Any

import typer

from sweeper import driver, preflight
from sweeper.autotune import trace
from sweeper.cli.common import StaleOpt, StorageOpt, console, err, fail, progress_bar
from sweeper.errors import SweeperError
from sweeper.expand import summary
from sweeper.search import policy_for
from sweeper.service import cancel as cancel_job
from sweeper.spec import load_spec, parse_spec
from sweeper.study.store import counts, load_study, open_storage


@contextlib.contextmanager
def sweep_progress() -> Iterator[driver.Progress]:
    """The sweep's live progress on stderr: a bar of trials done, those running, failed (for
    good), retried (earlier attempts that ran again) and pruned, and the driver's ETA (from the
    trials finished so far). The bar appears with the first progress, so a sweep refused before
    it starts prints its error alone. Where stderr is not a terminal (a log file of a sweep run
    with nohup), one timestamped line instead each time those counts change."""
    from rich.progress import TextColumn

    states = "running {task.fields[running]}  failed {task.fields[failed]}  retried "
    states += "{task.fields[retried]}  pruned "
    fields = TextColumn(states + "{task.fields[pruned]}  ETA {task.fields[eta]}")
    with contextlib.ExitStack() as stack:
        shown: list[Any] = []  # the bar and its task, once the first progress came
        last: list[tuple[int, ...]] = []  # the counts of the last plain line

        def show(p: dict[str, Any]) -> None:
            eta = f"{p['eta_s'] / 60:.1f} min" if p["eta_s"] is not None else "?"
            if not err.is_terminal:
                states = ("running", "failed", "retried", "pruned")
                now = (p["done"], p["done"] + p["left"], *(p[k] for k in states))
                if last != [now]:
                    last[:] = [now]
                    err.print(
                        f"{time.strftime('%Y-%m-%d %H:%M:%S')} trials {now[0]}/{now[1]} done  "
                        + "".join(f"{k} {n}  " for k, n in zip(states, now[2:]))
                        + f"ETA {eta}",
                        highlight=False,
                        soft_wrap=True,
                    )
                return
            if not shown:
                bar = stack.enter_context(progress_bar("trials", "done", fields))
                zero = {"running": 0, "failed": 0, "retried": 0, "pruned": 0, "eta": "?"}
                shown[:] = [bar, bar.add_task("sweep", total=None, **zero)]
            bar, task = shown
            bar.update(
                task,
                completed=p["done"],
                total=p["done"] + p["left"],
                running=p["running"],
                failed=p["failed"],
                retried=p["retried"],
                pruned=p["pruned"],
                eta=eta,
            )

        yield show


def outcome(final: dict[str, int]) -> str:
    """A finished sweep's trials: complete, failed for good, and earlier attempts (interrupted,
    taken over or failed) that ran again."""
    again = final.get("retried", 0)
    line = f"{final['complete']} complete, {final['fail']} failed"
    return line + (f" ({again} earlier attempts ran again)" if again else "")


def validate(file: str) -> None:
    """Check a sweep file and print its expansion (configs, seeds, trials, total steps)."""
    try:
        spec = load_spec(file)
        policy = policy_for(spec, file)
        preflight.check_values(spec, file)
        first = policy.first_trials()
        info = summary(spec, first, policy.planned(first))
    except SweeperError as exc:
        fail(exc)
    for k, v in info.items():
        console.print(f"{k:12} {v}", highlight=False)
    coefficients = effort_coefficients(spec.model)
    console.print(f"{'effort c_i':12} {coefficients}", highlight=False, soft_wrap=True)
    console.print(f"{'training':12} {training_settings(spec)}", highlight=False, soft_wrap=True)


def training_settings(spec: Any) -> str:
    """The algorithm and the keyword arguments its trials will get (the model's defaults with
    the sweep's hyperparameters and train options over them), as validate shows them."""
    from sweeper.trial import LinearDecay, algorithm_kwargs

    kwargs = algorithm_kwargs(spec)
    policy = dict(kwargs.pop("policy_kwargs", {}))
    normalised = policy.pop("features_extractor_class", None) is not None
    task_only = policy.pop("features_extractor_kwargs", {}).get("last") is not None
    lr = kwargs.get("learning_rate")
    if isinstance(lr, LinearDecay):
        kwargs["learning_rate"] = f"{lr.initial:g} falling linearly to 0"
    shown = ", ".join(f"{k}={v}" for k, v in {**kwargs, **policy}.items())
    parts = [f"{spec.train.algorithm} {shown}".rstrip(), f"{spec.train.n_envs} envs"]
    if normalised:
        parts.append("task observations normalised" if task_only else "observations normalised")
    if spec.train.normalize_returns:
        parts.append("returns normalised")
    return "; ".join(parts)


def effort_coefficients(model: Any) -> str:
    """The effort coefficients the trials of this model will use, as validate shows them."""
    from envs.model_declarations import MODELS
    from envs.rewards import AUTHORS_EFFORT

    if isinstance(model, str) and model in MODELS:
        own = MODELS[model].effort  # declared: no need to build the model again
    else:
        from envs.models import load_model

        try:
            own = load_model(model).effort
        except Exception as exc:  # the model is checked again, with its error, when trials run
            return f"unknown (the model does not load: {exc})"
    values = ", ".join(f"{k}={v:.4g}" for k, v in (own or AUTHORS_EFFORT).to_dict().items())
    return values + ("" if own else " (the authors' MoBL values: this model is not calibrated)")


def submit(
    file: str,
    address: str = typer.Option(None, help="Ray cluster address HOST:PORT (default: local)."),
    storage: str = typer.Option(
        None, envvar="SWEEPER_STORAGE", help="Storage URL (default: the spec's storage)."
    ),
    max_parallel: int = typer.Option(
        None, help="Trials at once (default: CPUs / cpus per trial)."
    ),
    extend: bool = typer.Option(False, help="Add new grid points or seeds to an existing study."),
    cluster: str = typer.Option(
        None, help="Run the driver on the cluster as a Ray Job: http://HEAD:8265."
    ),
    stale_after: float = StaleOpt,
) -> None:
    """Run every trial of a sweep file and record it in the study."""
    if cluster and address:
        fail(SweeperError("give --address (driver here) or --cluster (driver on the cluster)"))
    try:
        spec = load_spec(file)
        policy_for(spec, file)  # before anything is written
        preflight.check_values(spec, file)
        if cluster:
            from sweeper.service import submit_job

            job = submit_job(spec, storage or spec.storage, cluster, extend)
            console.print(
                f"study {spec.study}: driver submitted as Ray Job {job} on {cluster}; `sweeper "
                f"status {spec.study}` follows it, `sweeper cancel {spec.study}` stops it",
                highlight=False,
                soft_wrap=True,
            )
            return
        with sweep_progress() as show:
            final = driver.submit(
                spec, storage, address, max_parallel, extend, show, stale_after=stale_after
            )
    except SweeperError as exc:
        fail(exc)
    except KeyboardInterrupt:
        err.print("interrupted: running trials were re-enqueued; `sweeper resume` continues")
        raise typer.Exit(130) from None
    console.print(f"study {spec.study}: {outcome(final)}", highlight=False)


def resume(
    study: str,
    storage: str = StorageOpt,
    address: str = typer.Option(None, help="Ray cluster address HOST:PORT."),
    max_parallel: int = typer.Option(None),
    stale_after: float = StaleOpt,
) -> None:
    """Finish a stored study after a crash or Ctrl-C, or join the drivers running it; finished
    trials never run again, live drivers' trials are left to them."""
    try:
        _, spec = load_study(study, open_storage(storage))
        preflight.check_values(spec, f"the stored spec of study {study!r}")
        with sweep_progress() as show:
            final = driver.resume(
                study, storage, address, max_parallel, show, stale_after=stale_after
            )
    except SweeperError as exc:
        fail(exc)
    except KeyboardInterrupt:
        raise typer.Exit(130) from None
    console.print(f"study {study}: {outcome(final)}", highlight=False)


def autotune(
    task: str = typer.Option(..., "--task", help="pointing, tracking, choice_reaction, ..."),
    model: str = typer.Option("arm", "--model"),
    budget: int = typer.Option(
        None, "--budget", help="Most trainings to spend (default 10 rounds)."
    ),
    storage: str = StorageOpt,
    study: str = typer.Option(None, "--study", help="Study name (default autotune_TASK_MODEL)."),
    seeds: int = typer.Option(1, "--seeds", help="Seeds per round, trained in parallel."),
    steps: int = typer.Option(500_000, "--steps", help="Training steps per training."),
    address: str = typer.Option(None, help="Ray cluster address HOST:PORT."),
) -> None:
    """Tune the reward with the paper's guidelines G1-G5 until the task succeeds."""
    data = {
        "study": study or f"autotune_{task}_{model}",
        "task": task,
        "model": model,
        "search": "guideline",
        "budget": budget,
        "seeds": seeds,
        "train": {
            "total_timesteps": steps,
            "eval_every": max(steps // 10, 2048),
            "checkpoint_every": max(steps // 5, 1),
        },
        "storage": storage,
    }
    try:
        spec = parse_spec(data, "sweeper autotune")
        preflight.check_values(spec, "sweeper autotune")
        with sweep_progress() as show:
            driver.submit(spec, storage, address, None, False, show)
        s, _ = load_study(spec.study, open_storage(storage))
    except SweeperError as exc:
        fail(exc)
    except KeyboardInterrupt:
        raise typer.Exit(130) from None
    sys.stdout.write((trace(s, spec) or "") + "\n")


def cancel(study: str, storage: str = StorageOpt) -> None:
    """Stop a study submitted with --cluster: running trials are re-enqueued with their
    checkpoints, so `sweeper resume` (or submitting again) continues it."""
    try:
        s, _ = load_study(study, open_storage(storage))
        state = cancel_job(s)
        c = counts(s)
    except SweeperError as exc:
        fail(exc)
    console.print(
        f"study {study}: job {state}; {c['complete']} complete, {c['waiting']} waiting",
        highlight=False,
    )
