"""How fast PPO learns the core tasks on a model: distance (exponential) + bonus.

    python benchmarks/learn_core_tasks.py [--model arm|mobl26] [--tasks pointing ...]
        [--seed K | --seeds 3] [--json]

Per seed: PPO (the model's batched envs and defaults from
`sweeper.trial.default_ppo`) on one core, a deterministic evaluation as in the paper (5
episodes, fixed seed) every `--eval-every` steps. steps_to_90 / wall_s_to_90: first evaluation
with success >= 90% (training wall time, without the evaluations); final_success: the
evaluation after two more rounds. Tracking reports the final time inside and mean distance to
the target surface. Seeds run in parallel, one per core.

Each finished (task, seed) is merged into `benchmarks/results/learn_core_tasks[_MODEL].json`;
each run records the defaults it trained with (`sweeper.trial.model_defaults`), and a (task,
seed) the results hold under the model's defaults now is not trained again. A run in progress
checkpoints after every evaluation under `runs/bench/` and continues from there when started
again under the same defaults (hours-long mobl26 runs fit around interruptions).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from results_file import merge_runs  # beside this script

os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parent
STATE = ROOT.parent / "runs" / "bench"
BONUS = {"pointing": 8.0, "choice_reaction": 8.0, "tracking": 0.5}
BUDGET = {
    "arm": {"pointing": 1_500_000, "choice_reaction": 10_000_000, "tracking": 1_000_000},
    "mobl26": {"pointing": 5_000_000, "choice_reaction": 10_000_000, "tracking": 3_000_000},
}
EVAL_EVERY = {"arm": 50_000, "mobl26": 100_000}


def results_path(model: str) -> Path:
    suffix = "" if model == "arm" else f"_{model}"
    return ROOT / "results" / f"learn_core_tasks{suffix}.json"


def state_folder(name: str, arm: str, hyperparameters: dict | None = None) -> Path:
    """Where a run in progress checkpoints: named after the run and a digest of the model's
    defaults (`hyperparameters` over them), so that a run under other defaults starts afresh
    instead of continuing it."""
    from sweeper.trial import model_defaults

    defaults = model_defaults(arm, hyperparameters)
    digest = hashlib.sha256(json.dumps(defaults, sort_keys=True).encode())
    return STATE / f"{name}_{digest.hexdigest()[:8]}"


def evaluate(model, task: str, reward, arm: str) -> dict:
    """The paper's protocol (5 episodes, fixed seed, deterministic), as the sweeper runs it."""
    import envs
    from envs.evaluation import evaluate as evaluate_policy

    return evaluate_policy(model, envs.make(task, model=arm, reward=reward), 5, 12345)["metrics"]


def run_seed(arm: str, task: str, seed: int, eval_every: int) -> dict:
    import torch
    from stable_baselines3 import PPO

    from envs.model_declarations import declared_n_envs
    from envs.rewards import RewardConfig
    from envs.tasks.declarations import BUILTIN
    from envs.vector import BatchedVecEnv
    from sweeper.trial import default_ppo, learn, model_defaults, without_log_files

    torch.set_num_threads(1)
    reward = RewardConfig(
        bonus_weight=BONUS[task], distance_kind="exponential", distance_weight=1.0
    )
    venv = BatchedVecEnv(task, declared_n_envs(arm), model=arm, reward=reward, seed=seed * 1000)
    state = state_folder(f"{arm}_{task}_{seed}", arm)
    if (state / "model.zip").exists():  # continue an interrupted run
        model = without_log_files(PPO.load(state / "model.zip", env=venv, device="cpu"))
        progress = json.loads((state / "progress.json").read_text())
        print(f"{arm} {task} seed {seed}: continuing at {model.num_timesteps}", flush=True)
    else:
        model = default_ppo(arm, venv, seed)
        progress = {"train_s": 0.0, "curve": [], "reached": None, "extra": 0}
    budget = BUDGET.get(arm, BUDGET["mobl26"])[task]
    while model.num_timesteps < budget:
        start = time.perf_counter()
        learn(model, eval_every)
        progress["train_s"] += time.perf_counter() - start
        metrics = evaluate(model, task, reward, arm)
        progress["curve"].append([model.num_timesteps, metrics[BUILTIN[task].main_metric]])
        print(f"{arm} {task} seed {seed}: {progress['curve'][-1]}", flush=True)
        if task != "tracking":
            if progress["reached"] is None and metrics["success_rate"] >= 0.9:
                progress["reached"] = [model.num_timesteps, progress["train_s"]]
            elif progress["reached"] is not None:
                progress["extra"] += 1
        progress["final"] = metrics
        state.mkdir(parents=True, exist_ok=True)
        model.save(state / "model.zip")
        (state / "progress.json").write_text(json.dumps(progress))
        if progress["extra"] >= 2:
            break
    final, reached = progress["final"], progress["reached"]
    common = {
        "seed": seed,
        "steps": model.num_timesteps,
        "curve": progress["curve"],
        "defaults": model_defaults(arm),
    }
    if task == "tracking":
        return {
            **common,
            "time_inside": final["time_inside"],
            "mean_distance": final["mean_distance"],
            "wall_s": round(progress["train_s"], 1),
        }
    return {
        **common,
        "steps_to_90": reached[0] if reached else None,
        "wall_s_to_90": round(reached[1], 1) if reached else None,
        "final_success": final["success_rate"],
        "final_completion_time": final["completion_time"],
    }


def kept_run(
    out: dict, key: str, seed: int, arm: str, hyperparameters: dict | None = None
) -> dict | None:
    """The stored run of (`key`, `seed`) when it trained under the model's defaults now
    (`hyperparameters` over them; the benchmark started again does not train it again); None
    otherwise."""
    from sweeper.trial import model_defaults

    runs = out.get(key, {}).get("runs", [])
    run = next((r for r in runs if r["seed"] == seed), None)
    return run if run and run.get("defaults") == model_defaults(arm, hyperparameters) else None


def median_or_none(values: list) -> float | None:
    """The median, a seed that never reached the target counting as slower than every other
    (None when that seed is the median)."""
    if not values:
        return None
    ranked = sorted(values, key=lambda v: math.inf if v is None else v)
    middle = len(ranked) // 2
    pair = ranked[middle - 1 : middle + 1] if len(ranked) % 2 == 0 else [ranked[middle]]
    return None if None in pair else statistics.mean(pair)


def medians_to_90(task: str, runs: list[dict]) -> dict:
    """A task's median steps and wall time to 90% success over its seeds (none for tracking,
    which has no success)."""
    if task == "tracking":
        return {}
    return {
        "median_steps_to_90": median_or_none([r["steps_to_90"] for r in runs]),
        "median_wall_s_to_90": median_or_none([r["wall_s_to_90"] for r in runs]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--model", default="arm")
    parser.add_argument("--tasks", nargs="+", default=["pointing", "choice_reaction", "tracking"])
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1")
    parser.add_argument("--seed", type=int, action="append", help="only these seeds")
    parser.add_argument("--eval-every", type=int)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    tasks = [t for arg in args.tasks for t in arg.split(",")]
    seeds = args.seed if args.seed is not None else list(range(args.seeds))
    eval_every = args.eval_every or EVAL_EVERY.get(args.model, EVAL_EVERY["mobl26"])
    path = results_path(args.model)
    out = json.loads(path.read_text()) if path.exists() else {}
    jobs = [(t, s) for t in tasks for s in seeds if not kept_run(out, t, s, args.model)]
    for task, seed in sorted(set((t, s) for t in tasks for s in seeds) - set(jobs)):
        print(f"{args.model} {task} seed {seed}: kept from the results (the same defaults)")
    with ProcessPoolExecutor(args.workers) as pool:
        futures = {
            job: pool.submit(run_seed, args.model, job[0], job[1], eval_every) for job in jobs
        }
        for (task, _), future in futures.items():  # merged as each finishes, in job order
            out = merge_runs(path, task, [future.result()], medians_to_90)
    if args.json:
        print(json.dumps({t: out[t] for t in tasks}))
        return
    for task in tasks:
        print(task)
        for r in out[task]["runs"]:
            print("  ", {k: v for k, v in r.items() if k != "curve"})
        if "median_steps_to_90" in out[task]:
            print(
                f"   median steps to 90%: {out[task]['median_steps_to_90']}, "
                f"median wall s: {out[task]['median_wall_s_to_90']}"
            )


if __name__ == "__main__":
    main()
