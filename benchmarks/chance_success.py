"""How often an untrained policy's exploration completes a trial by chance, per model and task.

    python benchmarks/chance_success.py [--models arm mobl26] [--tasks choice_reaction pointing]
        [--episodes 32] [--log-std-init X] [--json]

The policy is PPO's as `sweeper.trial.default_ppo` builds it for the model (seed 0, the model's
batched envs), sampled as in its first rollouts (its exploration noise included; the reward,
bonus 8 alone, does not change the actions). Per model and task, over `--episodes` episodes:
the share of trials completed, for choice reaction the share of trials with a press of
another button, and `movement`, the fingertip's path length per second (m/s, the episodes'
mean): how far the exploration carries the hand. It tells whether a bonus alone can be found
without a distance term to guide the search (the README's "where `arm` differs"; `--tasks
typing`: one key per episode, as the paper's). `--log-std-init` samples with another
exploration noise than the model's default (the policy's log standard deviation; `arm`'s is 0,
`mobl26`'s -1), so the noise and the body can be told apart. Each (model, task, log std)
replaces its line of `benchmarks/results/chance_success.json` (one JSON object per line).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import torch
from results_file import replace_lines  # beside this script

RESULTS = Path(__file__).resolve().parent / "results" / "chance_success.json"


def chance_success(model: str, task: str, episodes: int, log_std_init: float | None) -> dict:
    """The untrained policy's trials over `episodes` episodes of `task` on `model` (with
    `log_std_init` over the model's default exploration noise when given)."""
    from envs.model_declarations import declared_n_envs
    from envs.rewards import RewardConfig
    from envs.vector import BatchedVecEnv
    from sweeper.trial import default_ppo, ppo_defaults

    reward = RewardConfig(bonus_weight=8.0, distance_weight=0.0)
    venv = BatchedVecEnv(task, declared_n_envs(model), model=model, reward=reward, seed=0)
    hyper = None
    if log_std_init is not None:
        arch = ppo_defaults(model).get("policy_kwargs", {})
        hyper = {"policy_kwargs": {**arch, "log_std_init": log_std_init}}
    policy = default_ppo(model, venv, seed=0, hyperparameters=hyper)
    obs, ends = venv.reset(), []
    while len(ends) < episodes:
        actions, _ = policy.predict(obs, deterministic=False)
        obs, _, dones, infos = venv.step(actions)
        ends += [infos[i] for i in np.flatnonzero(dones)]
    ends = ends[:episodes]
    line = {
        "model": model,
        "task": task,
        "episodes": episodes,
        "success_rate": float(np.mean([e["episode_metrics"]["success_rate"] for e in ends])),
        "movement": float(np.mean([e["episode_diagnostics"]["movement"] for e in ends])),
    }
    if log_std_init is not None:
        line["log_std_init"] = log_std_init
    if task == "choice_reaction":
        wrong = [e["episode_diagnostics"]["wrong_presses"] for e in ends]
        line["wrong_presses"] = float(np.mean(wrong))
    return line


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", nargs="+", default=["arm", "mobl26"])
    parser.add_argument("--tasks", nargs="+", default=["choice_reaction", "pointing"])
    parser.add_argument("--episodes", type=int, default=32)
    parser.add_argument(
        "--log-std-init", type=float, help="the exploration noise's log std (default: the model's)"
    )
    parser.add_argument("--json", action="store_true", help="print the lines as JSON")
    args = parser.parse_args()
    torch.set_num_threads(1)
    lines = [
        chance_success(m, t, args.episodes, args.log_std_init)
        for m in args.models
        for t in args.tasks
    ]
    replace_lines(
        RESULTS, lines, key=lambda line: (line["model"], line["task"], line.get("log_std_init"))
    )
    for line in lines:
        if args.json:
            print(json.dumps(line))
        else:
            extra = f", wrong press {line['wrong_presses']:.3f}" if "wrong_presses" in line else ""
            noise = f" (log std {line['log_std_init']})" if "log_std_init" in line else ""
            print(
                f"{line['model']:7} {line['task']:15}{noise} {line['episodes']} episodes: trials "
                f"completed {line['success_rate']:.3f}{extra}, movement {line['movement']:.3f} m/s"
            )


if __name__ == "__main__":
    main()
