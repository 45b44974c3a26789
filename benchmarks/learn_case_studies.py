"""The paper's case studies on a model: keyboard typing and remote control.

    python benchmarks/learn_case_studies.py [--model arm|mobl26] [--json]
        [--tasks typing,remote_control] [--rewards distance+bonus,distance,bonus,...]
        [--seeds N | --seed K ...] [--budget STEPS] [--remote-budget STEPS]
        [--hyperparameters '{"ent_coef": 0.01}'] [--typing-options '{"start_over_home_row": true}']
        [--remote-options '{"joystick_axis": "forward"}']

Typing: PPO (the model's batched envs and defaults from `sweeper.trial.default_ppo`) trains
the right hand on its half of the keyboard with the paper's reward (exponential distance w=1 +
bonus w=30), practising 5 keys in a row per episode (going on after a mistake or time-out,
resting up to 1 s between keys) on a keyboard shifted by up to 3 cm; every `--eval-every` steps
both hands (the left one mirrored, driven by the same policy) type the 50 fixed evaluation
phrases key by key, and the character error rate is measured. Evaluations fall on whole PPO
rollouts and training never runs past `--budget` (`arm` 2M: every 249,856 steps, the last at
1,998,848; `mobl26` 3M). `steps` / `wall_s`: the first evaluation with CER <= 10% (training
wall time without the evaluations), or the budget; `cer`: that evaluation's CER.

Remote control: the same PPO with distance (car-target and fingertip-joystick, w=1 each) +
bonus w=1 per step inside; every `--eval-every` steps 10 evaluation episodes (fixed seeds);
`steps` / `wall_s`: the first evaluation with 100% success, or the budget (5M).

Each finished (task and reward, seed) is merged into
`benchmarks/results/learn_case_studies[_MODEL].json`, one entry per task and reward
(distance + bonus under the task's name, other rewards as "TASK_REWARD") with its runs, one
per seed; seeds run in parallel, one per core. A run in progress saves its model and curve
after every evaluation under `runs/bench/` and continues from there when started again under
the same defaults; each run records the defaults it trained with, and a run the results hold
under the model's defaults now is not trained again. `--hyperparameters` (JSON over the model's
PPO defaults), `--typing-options` (typing task options, over the practice's own, in practice
and in the phrases) and `--remote-options` (remote control task options) train and store runs
apart: under the key followed by the JSON.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from results_file import merge_runs  # beside this script

os.environ.setdefault("OMP_NUM_THREADS", "1")

TYPING_REWARDS = {
    "distance+bonus": {"bonus_weight": 30.0, "distance_weight": 1.0},
    "distance+bonus+dc": {
        "bonus_weight": 30.0,
        "distance_weight": 1.0,
        "effort_model": "dc",
        "effort_weight": 1.0,
    },
    "distance": {"bonus_weight": 0.0, "distance_weight": 1.0},
    "bonus": {"bonus_weight": 30.0, "distance_weight": 0.0},
}
REMOTE_REWARDS = {
    "distance+bonus": ({"bonus_weight": 1.0, "distance_weight": 1.0}, {}),
    "distance+bonuses": (
        {"bonus_weight": 1.0, "distance_weight": 1.0},
        {"contact_bonus_weight": 1.0},
    ),
    "distance": ({"bonus_weight": 0.0, "distance_weight": 1.0}, {}),
    "bonus": ({"bonus_weight": 1.0, "distance_weight": 0.0}, {}),
    "bonuses": (
        {"bonus_weight": 1.0, "distance_weight": 0.0},
        {"contact_bonus_weight": 1.0, "joystick_distance_weight": 0.0},
    ),
}
CER_TARGET = 0.10
KEYS_PER_EPISODE = 5  # practice moving on from a pressed key, as typing a phrase needs
KEYBOARD_JITTER = 0.03  # practice on shifted keyboards: the mirrored hand's keys sit elsewhere
# practice goes on after a mistake or time-out, as typing a phrase does: when a mistake ended the
# episode, the states after a failure were never practised, and in phrases one miss led to the
# next (time-outs fell from 498 to 38 of 1,625 keys typed at 1.8M steps)
STOP_AT_MISTAKE = False
# between practice keys the arm rests for up to 1 s under its last excitation, as the idle hand
# does while the other one types (keys after the other hand's key: 91 instead of 123 of 968
# mistyped at 2M steps)
REST_BETWEEN_KEYS = 1.0
PRACTICE = {
    "keys_per_episode": KEYS_PER_EPISODE,
    "keyboard_jitter": KEYBOARD_JITTER,
    "stop_at_mistake": STOP_AT_MISTAKE,
    "rest_between_keys": REST_BETWEEN_KEYS,
}
ROOT = Path(__file__).resolve().parent
STATE = ROOT.parent / "runs" / "bench"
BUDGET = {"typing": {"arm": 2_000_000, "mobl26": 3_000_000}, "remote_control": 5_000_000}


def results_path(model: str) -> Path:
    suffix = "" if model == "arm" else f"_{model}"
    return ROOT / "results" / f"learn_case_studies{suffix}.json"


def training_chunks(
    budget: int, eval_every: int, arm: str = "arm", hyperparameters: dict | None = None
) -> list[int]:
    """Steps to train before each evaluation: whole PPO rollouts (n_envs x n_steps), about
    `eval_every` each, the last ending at the last whole rollout within the budget (250,000
    and 2M: evaluations every 249,856 steps, the 8th at 1,998,848)."""
    from sweeper.trial import model_defaults

    defaults = model_defaults(arm, hyperparameters)
    rollout = defaults["n_envs"] * defaults["n_steps"]
    every, total = max(1, eval_every // rollout), budget // rollout
    if total < 1:
        raise SystemExit(f"--budget {budget}: at least one rollout of {rollout} steps")
    return [min(every, total - k) * rollout for k in range(0, total, every)]


def practice_options(options: dict) -> dict:
    """The typing task's options in practice: `PRACTICE`, the options given over it."""
    return {**PRACTICE, **options}


def typing_cer(
    model, phrases: list[str], hands: int = 2, arm: str = "arm", **options
) -> tuple[float, list[str]]:
    """CER of typing `phrases` key by key (total edits / total length) on the typing task
    with `options`, and what was typed."""
    from envs.phrases import levenshtein
    from envs.tasks.typing import type_phrases

    def policy(obs):
        return model.predict(obs, deterministic=True)[0]

    typed = type_phrases(policy, phrases, hands, model=arm, **options)
    edits = sum(levenshtein(t, p) for t, p in zip(typed, phrases))
    return edits / sum(len(p) for p in phrases), typed


def resumable_training(
    state: Path, venv, arm: str, seed: int, hyper: dict, chunks: list[int], evaluate, done
):
    """Train (the model's PPO defaults, `hyper` over them) chunk by chunk with
    `evaluate(model) -> curve point` after each, until `done(point)` or the last chunk; the
    model and its progress (curve, training seconds) are saved under `state` after every
    evaluation, and a rerun continues from them."""
    from stable_baselines3 import PPO

    from sweeper.trial import default_ppo, learn, without_log_files

    if (state / "model.zip").exists():
        model = without_log_files(PPO.load(state / "model.zip", env=venv, device="cpu"))
        progress = json.loads((state / "progress.json").read_text())
        print(f"  {state.name}: continuing at {model.num_timesteps}", flush=True)
    else:
        model = default_ppo(arm, venv, seed, hyper)
        progress = {"train_s": 0.0, "curve": []}
    end = 0
    for chunk in chunks:
        end += chunk
        if progress["curve"] and done(progress["curve"][-1]):
            break
        if end <= model.num_timesteps:
            continue
        start = time.perf_counter()
        learn(model, end - model.num_timesteps)
        progress["train_s"] += time.perf_counter() - start
        progress["curve"].append(evaluate(model))
        print(f"  {state.name}: {progress['curve'][-1]}", flush=True)
        state.mkdir(parents=True, exist_ok=True)
        model.save(state / "model.zip")
        (state / "progress.json").write_text(json.dumps(progress))
    return model, progress


def training_envs(task: str, arm: str, reward: dict, seed: int, task_kwargs: dict) -> tuple:
    """The reward (exponential distance, `reward` over it) and the model's batched training
    simulations of a task, on one torch thread (seeds run one per core)."""
    import torch

    from envs.model_declarations import declared_n_envs
    from envs.rewards import RewardConfig
    from envs.vector import BatchedVecEnv

    torch.set_num_threads(1)
    config = RewardConfig(distance_kind="exponential", **reward)
    venv = BatchedVecEnv(
        task, declared_n_envs(arm), model=arm, reward=config, seed=seed * 1000, **task_kwargs
    )
    return config, venv


def learn_typing(
    arm: str,
    reward: dict,
    budget: int,
    eval_every: int,
    seed: int,
    hyper: dict,
    options: dict,
    state: Path,
) -> dict:
    from envs.phrases import EVAL_PHRASES
    from sweeper.trial import model_defaults

    _, venv = training_envs("typing", arm, reward, seed, practice_options(options))

    def evaluate(model) -> list:
        cer, typed = typing_cer(model, EVAL_PHRASES, arm=arm, **options)
        print(f"  {EVAL_PHRASES[0]!r} -> {typed[0]!r}", flush=True)
        return [model.num_timesteps, round(cer, 4)]

    chunks = training_chunks(budget, eval_every, arm, hyper)
    model, progress = resumable_training(
        state, venv, arm, seed, hyper, chunks, evaluate, lambda point: point[1] <= CER_TARGET
    )
    curve = progress["curve"]
    return {
        "seed": seed,
        "cer": curve[-1][1],
        "steps": int(model.num_timesteps),
        "wall_s": round(progress["train_s"], 1),
        "reached_target": curve[-1][1] <= CER_TARGET,
        "curve": curve,
        "defaults": model_defaults(arm, hyper),
        "practice": PRACTICE,
        **({"options": options} if options else {}),
    }


def kept(out: dict, task: str, name: str, seed: int, arm: str, hyper: dict, options: dict) -> bool:
    """Whether the results hold this run under the model's defaults now, `hyper` over them
    (and, for typing, today's practice, under the same typing `options`: runs from before
    practice ended as a truncation have none recorded)."""
    from learn_core_tasks import kept_run  # beside this script

    run = kept_run(out, result_key(task, name, hyper, options), seed, arm, hyper)
    if run is None or task != "typing":
        return run is not None
    return run.get("practice") == PRACTICE and run.get("options", {}) == options


def learn_remote_control(
    arm: str,
    reward: dict,
    task_kwargs: dict,
    budget: int,
    eval_every: int,
    seed: int,
    hyper: dict,
    state: Path,
) -> dict:
    import envs
    from envs.evaluation import evaluate as evaluate_policy
    from sweeper.trial import model_defaults

    config, venv = training_envs("remote_control", arm, reward, seed, task_kwargs)
    eval_env = envs.make("remote_control", model=arm, reward=config, **task_kwargs)

    def evaluate(model) -> list:
        metrics = evaluate_policy(model, eval_env, 10, 12345)["metrics"]
        return [model.num_timesteps, metrics["success_rate"], metrics["mean_distance"]]

    chunks = training_chunks(budget, eval_every, arm, hyper)
    model, progress = resumable_training(
        state, venv, arm, seed, hyper, chunks, evaluate, lambda point: point[1] >= 1.0
    )
    curve = progress["curve"]
    return {
        "seed": seed,
        "success_rate": curve[-1][1],
        "mean_distance": round(curve[-1][2], 4),
        "steps": int(model.num_timesteps),
        "wall_s": round(progress["train_s"], 1),
        "curve": curve,
        "defaults": model_defaults(arm, hyper),
    }


def run_job(arm: str, task: str, name: str, seed: int, args: argparse.Namespace) -> dict:
    """One (task, reward, seed): its run, continued from its saved state when there is one."""
    from learn_core_tasks import state_folder  # beside this script

    hyper, options = args.hyperparameters, task_options(task, args)
    run = f"case_{arm}_{task}_{name}_{seed}"
    if options:  # checkpoints apart from the default task's
        run += "_" + hashlib.sha256(json.dumps(options, sort_keys=True).encode()).hexdigest()[:8]
    state = state_folder(run, arm, hyper)
    if task == "typing":
        budget = args.budget or BUDGET["typing"].get(arm, BUDGET["typing"]["mobl26"])
        reward = TYPING_REWARDS[name]
        return learn_typing(arm, reward, budget, args.eval_every, seed, hyper, options, state)
    reward, kwargs = REMOTE_REWARDS[name]
    budget = args.remote_budget or BUDGET["remote_control"]
    kwargs = {**kwargs, **options}
    out = learn_remote_control(arm, reward, kwargs, budget, args.eval_every, seed, hyper, state)
    return {**out, **({"options": options} if options else {})}


def task_options(task: str, args: argparse.Namespace) -> dict:
    """The task options over the task's defaults that a run trains and is evaluated with."""
    return args.typing_options if task == "typing" else args.remote_options


def result_key(
    task: str, name: str, hyper: dict | None = None, options: dict | None = None
) -> str:
    """Where a task and reward's runs are stored: distance + bonus under the task's name, and
    runs under other PPO hyperparameters or task options with them after it
    (`typing {"ent_coef":0.01}`)."""
    key = task if name == "distance+bonus" else f"{task}_{name}"
    other = {**(hyper or {}), **(options or {})}
    return f"{key} {json.dumps(other, sort_keys=True, separators=(',', ':'))}" if other else key


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--model", default="arm")
    ap.add_argument("--tasks", default="typing,remote_control")
    ap.add_argument("--rewards", default="distance+bonus")
    ap.add_argument("--budget", type=int, help="typing (default: arm 2M, mobl26 3M)")
    ap.add_argument("--eval-every", type=int, default=250_000)
    ap.add_argument("--remote-budget", type=int, help="remote control (default 5M)")
    ap.add_argument("--seeds", type=int, default=1, help="seeds 0..N-1")
    ap.add_argument("--seed", type=int, action="append", help="only these seeds")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument(
        "--hyperparameters",
        type=json.loads,
        default={},
        help="JSON over the model's PPO defaults (runs stored apart, under the key and the JSON)",
    )
    ap.add_argument(
        "--typing-options",
        type=json.loads,
        default={},
        help="typing task options, in practice and phrases ('{\"start_over_home_row\": true}'); "
        "runs stored apart as with --hyperparameters",
    )
    ap.add_argument(
        "--remote-options",
        type=json.loads,
        default={},
        help='remote control task options (\'{"joystick_axis": "forward"}\'); runs stored '
        "apart as with --hyperparameters",
    )
    args = ap.parse_args()
    tables = {"typing": TYPING_REWARDS, "remote_control": REMOTE_REWARDS}
    tasks, names = args.tasks.split(","), args.rewards.split(",")
    for task in tasks:  # check every name before training anything
        if task not in tables:
            raise SystemExit(f"--tasks {task!r}: choose typing or remote_control")
        for name in names:
            if name not in tables[task]:
                choices = ", ".join(tables[task])
                raise SystemExit(f"--rewards {name!r} for {task}: choose from {choices}")
    seeds = args.seed if args.seed is not None else list(range(args.seeds))
    path = results_path(args.model)
    out = json.loads(path.read_text()) if path.exists() else {}
    every = [(task, name, seed) for task in tasks for name in names for seed in seeds]
    hyper = args.hyperparameters

    def key_of(task: str, name: str) -> str:
        return result_key(task, name, hyper, task_options(task, args))

    jobs = [
        (task, name, seed)
        for task, name, seed in every
        if not kept(out, task, name, seed, args.model, hyper, task_options(task, args))
    ]
    for task, name, seed in (job for job in every if job not in jobs):
        key = key_of(task, name)
        print(f"{key} seed {seed}: kept from the results (the same defaults)")
    with ProcessPoolExecutor(args.workers) as pool:
        futures = {job: pool.submit(run_job, args.model, *job, args) for job in jobs}
        for (task, name, _), future in futures.items():  # merged as each finishes
            out = merge_runs(path, key_of(task, name), [future.result()])
    keys = [key_of(t, n) for t in tasks for n in names]
    if args.json:
        print(json.dumps({k: out[k] for k in keys}))
        return
    for key in keys:
        for run in out[key]["runs"]:
            print(key, {m: v for m, v in run.items() if m != "curve"})


if __name__ == "__main__":
    main()
