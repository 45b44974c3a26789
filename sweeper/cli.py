"""The `sweeper` command line: validate, submit, resume, autotune, explain, status, studies,
results, report, video, dashboard."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from sweeper import driver, results
from sweeper.autotune import trace
from sweeper.errors import SweeperError
from sweeper.expand import summary
from sweeper.lease import DEFAULT_STALE_AFTER_S, describe_drivers
from sweeper.search import policy_for
from sweeper.service import JOB_ATTR, job_state
from sweeper.service import cancel as cancel_job
from sweeper.spec import load_spec, parse_spec
from sweeper.store import (
    best_value,
    counts,
    load_study,
    open_storage,
    redact,
    study_names,
    study_sizes,
    trial_by_number,
)

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Reward-design sweeps for biomechanical user models.",
)
console = Console()
err = Console(stderr=True)
DEFAULT_STORAGE = "sqlite:///sweeps.db"
StorageOpt = typer.Option(
    DEFAULT_STORAGE, "--storage", envvar="SWEEPER_STORAGE", help="Optuna RDB storage URL."
)
StaleOpt = typer.Option(
    DEFAULT_STALE_AFTER_S,
    "--stale-after",
    min=1,
    help="Take over (fail, re-enqueue) trials whose heartbeat is older than SECONDS (give "
    "every driver of a study the same value).",
)


def _fail(exc: Exception) -> None:
    err.print(f"[red]error:[/red] {redact(str(exc))}", highlight=False, soft_wrap=True)
    raise typer.Exit(2)


@contextlib.contextmanager
def _sweep_progress() -> Iterator[driver.Progress]:
    """The sweep's live progress on stderr: a bar of trials done, those running, failed and
    pruned, and the driver's ETA (from the trials finished so far)."""
    from rich.progress import TextColumn

    states = "running {task.fields[running]}  failed {task.fields[failed]}  pruned "
    fields = TextColumn(states + "{task.fields[pruned]}  ETA {task.fields[eta]}")
    with _progress_bar("trials", "done", fields) as bar:
        task = bar.add_task("sweep", total=None, running=0, failed=0, pruned=0, eta="?")

        def show(p: dict[str, Any]) -> None:
            eta = f"{p['eta_s'] / 60:.1f} min" if p["eta_s"] is not None else "?"
            bar.update(
                task,
                completed=p["done"],
                total=p["done"] + p["left"],
                running=p["running"],
                failed=p["failed"],
                pruned=p["pruned"],
                eta=eta,
            )

        yield show


@app.command()
def validate(file: str) -> None:
    """Check a sweep file and print its expansion (configs, seeds, trials, total steps)."""
    try:
        spec = load_spec(file)
        policy = policy_for(spec)
        first = policy.first_trials()
        info = summary(spec, first, policy.planned(first))
    except SweeperError as exc:
        _fail(exc)
    for k, v in info.items():
        console.print(f"{k:12} {v}", highlight=False)
    coefficients = effort_coefficients(spec.model)
    console.print(f"{'effort c_i':12} {coefficients}", highlight=False, soft_wrap=True)


def effort_coefficients(model: Any) -> str:
    """The effort coefficients the trials of this model will use, as validate shows them."""
    from envs.models import load_model
    from envs.rewards import AUTHORS_EFFORT

    try:
        own = load_model(model).effort
    except Exception as exc:  # the model is checked again, with its error, when trials run
        return f"unknown (the model does not load: {exc})"
    values = ", ".join(f"{k}={v:.4g}" for k, v in (own or AUTHORS_EFFORT).to_dict().items())
    return values + ("" if own else " (the authors' MoBL values: this model is not calibrated)")


@app.command()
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
        _fail(SweeperError("give --address (driver here) or --cluster (driver on the cluster)"))
    try:
        spec = load_spec(file)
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
        with _sweep_progress() as show:
            final = driver.submit(
                spec, storage, address, max_parallel, extend, show, stale_after=stale_after
            )
    except SweeperError as exc:
        _fail(exc)
    except KeyboardInterrupt:
        err.print("interrupted: running trials were re-enqueued; `sweeper resume` continues")
        raise typer.Exit(130) from None
    console.print(f"study {spec.study}: {final['complete']} complete, {final['fail']} failed")


@app.command()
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
        with _sweep_progress() as show:
            final = driver.resume(
                study, storage, address, max_parallel, show, stale_after=stale_after
            )
    except SweeperError as exc:
        _fail(exc)
    except KeyboardInterrupt:
        raise typer.Exit(130) from None
    console.print(f"study {study}: {final['complete']} complete, {final['fail']} failed")


@app.command()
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
        with _sweep_progress() as show:
            driver.submit(spec, storage, address, None, False, show)
        s, _ = load_study(spec.study, open_storage(storage))
    except SweeperError as exc:
        _fail(exc)
    except KeyboardInterrupt:
        raise typer.Exit(130) from None
    sys.stdout.write((trace(s, spec) or "") + "\n")


@app.command()
def explain(study: str, storage: str = StorageOpt) -> None:
    """Print an autotune study's decisions: guideline, evidence, the rule that made each (as
    numbered in the rule table) and the next configuration."""
    try:
        s, spec = load_study(study, open_storage(storage))
    except SweeperError as exc:
        _fail(exc)
    text = trace(s, spec)
    if text is None:
        _fail(SweeperError(f"study {study!r} has no guideline decisions (search: {spec.search})"))
    sys.stdout.write(text + "\n")


@app.command()
def studies(storage: str = StorageOpt) -> None:
    """List the studies in a storage."""
    try:
        summaries = study_sizes(open_storage(storage))
    except SweeperError as exc:
        _fail(exc)
    for name, n in summaries:
        console.print(f"{name}  trials={n}", highlight=False)


@app.command()
def status(study: str = typer.Argument(None), storage: str = StorageOpt) -> None:
    """Progress of one study (or all): trials by state, best objective, its drivers (host,
    pid, last heartbeat, trials held)."""
    try:
        store = open_storage(storage)
        names = [study] if study else study_names(store)
        for name in names:
            s, spec = load_study(name, store)
            c = {k: v for k, v in counts(s).items() if v}
            best = best_value(s)
            job = s.user_attrs.get(JOB_ATTR)
            console.print(
                f"{name} ({spec.task}, {spec.search}): "
                + ", ".join(f"{k} {v}" for k, v in c.items())
                + (f"; best {spec.objective_metric} {best:.3f}" if best is not None else "")
                + (f"; job {job['job_id']} {job_state(s)}" if job else ""),
                highlight=False,
                soft_wrap=True,
            )
            for line in describe_drivers(s):
                console.print(f"  {line}", highlight=False, soft_wrap=True)
    except SweeperError as exc:
        _fail(exc)


@app.command()
def cancel(study: str, storage: str = StorageOpt) -> None:
    """Stop a study submitted with --cluster: running trials are re-enqueued with their
    checkpoints, so `sweeper resume` (or submitting again) continues it."""
    try:
        s, _ = load_study(study, open_storage(storage))
        state = cancel_job(s)
        c = counts(s)
    except SweeperError as exc:
        _fail(exc)
    console.print(
        f"study {study}: job {state}; {c['complete']} complete, {c['waiting']} waiting",
        highlight=False,
    )


@app.command(name="results")
def results_cmd(
    study: str,
    storage: str = StorageOpt,
    by_config: bool = typer.Option(False, "--by-config", help="Mean ± SEM over seeds."),
    format: str = typer.Option("table", "--format", help="table, csv or json."),
    where: str = typer.Option(None, "--where", help='Filter, e.g. "success_rate > 0.5".'),
) -> None:
    """Trials (or configs) of a study with their metrics."""
    if format not in ("table", "csv", "json"):
        _fail(SweeperError(f"--format {format!r}: use table, csv or json"))
    try:
        s, spec = load_study(study, open_storage(storage))
        records = results.trials(s, where)
    except SweeperError as exc:
        _fail(exc)
    if by_config:
        rows = results.by_config(records)
        if format == "json":
            sys.stdout.write(json.dumps({"study": study, "configs": rows}) + "\n")
            return
        flat = [
            {
                **r["params"],
                "config_id": r["config_id"],
                "n_seeds": r["n_seeds"],
                **config_metric_columns(r["metrics"], numeric=format == "csv"),
            }
            for r in rows
        ]
    else:
        if format == "json":
            keep = ("number", "state", "config_id", "seed", "params", "metrics", "diagnostics")
            out = [{k: r[k] for k in keep} for r in records]
            sys.stdout.write(json.dumps({"study": study, "trials": out}) + "\n")
            return
        flat = [
            {
                "number": r["number"],
                "state": r["state"],
                "seed": r["seed"],
                **r["params"],
                **{k: round(v, 3) for k, v in r["metrics"].items()},
            }
            for r in records
        ]
    _print_rows(flat, format, f"{study}: {spec.task}")


def config_metric_columns(metrics: dict[str, dict[str, float]], numeric: bool) -> dict:
    """A config's metrics as columns: "mean ± sem" strings for the table, or numbers in
    METRIC_mean and METRIC_sem columns (CSV: pandas and spreadsheets read them as numbers)."""
    if not numeric:
        return {k: f"{v['mean']:.3f} ± {v['sem']:.3f}" for k, v in metrics.items()}
    return {f"{k}_{part}": v[part] for k, v in metrics.items() for part in ("mean", "sem")}


def _print_rows(rows: list[dict[str, Any]], format: str, title: str) -> None:
    columns = list(dict.fromkeys(k for r in rows for k in r))
    if format == "csv":
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
        sys.stdout.write(buf.getvalue())
        return
    table = Table(title=title)
    for c in columns:
        table.add_column(c)
    for r in rows:
        table.add_row(*[str(r.get(c, "")) for c in columns])
    Console(width=200).print(table)


def _progress_bar(description: str, unit: str, *columns: Any) -> Any:
    """A rich progress bar on stderr: description, bar, "done/total unit", `columns`."""
    from rich.progress import BarColumn, Progress, TextColumn

    done = TextColumn("{task.completed}/{task.total} " + unit)
    return Progress(TextColumn(description), BarColumn(), done, *columns, console=err)


@app.command()
def report(
    study: str,
    out: str = typer.Option(..., "--out", help="Folder for index.html and the figures."),
    storage: str = StorageOpt,
    frames: bool = typer.Option(
        True, "--frames/--no-frames", help="Embed start/middle/end pictures per config."
    ),
) -> None:
    """The paper's figures for a study: a self-contained HTML page plus PNG/SVG figures."""
    from sweeper.report import build

    try:
        s, spec = load_study(study, open_storage(storage))
        page = build(s, spec, Path(out), frames, lambda msg: err.print(msg, highlight=False))
    except SweeperError as exc:
        _fail(exc)
    console.print(f"open {page}", highlight=False, soft_wrap=True)


@app.command()
def video(
    study: str,
    trial: int = typer.Argument(..., help="Trial number (see `sweeper results`)."),
    out: str = typer.Option(..., "--out", help="The mp4 file to write."),
    episodes: int = typer.Option(1, "--episodes", min=1, help="Evaluation episodes to film."),
    storage: str = StorageOpt,
    width: int = typer.Option(640, "--width", min=16),
    height: int = typer.Option(480, "--height", min=16),
) -> None:
    """Film a trained trial's evaluation episodes (offscreen MuJoCo rendering, 20 fps)."""
    from sweeper.video import Policy, record

    if Path(out).suffix.lower() != ".mp4":
        _fail(SweeperError(f"--out {out!r}: the video is written as mp4; name it FILE.mp4"))
    try:
        s, spec = load_study(study, open_storage(storage))
        found = trial_by_number(s, trial)
        if found is None:
            n = sum(counts(s).values())
            raise SweeperError(f"study {study!r} has no trial {trial} (trials 0-{n - 1})")
        policy = Policy(spec, found)
        from rich.progress import TimeRemainingColumn

        with _progress_bar(f"filming trial {trial}", "frames", TimeRemainingColumn()) as bar:
            task = bar.add_task("video", total=None)
            n = record(
                policy,
                Path(out),
                episodes,
                (width, height),
                lambda done, total: bar.update(task, completed=done, total=total),
            )
    except SweeperError as exc:
        _fail(exc)
    console.print(f"{out}: {n} frames, {episodes} episode(s)", highlight=False, soft_wrap=True)


@app.command()
def dashboard(
    storage: str = StorageOpt,
    host: str = typer.Option("127.0.0.1", "--host", help="Address to bind (loopback by default)."),
    port: int = typer.Option(8080, "--port"),
    artifacts: str = typer.Option(
        "runs", "--artifacts", help="The sweeps' artifacts: a folder or an fsspec URL (s3://...)."
    ),
) -> None:
    """Serve optuna-dashboard on the study storage with the artifact store of the sweeps."""
    from optuna_dashboard import run_server

    from sweeper.artifacts import artifact_store, check_location

    try:
        store = open_storage(storage)
        files = artifact_store(check_location(artifacts))
    except ValueError as exc:
        _fail(SweeperError(f"--artifacts {str(exc).removeprefix('artifacts: ')}"))
    except SweeperError as exc:
        _fail(exc)
    console.print(
        f"optuna-dashboard on http://{host}:{port}/ for {redact(storage)} (Ctrl-C stops it)",
        highlight=False,
    )
    run_server(store, host=host, port=port, artifact_store=files)


if __name__ == "__main__":
    app()
