"""The commands that read stored studies: explain, studies, status, results, report, video
and dashboard; the results' tables and CSV."""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from sweeper import results
from sweeper.autotune import trace
from sweeper.cli.common import StorageOpt, console, err, fail, progress_bar
from sweeper.errors import SweeperError
from sweeper.service import JOB_ATTR, job_state
from sweeper.study.lease import describe_drivers
from sweeper.study.store import (
    best_value,
    counts,
    load_study,
    open_storage,
    redact,
    retried,
    split_failures,
    study_names,
    study_sizes,
    trial_by_number,
)


def explain(study: str, storage: str = StorageOpt) -> None:
    """Print an autotune study's decisions: guideline, evidence, the rule that made each (as
    numbered in the rule table) and the next configuration."""
    try:
        s, spec = load_study(study, open_storage(storage))
    except SweeperError as exc:
        fail(exc)
    text = trace(s, spec)
    if text is None:
        fail(SweeperError(f"study {study!r} has no guideline decisions (search: {spec.search})"))
    sys.stdout.write(text + "\n")


def studies(storage: str = StorageOpt) -> None:
    """List the studies in a storage."""
    try:
        summaries = study_sizes(open_storage(storage))
    except SweeperError as exc:
        fail(exc)
    for name, n in summaries:
        console.print(f"{name}  trials={n}", highlight=False)


def status(study: str = typer.Argument(None), storage: str = StorageOpt) -> None:
    """Progress of one study (or all): trials by state (fail: failed for good; retried: earlier
    attempts that ran again), best objective, its drivers (host, pid, last heartbeat, trials
    held)."""
    try:
        store = open_storage(storage)
        names = [study] if study else study_names(store)
        for name in names:
            s, spec = load_study(name, store)
            c = counts(s)
            c = {k: v for k, v in split_failures(c, retried(s, c["fail"])).items() if v}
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
        fail(exc)


def results_cmd(
    study: str,
    storage: str = StorageOpt,
    by_config: bool = typer.Option(False, "--by-config", help="Mean ± SEM over seeds."),
    format: str = typer.Option("table", "--format", help="table, csv or json."),
    where: str = typer.Option(None, "--where", help='Filter, e.g. "success_rate > 0.5".'),
) -> None:
    """Trials (or configs) of a study with their metrics."""
    if format not in ("table", "csv", "json"):
        fail(SweeperError(f"--format {format!r}: use table, csv or json"))
    try:
        s, spec = load_study(study, open_storage(storage))
        records = results.trials(s, where)
    except SweeperError as exc:
        fail(exc)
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


def sem_text(sem: float | None) -> str:
    """A standard error as the table shows it: '—' where one seed leaves it undefined."""
    return "—" if sem is None else f"{sem:.3f}"


def config_metric_columns(metrics: dict[str, dict[str, float]], numeric: bool) -> dict:
    """A config's metrics as columns: "mean ± sem" strings for the table, or numbers in
    METRIC_mean and METRIC_sem columns (CSV: pandas and spreadsheets read them as numbers)."""
    if not numeric:
        return {k: f"{v['mean']:.3f} ± {sem_text(v['sem'])}" for k, v in metrics.items()}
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
        fail(exc)
    except OSError as exc:
        fail(SweeperError(f"--out {out!r}: cannot write the report there ({exc.strerror or exc})"))
    console.print(f"open {page}", highlight=False, soft_wrap=True)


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
        fail(SweeperError(f"--out {out!r}: the video is written as mp4; name it FILE.mp4"))
    if not Path(out).resolve().parent.is_dir():
        fail(SweeperError(f"--out {out!r}: no folder {str(Path(out).parent)!r}; create it first"))
    try:
        s, spec = load_study(study, open_storage(storage))
        found = trial_by_number(s, trial)
        if found is None:
            n = sum(counts(s).values())
            raise SweeperError(f"study {study!r} has no trial {trial} (trials 0-{n - 1})")
        policy = Policy(spec, found)
        from rich.progress import TimeRemainingColumn

        with progress_bar(f"filming trial {trial}", "frames", TimeRemainingColumn()) as bar:
            task = bar.add_task("video", total=None)
            n = record(
                policy,
                Path(out),
                episodes,
                (width, height),
                lambda done, total: bar.update(task, completed=done, total=total),
            )
    except SweeperError as exc:
        fail(exc)
    except OSError as exc:
        fail(SweeperError(f"--out {out!r}: cannot write the video there ({exc.strerror or exc})"))
    console.print(f"{out}: {n} frames, {episodes} episode(s)", highlight=False, soft_wrap=True)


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

    from sweeper.study.artifacts import artifact_store, check_location

    try:
        store = open_storage(storage)
        files = artifact_store(check_location(artifacts))
    except ValueError as exc:
        fail(SweeperError(f"--artifacts {str(exc).removeprefix('artifacts: ')}"))
    except SweeperError as exc:
        fail(exc)
    console.print(
        f"optuna-dashboard on http://{host}:{port}/ for {redact(storage)} (Ctrl-C stops it)",
        highlight=False,
    )
    run_server(store, host=host, port=port, artifact_store=files)
