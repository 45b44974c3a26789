"""How fast PPO learns the core tasks on the compact arm: distance (exponential) + bonus.

    python benchmarks/learn_core_tasks.py [--json] [--seeds 3] [--tasks pointing,...]

Per seed: PPO (16 batched envs x 256 steps, batch 256, 10 epochs, [64, 64]) on one core, a
deterministic evaluation as in the paper (5 episodes, fixed seed) every `--eval-every` steps.
steps_to_90 / wall_s_to_90: first evaluation with success >= 90% (training wall time, without
the evaluations); final_success: the evaluation after two more rounds. Tracking reports the
final time inside and mean distance to the target surface. Seeds run in parallel, one per core.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

os.environ.setdefault("OMP_NUM_THREADS", "1")

BONUS = {"pointing": 8.0, "choice_reaction": 8.0, "tracking": 0.5}
BUDGET = {"pointing": 1_500_000, "choice_reaction": 10_000_000, "tracking": 1_000_000}


def evaluate(model, task: str, reward) -> dict:
    """The paper's protocol (5 episodes, fixed seed, deterministic), as the sweeper runs it."""
    import envs
    from sweeper.trial import evaluate as evaluate_policy

    return evaluate_policy(model, envs.make(task, reward=reward), 5, 12345)["metrics"]


def run_seed(task: str, seed: int, eval_every: int) -> dict:
    import torch
    from stable_baselines3 import PPO

    from envs.rewards import RewardConfig
    from envs.vector import BatchedVecEnv
    from sweeper.trial import PPO_DEFAULTS

    torch.set_num_threads(1)
    reward = RewardConfig(
        bonus_weight=BONUS[task], distance_kind="exponential", distance_weight=1.0
    )
    venv = BatchedVecEnv(task, 16, reward=reward, seed=seed * 1000)
    model = PPO("MlpPolicy", venv, seed=seed, verbose=0, **PPO_DEFAULTS)
    train_s, curve, reached, extra = 0.0, [], None, 0
    while model.num_timesteps < BUDGET[task]:
        start = time.perf_counter()
        model.learn(eval_every, reset_num_timesteps=False)
        train_s += time.perf_counter() - start
        metrics = evaluate(model, task, reward)
        curve.append((model.num_timesteps, metrics))
        if task == "tracking":
            continue
        if reached is None and metrics["success_rate"] >= 0.9:
            reached = (model.num_timesteps, train_s)
        elif reached is not None:
            extra += 1
            if extra >= 2:
                break
    final = curve[-1][1]
    if task == "tracking":
        return {
            "seed": seed,
            "time_inside": final["time_inside"],
            "mean_distance": final["mean_distance"],
            "steps": model.num_timesteps,
        }
    return {
        "seed": seed,
        "steps_to_90": reached[0] if reached else None,
        "wall_s_to_90": round(reached[1], 1) if reached else None,
        "final_success": final["success_rate"],
        "final_completion_time": final["completion_time"],
    }


def median_or_none(values: list) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--tasks", default="pointing,choice_reaction,tracking")
    parser.add_argument("--eval-every", type=int, default=50_000)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    tasks = args.tasks.split(",")
    jobs = [(t, s) for t in tasks for s in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        runs = list(pool.map(run_seed, *zip(*jobs), [args.eval_every] * len(jobs)))
    out: dict = {}
    for task in tasks:
        task_runs = [r for (t, _), r in zip(jobs, runs) if t == task]
        if task == "tracking":
            out[task] = {"runs": task_runs}
        else:
            out[task] = {
                "runs": task_runs,
                "median_steps_to_90": median_or_none([r["steps_to_90"] for r in task_runs]),
                "median_wall_s_to_90": median_or_none([r["wall_s_to_90"] for r in task_runs]),
            }
    if args.json:
        print(json.dumps(out))
        return
    for task, result in out.items():
        print(task)
        for r in result["runs"]:
            print("  ", r)
        if "median_steps_to_90" in result:
            print(
                f"   median steps to 90%: {result['median_steps_to_90']}, "
                f"median wall s: {result['median_wall_s_to_90']}"
            )


if __name__ == "__main__":
    main()
