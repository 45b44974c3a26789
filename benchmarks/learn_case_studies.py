"""The paper's case studies on the compact arm: keyboard typing and remote control.

    python benchmarks/learn_case_studies.py [--json] [--tasks typing,remote_control]
        [--rewards distance+bonus,distance,bonus,...] [--seed 0]

Typing: PPO (16 batched envs, the sweeper's defaults) trains the right hand on its half of the
keyboard with the paper's reward (exponential distance w=1 + bonus w=30), practising 5 keys in
a row per episode (going on after a mistake or time-out, resting up to 1 s between keys) on a
keyboard shifted by up to 3 cm; every `--eval-every` steps both hands (the left one mirrored,
driven by the same policy) type the 50 fixed evaluation phrases key by key, and the character
error rate is measured. Evaluations fall on whole PPO rollouts and training never runs past
`--budget` (2M: every 249,856 steps, the last at 1,998,848).
`steps` / `wall_s`: the first evaluation with CER <= 10% (training wall time without the
evaluations), or the budget; `cer`: that evaluation's CER. With --json one line
{"typing": {"cer", "steps", "wall_s", ...}, "remote_control": {"success_rate", "steps",
"wall_s", ...}} (distance + bonus under the task's name, other rewards as "TASK_REWARD").

Remote control: the same PPO with distance (car-target and fingertip-joystick, w=1 each) +
bonus w=1 per step inside; every `--eval-every` steps 10 evaluation episodes (fixed seeds);
`steps` / `wall_s`: the first evaluation with 100% success, or the budget.
"""

from __future__ import annotations

import argparse
import json
import os
import time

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
N_ENVS = 16


def training_chunks(budget: int, eval_every: int) -> list[int]:
    """Steps to train before each evaluation: whole PPO rollouts (16 envs x n_steps), about
    `eval_every` each, the last ending at the last whole rollout within the budget (250,000
    and 2M: evaluations every 249,856 steps, the 8th at 1,998,848)."""
    from sweeper.trial import PPO_DEFAULTS

    rollout = N_ENVS * PPO_DEFAULTS["n_steps"]
    every, total = max(1, eval_every // rollout), budget // rollout
    if total < 1:
        raise SystemExit(f"--budget {budget}: at least one rollout of {rollout} steps")
    return [min(every, total - k) * rollout for k in range(0, total, every)]


def typing_cer(model, phrases: list[str], hands: int = 2) -> tuple[float, list[str]]:
    """CER of typing `phrases` key by key (total edits / total length), and what was typed."""
    from envs.phrases import levenshtein
    from envs.tasks.typing import type_phrases

    typed = type_phrases(lambda obs: model.predict(obs, deterministic=True)[0], phrases, hands)
    edits = sum(levenshtein(t, p) for t, p in zip(typed, phrases))
    return edits / sum(len(p) for p in phrases), typed


def learn_typing(reward: dict, budget: int, eval_every: int, seed: int = 0) -> dict:
    import torch
    from stable_baselines3 import PPO

    from envs.phrases import EVAL_PHRASES
    from envs.rewards import RewardConfig
    from envs.vector import BatchedVecEnv
    from sweeper.trial import PPO_DEFAULTS, without_log_files

    torch.set_num_threads(1)
    config = RewardConfig(distance_kind="exponential", **reward)
    practice = {
        "keys_per_episode": KEYS_PER_EPISODE,
        "keyboard_jitter": KEYBOARD_JITTER,
        "stop_at_mistake": STOP_AT_MISTAKE,
        "rest_between_keys": REST_BETWEEN_KEYS,
    }
    venv = BatchedVecEnv("typing", N_ENVS, reward=config, seed=seed * 1000, **practice)
    model = without_log_files(PPO("MlpPolicy", venv, seed=seed, verbose=0, **PPO_DEFAULTS))
    train_s, curve = 0.0, []
    for chunk in training_chunks(budget, eval_every):
        start = time.perf_counter()
        model.learn(chunk, reset_num_timesteps=False)
        train_s += time.perf_counter() - start
        cer, typed = typing_cer(model, EVAL_PHRASES)
        one_hand, _ = typing_cer(model, EVAL_PHRASES[:10], hands=1)
        curve.append([model.num_timesteps, round(cer, 4)])
        print(
            f"  typing {reward}: {model.num_timesteps} steps, CER {cer:.3f} (one hand "
            f"{one_hand:.3f}); {EVAL_PHRASES[0]!r} -> {typed[0]!r}",
            flush=True,
        )
        if os.environ.get("SAVE_MODEL"):
            model.save(os.environ["SAVE_MODEL"])
        if cer <= CER_TARGET:
            break
    return {
        "cer": curve[-1][1],
        "steps": int(model.num_timesteps),
        "wall_s": round(train_s, 1),
        "reached_target": curve[-1][1] <= CER_TARGET,
        "curve": curve,
    }


def learn_remote_control(
    reward: dict, task_kwargs: dict, budget: int, eval_every: int, seed: int = 0
) -> dict:
    import torch
    from stable_baselines3 import PPO

    import envs
    from envs.evaluation import evaluate
    from envs.rewards import RewardConfig
    from envs.vector import BatchedVecEnv
    from sweeper.trial import PPO_DEFAULTS, without_log_files

    torch.set_num_threads(1)
    config = RewardConfig(distance_kind="exponential", **reward)
    venv = BatchedVecEnv("remote_control", N_ENVS, reward=config, seed=seed * 1000, **task_kwargs)
    model = without_log_files(PPO("MlpPolicy", venv, seed=seed, verbose=0, **PPO_DEFAULTS))
    eval_env = envs.make("remote_control", reward=config, **task_kwargs)
    train_s, curve = 0.0, []
    for chunk in training_chunks(budget, eval_every):
        start = time.perf_counter()
        model.learn(chunk, reset_num_timesteps=False)
        train_s += time.perf_counter() - start
        metrics = evaluate(model, eval_env, 10, 12345)["metrics"]
        curve.append([model.num_timesteps, metrics["success_rate"], metrics["mean_distance"]])
        print(f"  remote control {reward} {task_kwargs}: {curve[-1]}", flush=True)
        if metrics["success_rate"] >= 1.0:
            break
    return {
        "success_rate": curve[-1][1],
        "mean_distance": round(curve[-1][2], 4),
        "steps": int(model.num_timesteps),
        "wall_s": round(train_s, 1),
        "curve": curve,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--tasks", default="typing,remote_control")
    ap.add_argument("--rewards", default="distance+bonus")
    ap.add_argument("--budget", type=int, default=2_000_000)
    ap.add_argument("--eval-every", type=int, default=250_000)
    ap.add_argument("--remote-budget", type=int, default=5_000_000)
    ap.add_argument("--seed", type=int, default=0, help="training seed (PPO and envs)")
    args = ap.parse_args()
    out: dict = {}
    tables = {"typing": TYPING_REWARDS, "remote_control": REMOTE_REWARDS}
    for task in args.tasks.split(","):  # check every name before training anything
        if task not in tables:
            raise SystemExit(f"--tasks {task!r}: choose typing or remote_control")
        for name in args.rewards.split(","):
            if name not in tables[task]:
                choices = ", ".join(tables[task])
                raise SystemExit(f"--rewards {name!r} for {task}: choose from {choices}")
    for task in args.tasks.split(","):
        rewards = tables[task]
        for name in args.rewards.split(","):
            key = task if name == "distance+bonus" else f"{task}_{name}"
            if task == "typing":
                out[key] = learn_typing(rewards[name], args.budget, args.eval_every, args.seed)
            else:
                reward, kwargs = rewards[name]
                budget = args.remote_budget
                out[key] = learn_remote_control(reward, kwargs, budget, args.eval_every, args.seed)
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(k, {m: v[m] for m in v if m != "curve"})


if __name__ == "__main__":
    main()
