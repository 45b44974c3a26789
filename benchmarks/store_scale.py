"""Cost of the store and the driver as a study grows, without training.

    python benchmarks/store_scale.py [--json] [--sizes 1000 10000] [--storages sqlite postgresql]

For each size N and storage, a grid of N trials (N/10 bonus weights x 10 seeds):
enqueue_s: `prepare` (create the study, expand the grid, enqueue it).
dispatch_s_per_trial: wall time of the real driver draining the whole study on a local Ray, / N:
everything the driver does per trial (claim, dispatch, Ray round trip, result, tell, progress,
heartbeats, stale recovery). The trainer returns at once (`instant_trial`: no physics), but
its result is stored like a real one (user attributes, curve, artifacts, tell).
status_s, results_s: `sweeper status STUDY` and `sweeper results STUDY --format json` on the
finished study, run in this process through typer's runner (the command's work; Python's
start-up and imports, ~2 s, are not counted).
SQLite: a fresh file in a temporary folder; PostgreSQL: a fresh database on --pg (the
machine's server by default), created for the run and dropped afterwards.
Output: one JSON object per line (benchmarks/results/store_scale.json holds those lines).
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

import ray
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url
from typer.testing import CliRunner

from sweeper import driver
from sweeper.cli import app
from sweeper.result import TrialResult
from sweeper.spec import SweepSpec, parse_spec

os.environ.setdefault("RAY_AUTH_TOKEN", uuid.uuid4().hex)  # never ~/.ray/auth_token
PG = "postgresql+psycopg://postgres@127.0.0.1:5432/test"
SEEDS = 10
PARALLEL = 8  # trials in flight: Ray's round trips overlap, as on a cluster


def instant_trial(
    spec: SweepSpec, reward: dict[str, Any], seed: int, directory: Path, reporter: Any
) -> TrialResult:
    """A trainer that returns at once: a `TrialResult` as `run_trial`'s, no files."""
    steps = spec.train.total_timesteps
    objective = (reward["bonus_weight"] + seed) % 7 / 7  # in [0, 1), as a success rate
    return TrialResult(
        objective=objective,
        metrics={spec.objective_metric: objective},
        diagnostics={},
        applied_weights=reward,
        effort_coefficients={},
        curve=[[steps, objective]],
        steps=steps,
        resumed_from=None,
        attempts=[[0, steps]],
        wall_s=0.0,
        cpu_s=0.0,
        node=socket.gethostname(),
        artifacts={
            "evaluation": str(directory / "evaluation.json"),
            "model": str(directory / "model.zip"),
        },
    )


def spec_for(study: str, n: int, url: str, root: Path) -> SweepSpec:
    steps = 1024
    return parse_spec(
        {
            "study": study,
            "task": "pointing",
            "reward": {"bonus_weight": [float(i) for i in range(n // SEEDS)]},
            "seeds": list(range(SEEDS)),
            "train": {"total_timesteps": steps, "eval_every": steps, "checkpoint_every": steps},
            "storage": url,
            "artifacts": str(root / "runs"),
        }
    )


def timed_cli(*args: str) -> float:
    start = time.perf_counter()
    out = CliRunner().invoke(app, list(args))
    if out.exit_code != 0:
        raise RuntimeError(f"sweeper {' '.join(args)} failed: {out.output}")
    return time.perf_counter() - start


def measure(n: int, storage: str, url: str, root: Path) -> dict[str, Any]:
    study = f"scale_{n}_{uuid.uuid4().hex[:6]}"
    spec = spec_for(study, n, url, root)
    start = time.perf_counter()
    s = driver.prepare(spec, url)
    enqueue_s = time.perf_counter() - start
    d = driver.Driver(s, spec, url, PARALLEL, progress=lambda p: None, trainer=instant_trial)
    driver.warm_workers(PARALLEL, spec.resources.cpus)  # Ray's one-time start of workers
    start = time.perf_counter()
    final = d.run()
    drain_s = time.perf_counter() - start
    if final["complete"] != n:
        raise RuntimeError(f"{storage} {n}: {final}")
    return {
        "trials": n,
        "storage": storage,
        "enqueue_s": round(enqueue_s, 3),
        "dispatch_s_per_trial": round(drain_s / n, 5),
        "status_s": round(timed_cli("status", study, "--storage", url), 3),
        "results_s": round(timed_cli("results", study, "--storage", url, "--format", "json"), 3),
    }


def fresh_pg(server: str) -> tuple[str, Any]:
    """A new database on the server of `server`; returns its URL and a function dropping it."""
    name = f"store_scale_{uuid.uuid4().hex[:8]}"
    admin = create_engine(server, isolation_level="AUTOCOMMIT")
    with admin.connect() as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))

    def drop() -> None:
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()

    return make_url(server).set(database=name).render_as_string(hide_password=False), drop


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="one JSON line per size and storage")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000])
    ap.add_argument("--storages", nargs="+", default=["sqlite", "postgresql"])
    ap.add_argument("--pg", default=PG, help="PostgreSQL server URL (a database is created)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        driver.start_ray(None, spec_for("warm", 10, f"sqlite:///{root / 'w.db'}", root))
        try:
            for storage in args.storages:
                for n in args.sizes:
                    if storage == "sqlite":
                        url, drop = f"sqlite:///{root / f'{n}.db'}", (lambda: None)
                    else:
                        url, drop = fresh_pg(args.pg)
                    try:
                        row = measure(n, storage, url, root)
                    finally:
                        drop()
                    if args.json:
                        print(json.dumps(row), flush=True)
                    else:
                        print("  ".join(f"{k} {v}" for k, v in row.items()), flush=True)
        finally:
            ray.shutdown()


if __name__ == "__main__":
    main()
