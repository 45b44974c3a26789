"""How many seeds learn: N seeds of distance + bonus through the sweeper's own trial path.

    python benchmarks/learn_reliability.py --model mobl26 --task pointing --seeds 8
        [--budget 1500000] [--hyperparameters '{"learning_rate": 1e-4}']
        [--train '{"normalize_observations": true}'] [--need K] [--json]
        [--first 4,7] [--collect] [--state runs/reliability]

Writes a study (exponential distance 1 + bonus 8, 0.5 for tracking, 1 for remote control; no
effort; the model's PPO defaults with `--hyperparameters` over them, its number of envs;
`--train` adds `train` options such as `normalize_observations`, `normalize_returns`,
`learning_rate_schedule`, `n_envs`) in the `--state` folder and runs it with `sweeper submit`
(two trials at a time); the same command again continues the study where a crash left it and
never trains a finished seed again: seeds already in the committed results for the same model,
task, budget, defaults and CPU are not trained again (a later session, on a new machine without
this one's study, trains only the seeds still missing). `--need K` stops the run once more than
N - K seeds have missed the target (K of N can no longer reach it: a candidate that has failed
trains no further) and exits with status 1 (a queue goes on to the candidate's next task only
where it held); `--first` trains the seeds that failed under other defaults first, so that a
candidate that does not fix them stops early.
`--collect` only writes the results of the seeds finished so far (while the study runs
elsewhere). Each trial evaluates every 100k steps (5 episodes, 10 for remote control, as the
paper) and stops at 90% success (`train.stop_at`).

Per seed: the learning curve, the steps to 90% success (None: not within the budget) and the
final diagnostics, in `benchmarks/results/learn_reliability_runs.json`. Per (model, task,
budget, defaults, CPU): one line of `benchmarks/results/learn_reliability.json` with the share of
seeds that reached 90% and their median steps (a seed that did not counts as slower than all).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml
from results_file import read_lines, replace_lines  # beside this script

ROOT = Path(__file__).resolve().parent
RESULTS = ROOT / "results" / "learn_reliability.json"
RUNS = ROOT / "results" / "learn_reliability_runs.json"
STATE = ROOT.parent / "runs" / "reliability"  # the study and its trials (--state)
BONUS = {"tracking": 0.5, "remote_control": 1.0}  # the paper's; 8 elsewhere
EPISODES = {"remote_control": 10}  # evaluation episodes: the paper's; 5 elsewhere
TARGET = 0.9
EVAL_EVERY = 100_000
SWEEPER = [sys.executable, "-m", "sweeper.cli"]
POLL_S = 60.0  # how often a run looks whether --need can still be met


def cpu_name() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown"


def defaults_for(model: str, overrides: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    """The PPO defaults a line measures: the model's, `--hyperparameters` over them, and the
    train options that are on (the model's own normalisation and number of envs included; an
    option that is off, or 16 envs, is left out, as in the lines measured before the option
    existed)."""
    from envs.model_declarations import declared_n_envs
    from sweeper.trial import declared_normalization, ppo_defaults

    declared = {
        "normalize_observations": declared_normalization(model),
        "n_envs": declared_n_envs(model),
    }
    on = {
        k: v
        for k, v in {**declared, **options}.items()
        if v not in (None, False, "constant") and (k, v) != ("n_envs", 16)
    }
    return {**ppo_defaults(model), **overrides, **on}


def study_name(model: str, task: str, budget: int, defaults: dict[str, Any]) -> str:
    digest = hashlib.sha256(json.dumps(defaults, sort_keys=True).encode()).hexdigest()[:8]
    return f"reliability_{model}_{task}_{budget}_{digest}"


def write_spec(
    name: str, model: str, task: str, seeds: list[int], budget: int, hyper: dict, options: dict
) -> Path:
    spec = {
        "study": name,
        "task": task,
        "model": model,
        "reward": {
            "bonus_weight": BONUS.get(task, 8.0),
            "distance_kind": "exponential",
            "distance_weight": 1.0,
        },
        "seeds": seeds,
        "train": {
            "total_timesteps": budget,
            "eval_every": EVAL_EVERY,
            "checkpoint_every": EVAL_EVERY,
            "stop_at": TARGET,
            "hyperparameters": hyper,
            **options,
        },
        "evaluation": {"episodes": EPISODES.get(task, 5)},
        "storage": storage_url(),
        "artifacts": str(STATE / "trials"),
    }
    STATE.mkdir(parents=True, exist_ok=True)
    path = STATE / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def storage_url() -> str:
    return f"sqlite:///{STATE / 'reliability.db'}"


def run_study(path: Path, name: str, failed: Callable[[], bool] = lambda: False) -> None:
    """`sweeper submit` the study (`--extend` when it exists: more seeds, or a resume); the
    driver is stopped (SIGTERM: its running trials go back to the queue) once `failed()`."""
    from sweeper.study.storage import open_storage
    from sweeper.study.store import study_exists

    storage = storage_url()
    exists = study_exists(open_storage(storage), name)
    command = [*SWEEPER, "submit", str(path), "--storage", storage, "--max-parallel", "2"]
    driver = subprocess.Popen(command + (["--extend"] if exists else []))
    while driver.poll() is None:
        time.sleep(POLL_S)
        if failed():
            print(f"{name}: the target share is out of reach; stopping", flush=True)
            driver.send_signal(signal.SIGTERM)
            driver.wait()
            return
    if driver.returncode != 0:
        raise SystemExit(f"sweeper submit of {name} failed ({driver.returncode})")


def steps_to(curve: list[tuple[int, float]], target: float) -> int | None:
    return next((step for step, value in curve if value >= target), None)


def collect(name: str) -> list[dict[str, Any]]:
    """Per completed seed of the study: curve, steps to 90%, final metrics and diagnostics."""
    from sweeper.study.storage import open_storage
    from sweeper.study.store import load_study, study_exists, trials

    storage = open_storage(storage_url())
    if not study_exists(storage, name):
        return []
    study, _ = load_study(name, storage)
    runs = []
    for t in trials(study, ("COMPLETE",)):
        curve = sorted(t.intermediate_values.items())
        runs.append(
            {
                "seed": t.user_attrs["seed"],
                "curve": [[s, round(v, 3)] for s, v in curve],
                "steps_to_90": steps_to(curve, TARGET),
                "steps": t.user_attrs.get("steps"),
                "metrics": t.user_attrs.get("metrics"),
                "diagnostics": t.user_attrs.get("diagnostics"),
            }
        )
    return sorted(runs, key=lambda r: r["seed"])


def median_steps(values: list[int | None]) -> float | None:
    """The median, a seed that never reached the target counting as slower than every other
    (None when such a seed is the median)."""
    from learn_core_tasks import median_or_none  # beside this script

    return median_or_none(values)


def summary(model: str, task: str, budget: int, defaults: dict, runs: list[dict]) -> dict:
    reached = [r["steps_to_90"] for r in runs]
    return {
        "model": model,
        "task": task,
        "budget": budget,
        "seeds": [r["seed"] for r in runs],
        "steps_to_90": reached,
        "share": round(sum(s is not None for s in reached) / len(runs), 3) if runs else 0.0,
        "median_steps_to_90": median_steps(reached),
        "cpu": cpu_name(),
        "defaults": defaults,
    }


def key(line: dict) -> tuple:
    """One line per measurement: the same seeds on another CPU are other samples."""
    defaults = json.dumps(line["defaults"], sort_keys=True)
    return (line["model"], line["task"], line["budget"], defaults, line.get("cpu"))


def recorded_runs(line: dict) -> dict[int, dict]:
    """The runs the committed results hold for this line (same model, task, budget, defaults
    and CPU), by seed: a later session (a new machine, without this one's study) trains only
    the seeds still missing."""
    stored = next((x for x in read_lines(RUNS) if key(x) == key(line)), {"runs": []})
    return {r["seed"]: r for r in stored["runs"]}


def merge(path: Path, line: dict) -> None:
    """Replace the line of the same (model, task, budget, defaults, cpu) or add it."""
    replace_lines(path, [line], key)


def training_order(seeds: int, done: dict[int, Any], first: list[int]) -> list[int]:
    """The seeds 0..seeds-1 still to train, those in `first` before the others."""
    return sorted(set(range(seeds)) - set(done), key=lambda seed: (seed not in first, seed))


def main() -> None:
    global STATE
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="mobl26")
    parser.add_argument("--task", default="pointing")
    parser.add_argument("--seeds", type=int, default=8, help="seeds 0..N-1")
    parser.add_argument("--budget", type=int, default=1_500_000)
    parser.add_argument("--hyperparameters", default="{}", help="JSON over the PPO defaults")
    parser.add_argument(
        "--train", default="{}", help='JSON of train options: {"normalize_observations": true}'
    )
    parser.add_argument(
        "--need",
        type=int,
        help="stop once fewer than this many of the seeds can still reach 90%% (a candidate "
        "that can no longer meet the target trains no further)",
    )
    parser.add_argument(
        "--first",
        default="",
        help="seeds to train before the others, e.g. 4,7 (those that failed under other defaults)",
    )
    parser.add_argument("--json", action="store_true")
    parser.add_argument(
        "--collect", action="store_true", help="write the seeds finished so far; train nothing"
    )
    parser.add_argument("--state", type=Path, default=STATE, help="folder of the study")
    args = parser.parse_args()
    STATE = args.state.resolve()
    STATE.mkdir(parents=True, exist_ok=True)  # the storage lives there, studied or not
    overrides = json.loads(args.hyperparameters)
    options = json.loads(args.train)
    defaults = defaults_for(args.model, overrides, options)
    name = study_name(args.model, args.task, args.budget, defaults)
    ident = {"model": args.model, "task": args.task, "budget": args.budget}
    done = recorded_runs({**ident, "defaults": defaults, "cpu": cpu_name()})
    first = [int(seed) for seed in args.first.split(",") if seed]
    missing = training_order(args.seeds, done, first)

    def by_seed() -> dict[int, dict]:  # the committed seeds and the study's, the study's first
        return {**done, **{r["seed"]: r for r in collect(name)}}

    def failed() -> bool:  # more seeds missed the target than --need allows
        missed = sum(r["steps_to_90"] is None for r in by_seed().values())
        return args.need is not None and missed > args.seeds - args.need

    if not args.collect and missing and not failed():
        path = write_spec(name, args.model, args.task, missing, args.budget, overrides, options)
        run_study(path, name, failed)
    runs = [run for _, run in sorted(by_seed().items())]
    line = summary(args.model, args.task, args.budget, defaults, runs)
    merge(RESULTS, line)
    merge(
        RUNS,
        {**{k: line[k] for k in ("model", "task", "budget", "defaults", "cpu")}, "runs": runs},
    )
    if args.json:
        print(json.dumps(line))
    else:
        for r in runs:
            print(f"seed {r['seed']}: steps to 90% {r['steps_to_90']}, curve {r['curve']}")
        print(
            f"{args.model} {args.task}: {line['share']:.0%} of {len(runs)} seeds reach 90% "
            f"within {args.budget} steps, median {line['median_steps_to_90']}"
        )
    if failed():  # a queue runs a candidate's next task only where this one held
        sys.exit(f"--need {args.need} of {args.seeds} is out of reach")


if __name__ == "__main__":
    main()
