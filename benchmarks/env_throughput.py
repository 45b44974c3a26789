"""Env throughput on one core: raw physics, single env, batched VecEnv (16 envs), PPO training.

    python benchmarks/env_throughput.py [--json] [--models arm,mobl26,mobl26_reference]
        [--seconds 5]

physics = raw mj_step per second divided by the frame skip (env-step equivalents, the limit);
env = the gymnasium env; vec = BatchedVecEnv with 16 envs; ppo = PPO (16 envs x 256 steps,
batch 256, 10 epochs, the model's default network) learning, torch on one thread. All measured
in one run: physics, env and vec take turns in ROUNDS short windows each and report their best
window, so that a burst of load from elsewhere on the machine slows one window, not the
comparison; PPO reports its best of ROUNDS / 2 chunks of 8,192 steps. With both MoBL-26 models,
the JSON adds `mobl26_ppo_over_reference_physics`: PPO on the fast model over the reference's
physics rate.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco
import numpy as np
import torch

import envs
from envs.errors import EnvConfigError
from envs.vector import BatchedVecEnv
from sweeper.trial import default_ppo, learn

TASK = "pointing"
ROUNDS = 10  # measurement windows of physics, env and vec, taking turns


def rate(fn, seconds: float) -> float:
    """Calls of fn per second over about `seconds`."""
    count, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        fn()
        count += 1
    return count / (time.perf_counter() - start)


def best_rates(fns: dict, seconds: float) -> dict[str, float]:
    """The best rate of each function over ROUNDS windows, the functions taking turns."""
    for fn in fns.values():
        fn()  # warm up
    best = dict.fromkeys(fns, 0.0)
    for _ in range(ROUNDS):
        for name, fn in fns.items():
            best[name] = max(best[name], rate(fn, seconds / ROUNDS))
    return best


def measure(model: str, seconds: float) -> dict:
    env = envs.make(TASK, model=model)
    env.reset(seed=0)
    sim = env.sim
    m = sim.model
    data = mujoco.MjData(m)
    data.ctrl[:] = 0.1
    action = np.full(env.action_space.shape, 0.1)
    vec = BatchedVecEnv(TASK, 16, model=model, seed=0)
    vec.reset()
    actions = np.full((16, env.action_space.shape[0]), 0.1)

    def physics():
        mujoco.mj_step(m, data, nstep=100)

    def single():
        for _ in range(20):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()

    def batched():
        for _ in range(5):
            vec.step(actions)

    rates = best_rates({"physics": physics, "env": single, "vec": batched}, seconds)
    physics_rate = rates["physics"] * 100 / sim.frame_skip
    env_rate = rates["env"] * 20
    vec_rate = rates["vec"] * 5 * 16
    torch.set_num_threads(1)
    ppo = default_ppo(model, vec, seed=0)
    learn(ppo, 4096)
    ppo_rate = 0.0
    for _ in range(ROUNDS // 2):  # the best of several chunks of two rollouts and updates
        start = time.perf_counter()
        learn(ppo, 2 * 4096)
        ppo_rate = max(ppo_rate, 2 * 4096 / (time.perf_counter() - start))
    return {
        "model": model,
        "physics_steps_per_s": round(physics_rate),
        "env_steps_per_s": round(env_rate),
        "vec_steps_per_s": round(vec_rate),
        "ppo_steps_per_s": round(ppo_rate),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--models", default="arm,mobl26,mobl26_reference")
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    rows = []
    for model in args.models.split(","):
        try:
            rows.append(measure(model, args.seconds))
        except EnvConfigError as exc:
            print(f"# skipped {model}: {exc}")
    out: dict = {"models": rows}
    by_name = {r["model"]: r for r in rows}
    if {"mobl26", "mobl26_reference"} <= set(by_name):
        out["mobl26_ppo_over_reference_physics"] = round(
            by_name["mobl26"]["ppo_steps_per_s"]
            / by_name["mobl26_reference"]["physics_steps_per_s"],
            2,
        )
    if args.json:
        print(json.dumps(out))
        return
    if "mobl26_ppo_over_reference_physics" in out:
        print(
            f"PPO on mobl26 / physics of mobl26_reference: "
            f"{out['mobl26_ppo_over_reference_physics']}"
        )
    print(
        f"{'model':16} {'physics/s':>10} {'env/s':>8} {'vec16/s':>8} {'ppo/s':>8}  "
        "env/physics  vec/physics"
    )
    for r in rows:
        p = r["physics_steps_per_s"]
        print(
            f"{r['model']:16} {p:>10} {r['env_steps_per_s']:>8} {r['vec_steps_per_s']:>8} "
            f"{r['ppo_steps_per_s']:>8}  {r['env_steps_per_s'] / p:>10.0%}  "
            f"{r['vec_steps_per_s'] / p:>10.0%}"
        )


if __name__ == "__main__":
    main()
