"""The paper's effort sensitivity on choice reaction: success per effort model and weight.

    python benchmarks/effort_sensitivity.py [--model arm] [--seeds 2] [--steps N]
        [--efforts dc,ctc,jac,ejk] [--weights 0.5,2,10,20] [--workers 2] [--json]

Each (effort model, weight, seed) trains PPO on choice reaction (bonus 8 + exponential
distance 1 + the effort term, the model's own effort coefficients and PPO defaults) for
`--steps` (default per model, STEPS: ~2.3x the steps the learning benchmark's seeds needed to
90% success) and evaluates it as the paper does (5 deterministic episodes, fixed seed).
Finished runs, with the coefficients and defaults they trained under, are kept in
`benchmarks/results/effort_sensitivity_runs.json` and skipped when the benchmark is started
again under the same ones; a run interrupted midway continues from its last checkpoint
(every CHECKPOINT_EVERY steps, under `runs/bench/effort_sensitivity/`). Prints one line per model:
`{"model": ..., "task": "choice_reaction", "success": {"dc": {"0.5": s, ...}, ...}}`, s the
mean success rate over the seeds (per seed under "runs"), and writes those lines to
`benchmarks/results/effort_sensitivity.json` (the model's line after every finished run, so a
long benchmark's partial results can be read and committed while it runs).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from results_file import locked, write_whole  # noqa: E402 (beside this script)

from envs.calibration import COEFFICIENTS  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
RUNS = RESULTS / "effort_sensitivity_runs.json"
STATE = RESULTS.parent.parent / "runs" / "bench" / "effort_sensitivity"
TASK = "choice_reaction"
# arm: 90% at 160k-213k steps (learn_core_tasks.json); mobl26: at 512k-922k (median 717k)
STEPS = {"arm": 500_000, "mobl26": 1_600_000}
CHECKPOINT_EVERY = 25 * 16 * 256  # whole rollouts: chunks train exactly as one learn() call


def default_steps(model: str) -> int:
    """Steps per training for `model`: STEPS, a user model gets mobl26's budget."""
    return STEPS.get(model, STEPS["mobl26"])


def run_one(model: str, task: str, effort: str, weight: float, seed: int, steps: int) -> dict:
    """Train PPO on `task` with bonus 8 + exponential distance 1 + the effort term and evaluate
    it as the paper does; the run's record."""
    import torch
    from stable_baselines3 import PPO

    import envs
    from envs.evaluation import evaluate
    from envs.model_declarations import declared_n_envs
    from envs.rewards import RewardConfig
    from envs.vector import BatchedVecEnv
    from sweeper.trial import default_ppo, learn, model_defaults, without_log_files

    torch.set_num_threads(1)
    reward = RewardConfig(
        bonus_weight=8.0, distance_weight=1.0, effort_model=effort, effort_weight=weight
    )
    env = envs.make(task, model=model, reward=reward)
    c = env.unwrapped.sim.effort.coefficients
    coefficients = {n: getattr(c, n) for n in COEFFICIENTS[effort]}
    venv = BatchedVecEnv(
        task, declared_n_envs(model), model=model, reward=reward, seed=seed * 1000
    )
    run = {
        "model": model,
        "task": task,
        "effort": effort,
        "weight": weight,
        "seed": seed,
        "steps": steps,
        "coefficients": coefficients,
        "defaults": model_defaults(model),
    }
    digest = hashlib.sha1(repr(key(run)).encode()).hexdigest()[:10]  # the run's identity
    checkpoint = STATE / f"{model}_{effort}_{weight:g}_seed{seed}_{digest}.zip"
    if checkpoint.exists():  # an interrupted run: on from its last checkpoint
        policy = without_log_files(PPO.load(checkpoint, env=venv, device="cpu"))
        print(f"# {checkpoint.name}: continuing at {policy.num_timesteps}", flush=True)
    else:
        policy = default_ppo(model, venv, seed)
    while policy.num_timesteps < steps:
        learn(policy, min(CHECKPOINT_EVERY, steps - policy.num_timesteps))
        checkpoint.parent.mkdir(parents=True, exist_ok=True)
        policy.save(checkpoint)
    result = evaluate(policy, env, 5, 12345)
    checkpoint.unlink(missing_ok=True)
    return {
        **run,
        "success": result["metrics"]["success_rate"],
        "movement": result["diagnostics"].get("movement"),
    }


JOB_FIELDS = ("model", "task", "effort", "weight", "seed", "steps")


def key(run: dict) -> tuple:
    """A run's identity: a run under other coefficients or PPO defaults is another run."""
    coefficients = tuple(sorted(run["coefficients"].items()))
    return (
        run["model"],
        run["task"],
        run["effort"],
        float(run["weight"]),
        run["seed"],
        run["steps"],
        coefficients,
        json.dumps(run["defaults"], sort_keys=True),
    )


def coefficients_in_use(model: str, efforts: Iterable[str]) -> dict[str, dict[str, float]]:
    """effort model -> the c_i a training of it on `model` applies now (the model built once)."""
    from envs.models import BUILTIN
    from envs.rewards import AUTHORS_EFFORT

    c = BUILTIN[model]().effort or AUTHORS_EFFORT
    return {e: {n: getattr(c, n) for n in COEFFICIENTS[e]} for e in efforts}


def stored_runs(path: Path = RUNS) -> list[dict]:
    return json.loads(path.read_text()) if path.exists() else []


def store(run: dict, path: Path = RUNS) -> None:
    """Add a finished run to the kept runs (under a lock: several invocations may run)."""
    with locked(path):
        runs = [r for r in stored_runs(path) if key(r) != key(run)] + [run]
        write_whole(path, json.dumps(runs, indent=0) + "\n")


def summary(model: str, runs: list[dict], steps: int) -> dict:
    """The benchmark's line for one model: mean success per effort model and weight."""
    from sweeper.trial import model_defaults

    by_cell: dict[str, dict[str, list[float]]] = {}
    in_use = coefficients_in_use(model, COEFFICIENTS)
    defaults = model_defaults(model)
    for r in runs:
        if (r["model"], r["task"], r["steps"], r["defaults"]) == (
            model,
            TASK,
            steps,
            defaults,
        ) and r["coefficients"] == in_use[r["effort"]]:
            cell = by_cell.setdefault(r["effort"], {}).setdefault(f"{r['weight']:g}", [])
            cell.append(r["success"])
    return {
        "model": model,
        "task": TASK,
        "steps": steps,
        "defaults": defaults,
        "success": {
            e: {w: round(sum(v) / len(v), 3) for w, v in ws.items()} for e, ws in by_cell.items()
        },
        "runs": {e: {w: v for w, v in ws.items()} for e, ws in by_cell.items()},
    }


def write_line(model: str, steps: int) -> dict:
    """Merge the model's line, from every kept run, into effort_sensitivity.json."""
    line = summary(model, stored_runs(), steps)
    path = RESULTS / "effort_sensitivity.json"
    lines = path.read_text().splitlines() if path.exists() else []
    lines = [x for x in lines if json.loads(x)["model"] != model] + [json.dumps(line)]
    path.write_text("\n".join(lines) + "\n")
    return line


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="arm")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--steps", type=int, help="steps per training (default: per model, STEPS)")
    parser.add_argument("--efforts", default="dc,ctc,jac,ejk")
    parser.add_argument("--weights", default="0.5,2,10,20")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    args.steps = args.steps or default_steps(args.model)
    from sweeper.trial import model_defaults

    done = {key(r) for r in stored_runs()}
    efforts = args.efforts.split(",")
    in_use = coefficients_in_use(args.model, efforts)
    defaults = model_defaults(args.model)
    jobs = [  # seed by seed: a first seed of every cell before the second
        (args.model, TASK, effort, float(weight), seed, args.steps)
        for seed in range(args.seeds)
        for effort in efforts
        for weight in args.weights.split(",")
    ]
    todo = [
        job
        for job in jobs
        if key(dict(zip(JOB_FIELDS, job), coefficients=in_use[job[2]], defaults=defaults))
        not in done
    ]
    print(f"# {len(jobs) - len(todo)} of {len(jobs)} runs kept from earlier", flush=True)
    with ProcessPoolExecutor(args.workers) as pool:
        for future in as_completed([pool.submit(run_one, *job) for job in todo]):
            store(future.result())  # kept as each finishes
            write_line(args.model, args.steps)  # partial results readable while it runs
            print(f"# {future.result()}", flush=True)
    line = write_line(args.model, args.steps)
    if args.json:
        print(json.dumps(line))
        return
    for effort, weights in line["success"].items():
        print(effort, "  ".join(f"w={w}: {s:.2f}" for w, s in weights.items()))


if __name__ == "__main__":
    main()
