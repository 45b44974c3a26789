"""Where a typing policy's presses land: each pressed key's place relative to the asked key, and
the fingertip's place and motion at the press.

    python benchmarks/typing_mistakes.py STUDY.yaml MODEL.zip [MODEL.zip ...] [--episodes 10]
        [--json]

For each saved policy (a trial's `final_model.zip` or `checkpoint.zip`), over the study's
evaluation episodes (its evaluation task options and seed, deterministic actions), every key
press is sorted into right or wrong, and a wrong one by where the pressed key lies from the asked
key in key pitches: a neighbour (centres at most 1.3 pitches apart) or farther; beyond the asked
key (away from the body), before it or in its row; and whether the fingertip had already come
within 0.6 pitches of the asked key in that key's trial. With them, the fingertip's offset from
the asked key's top at the press (pitches, forward and sideways), its height above it (mm) and
its velocity (m/s: forward, sideways, up). Used to tell apart a policy that aims next to the
key from one that brushes a neighbour on its way in (docs/benchmarks.md, typing on mobl26).
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
from stable_baselines3 import PPO

from envs.tasks.keyboard import KEYS
from sweeper.preflight import first_reward
from sweeper.spec import load_spec
from sweeper.trial import make_env

NEIGHBOUR = 1.3  # pitches between key centres: a key next to the asked one, diagonals included
ROW = 0.3  # pitches forward within which two keys count as one row


def press_record(
    sim,
    target: int,
    pressed: int,
    asked: np.ndarray,
    reached: bool,
    tip: np.ndarray,
    tip0: np.ndarray,
) -> dict:
    """One press by simulation 0: the pressed key's offset from the asked key (its target point
    `asked`), the fingertip's place `tip` and its motion since `tip0`, one control step before."""
    tops = sim.site_xpos[0, sim.key_top]
    key_offset = (tops[pressed] - tops[target])[:2] / sim.pitch
    tip_offset = tip - asked
    return {
        "asked": KEYS[target],
        "pressed": KEYS[pressed],
        "right": pressed == target,
        "key_offset": key_offset.round(2).tolist(),  # pitches: forward, sideways
        "neighbour": bool(np.linalg.norm(key_offset) <= NEIGHBOUR),
        "reached_before": reached,
        "tip_offset": (tip_offset[:2] / sim.pitch).round(2).tolist(),
        "tip_height_mm": round(float(tip_offset[2] * 1000), 1),
        "velocity": ((tip - tip0) / sim.dt).round(3).tolist(),
    }


def presses(path: str, spec, episodes: int) -> list[dict]:
    """Every press of `episodes` evaluation episodes of the policy at `path`."""
    model = PPO.load(path, device="cpu")
    env = make_env(spec, first_reward(spec), evaluation=True)
    sim = env.unwrapped.sim
    records = []
    for episode in range(episodes):
        obs, _ = env.reset(seed=spec.evaluation.seed + episode)
        done = False
        while not done:
            # the trial's state before the step: a press ends the trial and may switch hands
            before, target = len(sim.typed[0]), int(sim.target[0])
            tip_now = sim.ee_xpos  # a view of the typing hand's fingertip, kept across a switch
            tip0, asked = tip_now[0].copy(), sim.target_point()[0].copy()
            reached = bool(sim.trial_reached[0])
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
            for key in sim.typed[0][before:]:
                records.append(
                    press_record(
                        sim, target, KEYS.index(key), asked, reached, tip_now[0].copy(), tip0
                    )
                )
    return records


def summary(records: list[dict]) -> dict:
    """Counts and means of the right and wrong presses."""
    wrong = [r for r in records if not r["right"]]
    right = [r for r in records if r["right"]]

    def direction(r: dict) -> str:
        forward, _ = r["key_offset"]
        return "beyond" if forward > ROW else "before" if forward < -ROW else "same row"

    def means(rows: list[dict]) -> dict:
        if not rows:
            return {}
        return {
            "tip_offset": np.mean([r["tip_offset"] for r in rows], axis=0).round(2).tolist(),
            "tip_height_mm": round(float(np.mean([r["tip_height_mm"] for r in rows])), 1),
            "velocity": np.mean([r["velocity"] for r in rows], axis=0).round(3).tolist(),
        }

    return {
        "presses": len(records),
        "right": len(right),
        "wrong": len(wrong),
        "wrong_neighbour": sum(r["neighbour"] for r in wrong),
        "wrong_reached_before": sum(r["reached_before"] for r in wrong),
        "wrong_direction": {
            d: sum(direction(r) == d for r in wrong) for d in ("beyond", "same row", "before")
        },
        "right_means": means(right),
        "wrong_means": means(wrong),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study", help="the study's sweep file (its task, model and evaluation)")
    parser.add_argument("models", nargs="+", help="final_model.zip or checkpoint.zip files")
    parser.add_argument("--episodes", type=int, default=None, help="default: the study's")
    parser.add_argument("--json", action="store_true", help="one JSON object per policy")
    args = parser.parse_args()
    spec = load_spec(args.study)
    episodes = args.episodes or spec.evaluation.episodes
    for path in args.models:
        result = {"model": path, **summary(presses(path, spec, episodes))}
        print(json.dumps(result) if args.json else json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
