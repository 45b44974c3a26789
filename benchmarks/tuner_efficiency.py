"""Trainings until the first reward configuration that reaches the task's target: the guideline
tuner from failing starts against random and TPE search over the paper's whole reward space.

    python benchmarks/tuner_efficiency.py [--json] [--out PATH] [--tasks T,...]
        [--methods guideline,random,tpe] [--starts S,...] [--reps 3] [--budget 8]
        [--steps N] [--workers 2] [--state DIR] [--table]

Every training is a real PPO training (one seed) on the `arm` model, run by the sweeper's driver
with `stop_at` = the task's target, one training at a time per unit of work:

- guideline: `search: guideline` from each failing start in STARTS (the same five for every
  task), training seed 0;
- random, tpe: `search: random|tpe` over `benchmarks/tuner_space.yaml` (bonus weight 0 or
  log-uniform [0.1, 50]; distance kind; distance weight 0 or log-uniform [0.05, 2]; effort
  model zero, DC, CTC, JAC or EJK; effort weight log-uniform [0.01, 20]); repetition r trains
  with seed r and seeds its sampler with r (TPE's first 5 trials are random ones).

A unit's count is the trainings (every seed's, a training run again after an interruption
once) up to and including the first configuration whose main metric reaches the target
(TASKS: success rate >= 0.9; tracking: time inside >= 0.8), null when the budget (the same B
trainings for every method) ran out first. Steps per training are the same for every method
of a task (TASKS, from the learning benchmarks; --steps overrides them for all tasks).

Each unit (task, method, start or repetition) is an Optuna study in SQLite under
`runs/bench/tuner/` (--state), run in a process of its own (--workers at once); a study
interrupted (Ctrl-C, SIGTERM, a killed process) continues where it stopped when the script
runs again, its trainings from their checkpoints. With --json each finished unit is merged
into `benchmarks/results/tuner_efficiency.json` (--out) under a file lock as it finishes and
skipped on the next run; at the end the JSON is printed:

    {"budget": B, "tasks": {TASK: {"steps", "target", "metric", "episodes",
        "guideline": {"starts": {START: trainings | null}, "traces": {START: text},
                      "rewards": {START: reward}},
        "random": {"trainings": [...], "seeds": [...]}, "tpe": {...}}},
     "summary": {pooled medians, a miss counting as B + 1; the guideline's success share}}

Without --json it prints the README table instead (--table: only that, from --out). Progress
and the guideline's decision traces (as `sweeper explain` prints them) are lines starting '#'.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import multiprocessing
import os
import signal
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import yaml
from tuner_results import (  # noqa: E402
    METHODS,
    STARTS,
    merge,
    read_results,
    record,
    shown,
    stored,
    summary,
    table,
)
from tuner_tasks import DEFAULT_TASKS, TASKS, starts  # noqa: E402

ROOT = Path(__file__).resolve().parent
RESULTS = ROOT / "results" / "tuner_efficiency.json"
SPACE = ROOT / "tuner_space.yaml"
STATE = ROOT.parent / "runs" / "bench" / "tuner"
NOT_RUN = "not run"  # the reason of a trial failed without training (stop_at reached)


@dataclass(frozen=True)
class Unit:
    """One guideline run from a start, or one repetition of random or TPE search."""

    task: str
    method: str
    key: str  # the start's name, or the repetition's number

    @property
    def name(self) -> str:
        return f"{self.task}.{self.method}.{self.key}"

    def study(self, steps: int, budget: int) -> str:
        """Its study's name: another number of steps or budget is another study."""
        return f"{self.name}.s{steps}.b{budget}"


def steps_of(task: str, args: argparse.Namespace) -> int:
    return args.steps or TASKS[task].steps


def unit_spec(unit: Unit, args: argparse.Namespace) -> dict[str, Any]:
    """The sweep spec of a unit (a mapping for `parse_spec`)."""
    task, steps = TASKS[unit.task], steps_of(unit.task, args)
    every = max(steps // 8, 512)  # the learning curve G3a reads; checkpoints as often
    name = unit.study(steps, args.budget)
    common = {
        "study": name,
        "task": unit.task,
        "model": "arm",
        "task_kwargs": task.task_kwargs,
        "budget": args.budget,
        "train": {"total_timesteps": steps, "eval_every": every, "checkpoint_every": every},
        "evaluation": {"episodes": task.episodes},
        "storage": f"sqlite:///{args.state / (name + '.db')}",
        "artifacts": str(args.state / "runs"),
    }
    if unit.method == "guideline":
        start = starts(unit.task)[unit.key]
        guideline = {"start": start, "params": {"success_target": task.target}}
        return {**common, "search": "guideline", "seeds": [0], "guideline": guideline}
    space = yaml.safe_load(SPACE.read_text())  # its reward space; the rest is set here
    return {**space, **common, "search": unit.method, "seeds": [int(unit.key)]}


def trainings_to_target(rows: list[Any], target: float) -> int | None:
    """Trainings (distinct configuration x seed) up to and including the first configuration
    whose completed trainings reached `target` on average over their seeds (in the order the
    configurations finished); None when none did. Trials failed without training (stop_at
    reached) are not counted."""
    ran = [
        t
        for t in sorted(rows, key=lambda t: t.number)
        if t.state.name in ("COMPLETE", "PRUNED", "FAIL")
        and not str(t.user_attrs.get("fail_reason", "")).startswith(NOT_RUN)
    ]
    done: dict[Any, list[Any]] = {}
    for t in ran:
        if t.state.name == "COMPLETE" and t.value is not None:
            done.setdefault(t.user_attrs.get("config_id"), []).append(t)
    for trials_of in sorted(done.values(), key=lambda ts: ts[-1].number):
        if statistics.mean(t.value for t in trials_of) >= target:
            last = trials_of[-1].number
            keys = {
                (t.user_attrs.get("config_id"), t.user_attrs.get("seed"))
                for t in ran
                if t.number <= last
            }
            return len(keys)
    return None


def finished(study: Any, unit: Unit, budget: int, target: float) -> bool:
    """Whether a unit's study has ended: the guidelines decided to stop, or random/TPE spent
    the budget or reached the target, with no trial left to run."""
    from sweeper.study.store import best_value, counts

    c = counts(study)
    if c["waiting"] or c["running"]:
        return False
    if unit.method == "guideline":
        decisions = study.user_attrs.get("decisions", [])
        return bool(decisions) and decisions[-1]["guideline"] == "stop"
    best = best_value(study)
    return c["complete"] + c["pruned"] >= budget or (best is not None and best >= target)


def outcome(unit: Unit, args: argparse.Namespace) -> dict[str, Any] | None:
    """A finished unit's result read from its study (no Ray); None while it is not finished."""
    from sweeper.autotune import trace
    from sweeper.spec import parse_spec
    from sweeper.study.store import load_study, open_storage, study_exists, trials

    spec = parse_spec(unit_spec(unit, args), unit.name)
    if not (args.state / f"{spec.study}.db").exists():
        return None
    storage = open_storage(spec.storage)
    if not study_exists(storage, spec.study):
        return None
    study, _ = load_study(spec.study, storage)
    target = TASKS[unit.task].target
    if not finished(study, unit, args.budget, target):
        return None
    rows = trials(study)
    result: dict[str, Any] = {"trainings": trainings_to_target(rows, target), "rows": rows}
    if unit.method == "guideline":
        result["trace"] = trace(study, spec)
        result["reward"] = spec.guideline.start
    return result


def say(text: str) -> None:
    for line in text.splitlines() or [""]:
        print(f"# {line}", flush=True)


def describe(unit: Unit, rows: list[Any]) -> list[str]:
    """One line per trial: its reward and objective."""
    lines = []
    for t in sorted(rows, key=lambda t: t.number):
        r = t.user_attrs.get("reward") or {}
        value = f"{t.value:.3f}" if t.value is not None else t.state.name
        if t.state.name == "FAIL":
            value += f" ({str(t.user_attrs.get('fail_reason', ''))[:70]})"
        effort = (
            f"{r.get('effort_model')} x {r.get('effort_weight', 0):.3g}"
            if r.get("effort_model", "zero") != "zero"
            else "no effort"
        )
        lines.append(
            f"{unit.name} #{t.number}: bonus "
            f"{r.get('bonus_weight', 0):.3g}, {r.get('distance_kind')} x "
            f"{r.get('distance_weight', 0):.3g}, {effort} -> {value}"
        )
    return lines


# ------------------------------------------------------------------------------------ results


def settings(task: str, args: argparse.Namespace) -> dict[str, Any]:
    """What a task's results were measured with (stored with them)."""
    from envs.tasks.declarations import declaration

    return {
        "steps": steps_of(task, args),
        "target": TASKS[task].target,
        "metric": declaration(task).main_metric,
        "episodes": TASKS[task].episodes,
    }


# ---------------------------------------------------------------------------------- running


def run_unit(unit: Unit, args: argparse.Namespace) -> None:
    """Run (or continue) one unit in this process; merge it with --json. Exit code 130 when
    interrupted (its study keeps what it did), 3 when another process runs it."""
    from sweeper import driver
    from sweeper.spec import parse_spec

    name = unit.name
    args.state.mkdir(parents=True, exist_ok=True)
    spec = parse_spec(unit_spec(unit, args), name)
    with open(args.state / f"{spec.study}.lock", "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            say(f"{name}: another process runs it; skipped")
            sys.exit(3)
        result = outcome(unit, args)
        if result is None:
            seen: list[tuple[int, int]] = []

            def progress(p: dict[str, Any]) -> None:
                now = (p["done"], p["failed"])
                if not seen or seen[-1] != now:
                    seen.append(now)
                    say(f"{name}: {p['done']} done, {p['running']} running, {p['failed']} failed")

            say(f"{name}: training ({spec.train.total_timesteps:,} steps each)")
            try:
                target = TASKS[unit.task].target
                driver.submit(spec, max_parallel=1, progress=progress, stop_at=target)
            except KeyboardInterrupt:
                say(f"{name}: interrupted; run again to continue")
                sys.exit(130)
            result = outcome(unit, args)
        if result is None:
            say(f"{name}: the study did not finish (see the trials above); run again")
            sys.exit(1)
        for line in describe(unit, result["rows"]):
            say(line)
        say(f"{name}: {shown(result['trainings'])} trainings to the target")
        if args.json:
            merge(args.out, args.budget, unit, result, settings(unit.task, args))


def units(args: argparse.Namespace) -> list[Unit]:
    out = []
    for task in args.tasks:
        for method in args.methods:
            if method == "guideline":
                out += [Unit(task, method, s) for s in args.starts]
            else:
                out += [Unit(task, method, str(r)) for r in range(args.reps)]
    return out


def run_all(pending: list[Unit], args: argparse.Namespace) -> None:
    """Run the units in processes of their own, `--workers` at a time. SIGTERM is passed on
    to them (they stop as the sweeper's driver does: trials re-enqueued, from checkpoints)."""
    ctx = multiprocessing.get_context("spawn")
    running: dict[Any, Unit] = {}
    terminated = False

    def on_sigterm(signum: int, frame: Any) -> None:
        nonlocal terminated
        terminated = True
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_sigterm)
    queue = list(pending)
    try:
        while queue or running:
            while queue and len(running) < args.workers:
                unit = queue.pop(0)
                proc = ctx.Process(target=run_unit, args=(unit, args), name=str(unit))
                proc.start()
                running[proc] = unit
            time.sleep(1.0)
            for proc in [p for p in running if not p.is_alive()]:
                unit = running.pop(proc)
                if proc.exitcode not in (0, 3):
                    say(f"{unit.name}: exit code {proc.exitcode}")
    except KeyboardInterrupt:
        say("interrupted: the running units stop and keep their studies; run again to continue")
        for proc in running:
            if terminated:
                proc.terminate()  # a terminal's Ctrl-C reached them already
        deadline = time.time() + 120
        for proc in running:
            proc.join(max(1.0, deadline - time.time()))
            if proc.is_alive():
                proc.terminate()
                proc.join(60)
        sys.exit(130)


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="merge into --out and print it")
    parser.add_argument("--out", type=Path, default=RESULTS, help="the results file")
    parser.add_argument("--tasks", default=",".join(DEFAULT_TASKS))
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--starts", default=",".join(STARTS))
    parser.add_argument("--reps", type=int, default=3, help="repetitions of random and TPE")
    parser.add_argument("--budget", type=int, default=8, help="trainings per unit at most")
    parser.add_argument("--steps", type=int, help="steps per training (default: per task)")
    parser.add_argument("--workers", type=int, default=2, help="units run at once")
    parser.add_argument("--state", type=Path, default=STATE, help="the units' studies")
    parser.add_argument("--table", action="store_true", help="print --out as the README table")
    args = parser.parse_args()
    args.tasks = args.tasks.split(",")
    args.methods = args.methods.split(",")
    args.starts = args.starts.split(",")
    args.state = args.state.resolve()
    for name, given, valid in (
        ("--tasks", args.tasks, TASKS),
        ("--methods", args.methods, METHODS),
        ("--starts", args.starts, STARTS),
    ):
        for value in given:
            if value not in valid:
                parser.error(f"{name}: {value!r} is not one of {', '.join(valid)}")
    if args.budget < 1 or args.reps < 1 or args.workers < 1:
        parser.error("--budget, --reps and --workers are at least 1")
    return args


def main() -> None:
    args = parse_args()
    if args.table:
        print(table(read_results(args.out, None)))
        return

    empty = {"budget": args.budget, "tasks": {}}
    out = read_results(args.out, args.budget) if args.json else empty
    pending = []
    for unit in units(args):
        name = unit.name
        if args.json and stored(out, unit):
            say(f"{name}: in {args.out}; skipped")
            continue
        result = outcome(unit, args)
        if result is None:
            pending.append(unit)
            continue
        say(f"{name}: finished before: {shown(result['trainings'])} trainings to the target")
        if args.json:
            merge(args.out, args.budget, unit, result, settings(unit.task, args))
    say(f"{len(pending)} units to run, {args.workers} at a time; studies in {args.state}")
    run_all(pending, args)

    if args.json:
        out = read_results(args.out, args.budget)
    else:
        for unit in units(args):
            result = outcome(unit, args)
            if result is not None:
                record(out, unit, result, settings(unit.task, args))
    wanted = {t: out["tasks"][t] for t in args.tasks if t in out["tasks"]}
    for task, entry in wanted.items():
        for start, text in entry.get("guideline", {}).get("traces", {}).items():
            say(f"{task} from {start}:")
            say("  " + (text or "no decisions").replace("\n", "\n  "))
    if args.json:
        print(json.dumps(out))
    else:
        print(table({**out, "tasks": wanted, "summary": summary({**out, "tasks": wanted})}))


if __name__ == "__main__":
    main()
