"""Calibrate a model's effort coefficients to the paper's (see `envs/calibration.py`).

    python benchmarks/calibrate_effort.py --model arm [--policy ZIP] [--json]

Without `--policy` it first trains PPO on pointing (bonus 8 + exponential distance 1) until 5
deterministic episodes reach >= 90% success. It prints the model's effort parts and the
coefficients to give the model (`ArmModel.effort`); with `--model mobl26` the parts are the
reference (`MOBL26_PARTS`) and the coefficients the authors'.
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

TARGET = 0.9


def train_pointing(model: str, budget: int, seed: int):
    """A PPO pointing policy with >= 90% success (or the budget's last one)."""
    import torch
    from stable_baselines3 import PPO

    import envs
    from envs.calibration import CALIBRATION_REWARD
    from envs.evaluation import evaluate
    from envs.vector import BatchedVecEnv
    from sweeper.trial import ppo_defaults

    torch.set_num_threads(1)
    venv = BatchedVecEnv("pointing", 16, model=model, reward=CALIBRATION_REWARD, seed=seed)
    policy = PPO("MlpPolicy", venv, seed=seed, verbose=0, **ppo_defaults(model))
    env = envs.make("pointing", model=model, reward=CALIBRATION_REWARD)
    while policy.num_timesteps < budget:
        policy.learn(50_000, reset_num_timesteps=False)
        success = evaluate(policy, env, 5, 12345)["metrics"]["success_rate"]
        print(f"# {policy.num_timesteps} steps: success {success:.2f}", flush=True)
        if success >= TARGET:
            break
    return policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="arm")
    parser.add_argument("--policy", help="a PPO zip trained on pointing on this model")
    parser.add_argument("--budget", type=int, default=5_000_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    from stable_baselines3 import PPO

    import envs
    from envs.calibration import CALIBRATION_REWARD, calibrate, effort_parts

    if args.policy:
        policy = PPO.load(args.policy, device="cpu")
    else:
        policy = train_pointing(args.model, args.budget, args.seed)
    env = envs.make("pointing", model=args.model, reward=CALIBRATION_REWARD)
    parts = effort_parts(env, policy)
    out = {
        "model": args.model,
        "parts": {k: float(f"{v:.4g}") for k, v in parts.items()},
        "coefficients": {k: float(f"{v:.4g}") for k, v in calibrate(parts).to_dict().items()},
    }
    if args.json:
        print(json.dumps(out))
        return
    for key in ("parts", "coefficients"):
        print(key)
        for name, value in out[key].items():
            print(f"  {name:12} {value:.4g}")


if __name__ == "__main__":
    main()
