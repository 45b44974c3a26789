"""What trained policies do with their muscles: excitation, muscles left at 0, co-contraction.

    python benchmarks/policy_diagnostics.py MODEL.zip [MODEL.zip ...] [--model mobl26]
        [--task pointing] [--episodes 2] [--json]

For each saved policy (a trial's `final_model.zip` or `checkpoint.zip`), over deterministic
evaluation episodes (seed 12345, the evaluation's): the success rate; the mean excitation; the
muscles whose policy mean lies below 0 in more than 90% of the states (after clipping to the
action space an excitation of 0, which such a muscle leaves only through the policy's noise);
and the co-contraction index, per joint 1 - |sum of the muscles' torques| / sum of their
|torques| (0: all muscles pull the same way, 1: their torques cancel), averaged over the joints
that muscles act on and over the steps. Used to tell apart runs that learn from runs that do
not (docs/benchmarks.md, "Reliability").
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco
import numpy as np
import torch
from stable_baselines3 import PPO

import envs

SEED = 12345
OFF_SHARE = 0.9  # a muscle counts as left at 0 when its mean is below 0 in this share of states


def co_contraction(model: mujoco.MjModel, data: mujoco.MjData, muscles: np.ndarray) -> float:
    """1 - |net muscle torque| / total |muscle torque|, averaged over the joints muscles move."""
    moment = np.zeros((model.nu, model.nv))
    mujoco.mju_sparse2dense(
        moment, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind
    )
    torques = moment[muscles] * data.actuator_force[muscles, None]  # (muscles, dofs)
    total = np.abs(torques).sum(axis=0)
    acted = total > 1e-9
    return float(np.mean(1.0 - np.abs(torques.sum(axis=0))[acted] / total[acted]))


def diagnose(path: str, arm: str, task: str, episodes: int) -> dict:
    policy = PPO.load(path, device="cpu").policy
    env = envs.make(task, model=arm)
    sim = env.sim
    data = mujoco.MjData(sim.model)
    means, excitations, cci, successes = [], [], [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=SEED + episode)
        done, info = False, {}
        while not done:
            with torch.no_grad():
                dist = policy.get_distribution(torch.as_tensor(obs[None]))
            mean = dist.distribution.mean.numpy()[0]
            action = np.clip(mean, env.action_space.low, env.action_space.high)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            data.qpos[:], data.qvel[:], data.act[:] = sim.qpos[0], sim.qvel[0], sim.act[0]
            mujoco.mj_forward(sim.model, data)
            means.append(mean)
            excitations.append(action)
            cci.append(co_contraction(sim.model, data, sim.muscles))
        successes.append(info["episode_metrics"]["success_rate"])
    below = (np.array(means) < 0).mean(axis=0)
    return {
        "policy": path,
        "success_rate": float(np.mean(successes)),
        "mean_excitation": round(float(np.mean(excitations)), 3),
        "muscles_at_0": int((below > OFF_SHARE).sum()),
        "muscles": int(len(below)),
        "co_contraction": round(float(np.mean(cci)), 3),
        "policy_std": round(float(dist.distribution.stddev.mean()), 3),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policies", nargs="+")
    parser.add_argument("--model", default="mobl26")
    parser.add_argument("--task", default="pointing")
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    for path in args.policies:
        result = diagnose(path, args.model, args.task, args.episodes)
        print(json.dumps(result) if args.json else result, flush=True)


if __name__ == "__main__":
    main()
