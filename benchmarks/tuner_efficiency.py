"""Trainings until the first reward configuration reaches the success target:
guideline procedure vs random vs TPE search over the same space (pointing, choice reaction).

    python benchmarks/tuner_efficiency.py [--json] [--reps 3] [--budget 4] [--steps 350000]
        [--tasks T]

Every training is a real PPO training on the `arm` model (one seed, `--steps` steps) run by
the sweeper's trial runner. guideline: `search: guideline` from its own start;
guideline_bad_start: from JAC effort x 20 with distance x 0.1; random / tpe: Optuna samplers
over bonus log-uniform 0.1-100, distance kind, distance weight 0.1-10, effort model, effort
weight 0.05-20. `trainings` lists per repetition how many trainings it took (null: not within
the budget); repetitions differ in training seed and sampler seed.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import optuna

from sweeper import driver
from sweeper.spec import parse_spec
from sweeper.store import load_study, open_storage

TARGET = 0.9
SPACE = {
    "bonus_weight": {"loguniform": [0.1, 100]},
    "distance_kind": {"choice": ["absolute", "squared", "exponential"]},
    "distance_weight": {"loguniform": [0.1, 10]},
    "effort_model": {"choice": ["zero", "dc", "ctc", "jac", "ejk"]},
    "effort_weight": {"loguniform": [0.05, 20]},
}
BAD_START = {
    "bonus_weight": 8.0,
    "distance_kind": "exponential",
    "distance_weight": 0.1,
    "effort_model": "jac",
    "effort_weight": 20.0,
}


def base(root: Path, study: str, task: str, rep: int, steps: int, budget: int) -> dict:
    return {
        "study": study,
        "task": task,
        "seeds": [rep],
        "budget": budget,
        "train": {"total_timesteps": steps, "eval_every": steps // 8, "checkpoint_every": steps},
        "objective": "success_rate",
        "storage": f"sqlite:///{root / 'tuner.db'}",
        "artifacts": str(root / "runs"),
    }


def trainings_to_target(study: optuna.Study) -> int | None:
    """1-based count of trainings (in order) until the first one reaching the target."""
    done = sorted(
        (t for t in study.get_trials() if t.state.name in ("COMPLETE", "FAIL", "PRUNED")),
        key=lambda t: t.number,
    )
    for count, t in enumerate(done, 1):
        if t.value is not None and t.value >= TARGET:
            return count
    return None


def run(method: str, task: str, rep: int, args: argparse.Namespace, root: Path) -> int | None:
    name = f"{task}_{method}_{rep}"
    spec = base(root, name, task, rep, args.steps, args.budget)
    if method.startswith("guideline"):
        spec["search"] = "guideline"
        if method == "guideline_bad_start":
            spec["guideline"] = {"start": BAD_START}
    else:
        spec["search"] = method
        spec["reward"] = SPACE
    parsed = parse_spec(spec, name)
    # one training at a time: the count of trainings until success is what is compared
    driver.submit(parsed, max_parallel=1, stop_at=TARGET)
    study, _ = load_study(name, open_storage(parsed.storage))
    for t in sorted(study.get_trials(), key=lambda t: t.number):  # the trace, for the reader
        print(f"  {name} #{t.number}: {t.user_attrs.get('reward')} -> {t.value}", file=sys.stderr)
    return trainings_to_target(study)


def median(counts: list[int | None]) -> float | None:
    """The median with repetitions that never reached the target counted as worst; None when
    the median repetition did not reach it."""
    value = statistics.median([c if c is not None else float("inf") for c in counts])
    return None if value == float("inf") else value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--reps", type=int, default=3)
    parser.add_argument("--budget", type=int, default=4)
    parser.add_argument("--steps", type=int, default=350_000)
    parser.add_argument("--tasks", default="pointing,choice_reaction")
    parser.add_argument("--methods", default="guideline,guideline_bad_start,random,tpe")
    args = parser.parse_args()
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for task in args.tasks.split(","):
            out[task] = {}
            for method in args.methods.split(","):
                counts = [run(method, task, rep, args, Path(tmp)) for rep in range(args.reps)]
                out[task][method] = {"trainings": counts, "median": median(counts)}
                if not args.json:
                    print(task, method, out[task][method], flush=True)
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
