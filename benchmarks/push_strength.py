"""How hard each model's fingertip can push the remote control's joystick knob, per side.

    python benchmarks/push_strength.py [--models arm mobl26] [--json]

For each side of the knob (the fingertip touching it to the user's right or left, or before or
beyond it), inverse kinematics finds the postures that place the fingertip there
(`envs.tasks.posture`); at each, a linear program over the muscles' activations (each in [0, 1],
at full force for their length in that posture, velocities 0) finds the largest static force the
fingertip can hold against the knob in the push's direction and no other, with gravity and the
passive forces of muscles and joints. The shoulder girdle's joint equalities are projected out
(their constraint forces do no work along the free joints). Printed: the posture the relaxed arm
holds best (the one the start posture options take) and the strongest posture, against the
force that tilts the sprung lever fully (stiffness x tilt / lever length). It tells whether
`mobl26` learning one push of the two (docs/benchmarks.md) is a matter of strength. Each model
replaces its lines of `benchmarks/results/push_strength.json` (one JSON object per line).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import mujoco
import numpy as np
from results_file import replace_lines  # beside this script
from scipy.optimize import linprog

from envs.tasks.base import FINGERTIP_RADIUS
from envs.tasks.posture import couplings, drift, follow_couplings, free_joints, postures
from envs.tasks.remote_control import KNOB_RADIUS, STICK_LENGTH

RESULTS = Path(__file__).resolve().parent / "results" / "push_strength.json"
# (side, the fingertip's offset from the knob's centre per unit of the contact distance, the push)
SIDES = (
    ("right", (0.0, -1.0, 0.0), (0.0, 1.0, 0.0)),  # pushes the sideways joystick left
    ("left", (0.0, 1.0, 0.0), (0.0, -1.0, 0.0)),
    ("near", (-1.0, 0.0, 0.0), (1.0, 0.0, 0.0)),  # pushes the forward joystick away
    ("far", (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)),
)


def free_coordinates(model: mujoco.MjModel, arm_qpos: np.ndarray, qpos: np.ndarray) -> np.ndarray:
    """d qpos / d (the arm's joints no equality couples to another), at `qpos` (nq x k)."""
    coupled = couplings(model)
    free = free_joints(arm_qpos, coupled)

    def full(q_free: np.ndarray) -> np.ndarray:
        q = qpos.copy()
        q[free] = q_free
        follow_couplings(model, q, coupled)
        return q

    step = 1e-6
    base = full(qpos[free])
    return np.stack([(full(qpos[free] + step * e) - base) / step for e in np.eye(len(free))], 1)


def push_capacity(
    model: mujoco.MjModel, qpos: np.ndarray, arm_qpos: np.ndarray, site: int, direction: np.ndarray
) -> tuple[float, np.ndarray]:
    """The largest static force (N) `site` holds along `direction` (and 0 across it) at `qpos`,
    with the activations that hold it; (-inf, []) when no activation holds the posture."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)  # act = 0: the muscles' passive forces only
    rest = data.qfrc_actuator + data.qfrc_passive - data.qfrc_bias
    jacobian = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacobian, None, site)
    torque = np.zeros((model.nv, model.nu))  # each muscle's active torque at full activation
    for i in range(model.nu):
        data.act[:] = 0.0
        data.act[i] = 1.0
        mujoco.mj_forward(model, data)
        torque[:, i] = data.qfrc_actuator + data.qfrc_passive - data.qfrc_bias - rest
    c_free = free_coordinates(model, arm_qpos, qpos)
    across = np.linalg.svd(direction[None])[2][1:]  # two unit vectors orthogonal to the push
    # unknowns: activations a, fingertip force F on the knob; C^T (T a + rest) = C^T J^T F
    equalities = np.vstack(
        [
            np.hstack([c_free.T @ torque, -(jacobian @ c_free).T]),
            np.hstack([np.zeros((2, model.nu)), across]),
        ]
    )
    bounds = [(0.0, 1.0)] * model.nu + [(None, None)] * 3
    cost = np.concatenate([np.zeros(model.nu), -direction])
    rhs = np.concatenate([-(c_free.T @ rest), np.zeros(2)])
    solution = linprog(cost, A_eq=equalities, b_eq=rhs, bounds=bounds, method="highs")
    if solution.status != 0:
        return float("-inf"), np.array([])
    return float(-solution.fun), solution.x[: model.nu]


def push_strength(model_name: str) -> list[dict]:
    """One line per side of the knob: the push of the best-holding and the strongest posture."""
    import envs

    env = envs.make("remote_control", model=model_name)
    sim = env.sim
    model = sim.model
    arm_qpos = np.arange(model.nq)[sim.start_pose_qpos[0]]
    site = model.site(sim.arm.end_effector).id
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    knob = data.site_xpos[sim.knob].copy()
    joint = model.joint("joystick")
    tilt = float(joint.range[1])
    needed = float(joint.stiffness[0]) * tilt / STICK_LENGTH
    lines = []
    for side, offset, push in SIDES:
        point = knob + (KNOB_RADIUS + FINGERTIP_RADIUS) * np.array(offset)
        found = postures(model, arm_qpos, site, point)
        pushes = [push_capacity(model, q, arm_qpos, site, np.array(push))[0] for q in found]
        drifts = [drift(model, q, site) for q in found]
        best_held = int(np.argmin(drifts)) if found else None
        lines.append(
            {
                "model": model_name,
                "side": side,
                "push": list(push),
                "postures": len(found),
                "held_best_push_n": None if best_held is None else round(pushes[best_held], 1),
                "held_best_drift_m": None if best_held is None else round(drifts[best_held], 3),
                "strongest_push_n": round(max(pushes), 1) if found else None,
                "full_tilt_force_n": round(needed, 2),
            }
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", nargs="+", default=["arm", "mobl26"])
    parser.add_argument("--json", action="store_true", help="print the lines as JSON")
    args = parser.parse_args()
    lines = [line for model in args.models for line in push_strength(model)]
    replace_lines(RESULTS, lines, key=lambda line: (line["model"], line["side"]))
    for line in lines:
        if args.json:
            print(json.dumps(line))
        else:
            print(
                f"{line['model']:7} {line['side']:5} side: {line['postures']} postures, push "
                f"{line['held_best_push_n']} N in the best held (drift "
                f"{line['held_best_drift_m']} m), {line['strongest_push_n']} N at most; full "
                f"tilt needs {line['full_tilt_force_n']} N"
            )


if __name__ == "__main__":
    main()
