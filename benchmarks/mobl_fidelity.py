"""How far the fast `mobl26` moves from the converged motion, against myo-sim's own settings.

    python benchmarks/mobl_fidelity.py [--json] [--sequences 10] [--options] [--policy ZIP]

Ten excitation sequences of 2 s (new excitations every 50 ms, uniform in [0, 1]; with
`--policy`, half of them are a trained pointing policy's own excitations on `mobl26`) run from
the same start pose on the fast model, on `mobl26_reference` and on a converged model: the
reference at the step where halving it moves the fingertip path by < 1 mm RMS. Each model's
fingertip path (sampled every control step) and joint angles are compared with the converged
ones; `speedup` is the fast model's physics rate over the reference's, timed in turns in this
run. `--options` adds one line per option tried (each alone on the reference, and cumulative).
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import mujoco
import numpy as np

from envs.models.mobl import (
    END_EFFECTOR,
    FAST_OPTIONS,
    MOBL_DOF,
    OPTIONS_TRIED,
    make_fast,
    reduce_to_mobl26,
)

CONTROL_DT = 0.05
STEPS = 40  # 2 s
CONVERGED_MM = 1.0


def compile_model(
    options: tuple[str, ...] | None = None, timestep: float | None = None
) -> mujoco.MjModel:
    """MoBL-26 with myo-sim's settings (options None) or the given fast options."""
    from envs.models.mobl import _load_myoarm

    spec = reduce_to_mobl26(_load_myoarm())
    if options is not None:
        spec = make_fast(spec, options)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = spec.compile()
    if timestep:
        model.opt.timestep = timestep
    return model


def simulate(model: mujoco.MjModel, sequences: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Fingertip positions (seq, step, 3), joint angles (seq, step, dof) and control steps/s."""
    data = mujoco.MjData(model)
    substeps = int(round(CONTROL_DT / model.opt.timestep))
    ee = model.site(END_EFFECTOR).id
    joints = [model.joint(j).qposadr[0] for j in MOBL_DOF]
    tips = np.zeros((*sequences.shape[:2], 3))
    angles = np.zeros((*sequences.shape[:2], len(joints)))
    start = time.perf_counter()
    for s, sequence in enumerate(sequences):
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        for k, excitation in enumerate(sequence):
            data.ctrl[:] = excitation
            mujoco.mj_step(model, data, nstep=substeps)
            tips[s, k] = data.site_xpos[ee]
            angles[s, k] = data.qpos[joints]
    return tips, angles, sequences.shape[0] * sequences.shape[1] / (time.perf_counter() - start)


def rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=-1))))


def converged_path(sequences: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The reference's path at the step where halving it moves the fingertip < 1 mm RMS."""
    step = 0.25e-3
    tips, angles, _ = simulate(compile_model(timestep=step), sequences)
    while True:
        finer_tips, finer_angles, _ = simulate(compile_model(timestep=step / 2), sequences)
        change_mm = 1000 * rms(tips, finer_tips)
        step, tips, angles = step / 2, finer_tips, finer_angles
        if change_mm < CONVERGED_MM or step < 2e-5:
            return tips, angles, step


def policy_sequences(path: str, count: int, seed: int) -> np.ndarray:
    """Excitations of a trained pointing policy on `mobl26` (reaching-like movements)."""
    from stable_baselines3 import PPO

    import envs

    policy = PPO.load(path, device="cpu")
    env = envs.make("pointing", model="mobl26")
    sequences = np.zeros((count, STEPS, env.action_space.shape[0]))
    for s in range(count):
        obs, _ = env.reset(seed=seed + s)
        for k in range(STEPS):
            action, _ = policy.predict(obs, deterministic=True)
            sequences[s, k] = np.clip(action, 0, 1)
            obs, *_ = env.step(action)
    return sequences


def fidelity(model: mujoco.MjModel, sequences, converged) -> dict[str, float]:
    tips, angles, _ = simulate(model, sequences)
    error = np.sqrt(np.sum((tips - converged[0]) ** 2, axis=-1))
    return {
        "fingertip_rms_mm": round(1000 * rms(tips, converged[0]), 2),
        "fingertip_max_mm": round(1000 * float(error.max()), 2),
        "joint_rms_deg": round(
            float(np.degrees(rms(angles[..., None], converged[1][..., None]))), 3
        ),
    }


def timed_rates(models: dict[str, mujoco.MjModel], sequences, rounds: int = 3) -> dict:
    """Median physics rate of each model, timed in turns (this VM's speed drifts)."""
    rates: dict[str, list[float]] = {name: [] for name in models}
    for _ in range(rounds):
        for name, model in models.items():
            rates[name].append(simulate(model, sequences)[2])
    return {name: float(np.median(r)) for name, r in rates.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--sequences", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--options", action="store_true", help="also each option tried")
    parser.add_argument("--policy", help="a PPO zip trained on mobl26 pointing")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    sequences = rng.random((args.sequences, STEPS, 26))
    if args.policy:
        half = args.sequences // 2
        sequences[half:] = policy_sequences(args.policy, args.sequences - half, args.seed)
    converged = converged_path(sequences)
    models = {"fast": compile_model(FAST_OPTIONS), "reference": compile_model()}
    rates = timed_rates(models, sequences)
    fast, reference = (fidelity(models[k], sequences, converged) for k in ("fast", "reference"))
    result = {
        "speedup": round(rates["fast"] / rates["reference"], 3),
        **fast,
        **{f"reference_{k}": v for k, v in reference.items()},
        "fast_steps_per_s": round(rates["fast"]),
        "reference_steps_per_s": round(rates["reference"]),
        "converged_timestep_ms": converged[2] * 1000,
        "sequences": args.sequences,
        "policy_sequences": args.sequences - args.sequences // 2 if args.policy else 0,
    }
    if args.options:
        result["options"] = option_table(sequences, converged)
    if args.json:
        print(json.dumps(result))
        return
    for key, value in result.items():
        if key != "options":
            print(f"{key:28s} {value}")
    for row in result.get("options", []):
        print(row)


def option_table(sequences, converged) -> list[dict]:
    """Each option alone and cumulative, plus longer steps, against the reference's rate."""
    variants: dict[str, tuple[tuple[str, ...], float | None]] = {"reference": ((), None)}
    for option in OPTIONS_TRIED:
        variants[f"{option} alone"] = ((option,), None)
    for k in range(2, len(FAST_OPTIONS) + 1):
        variants[" + ".join(FAST_OPTIONS[:k])] = (FAST_OPTIONS[:k], None)  # the last: mobl26
    for extra in ("visual_geoms", "actearly"):
        variants[f"mobl26 + {extra}"] = ((*FAST_OPTIONS, extra), None)
    for step_ms in (2.5, 3.125, 4.0):
        variants[f"mobl26 + {step_ms} ms step"] = (FAST_OPTIONS, step_ms / 1000)
        variants[f"mobl26 + actearly + {step_ms} ms step"] = (
            (*FAST_OPTIONS, "actearly"),
            step_ms / 1000,
        )
    models = {name: compile_model(opts, step) for name, (opts, step) in variants.items()}
    rates = timed_rates(models, sequences)
    return [
        {
            "variant": name,
            "speedup": round(rates[name] / rates["reference"], 2),
            **fidelity(model, sequences, converged),
        }
        for name, model in models.items()
    ]


if __name__ == "__main__":
    main()
