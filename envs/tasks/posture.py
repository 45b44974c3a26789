"""A start posture by inverse kinematics: the arm's joints that put its fingertip at a point.

The arm's joints that a joint equality couples to another (the shoulder girdle of a MoBL-class
arm follows the humerus) are set from their driver's value, as the constraint holds them; the
others are searched by damped least squares within their ranges.
"""

from __future__ import annotations

import mujoco
import numpy as np

from envs.errors import EnvConfigError

TOLERANCE = 1e-4  # m
ITERATIONS = 200
DAMPING = 1e-2
STEP = 1e-6  # rad, for the finite-difference Jacobian


def couplings(model: mujoco.MjModel) -> list[tuple[int, int, np.ndarray]]:
    """The active joint equalities as (dependent qpos, driver qpos or -1, polynomial)."""
    out = []
    for i in range(model.neq):
        if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT and model.eq_active0[i]:
            driver = model.eq_obj2id[i]
            out.append(
                (
                    int(model.jnt_qposadr[model.eq_obj1id[i]]),
                    int(model.jnt_qposadr[driver]) if driver >= 0 else -1,
                    model.eq_data[i, :5].copy(),
                )
            )
    return out


def reaching_posture(
    model: mujoco.MjModel, arm_qpos: np.ndarray, site: int, point: np.ndarray
) -> np.ndarray:
    """The model's qpos (its reference pose elsewhere) with the arm's joints (`arm_qpos`, hinge
    joints' addresses) placing `site` at `point`: of the postures found from the reference pose
    and from the middle of the joint ranges, the one nearest the reference pose."""
    data = mujoco.MjData(model)
    coupled = couplings(model)
    dependent = {c[0] for c in coupled}
    free = np.array([a for a in arm_qpos if a not in dependent])
    joint_of = {int(model.jnt_qposadr[j]): j for j in range(model.njnt)}
    ranges = np.array([model.jnt_range[joint_of[a]] for a in free])
    limited = np.array([bool(model.jnt_limited[joint_of[a]]) for a in free])
    lo = np.where(limited, ranges[:, 0], -np.pi)
    hi = np.where(limited, ranges[:, 1], np.pi)

    def place(q: np.ndarray) -> np.ndarray:
        data.qpos[:] = model.qpos0
        data.qpos[free] = q
        for dep, driver, poly in coupled:
            x = data.qpos[driver] - model.qpos0[driver] if driver >= 0 else 0.0
            data.qpos[dep] = model.qpos0[dep] + np.polyval(poly[::-1], x)
        mujoco.mj_kinematics(model, data)
        return data.site_xpos[site].copy()

    def solve(q: np.ndarray) -> np.ndarray | None:
        for _ in range(ITERATIONS):
            error = point - place(q)
            if np.linalg.norm(error) < TOLERANCE:
                return q
            base = place(q)
            jac = np.stack([(place(q + STEP * e) - base) / STEP for e in np.eye(len(q))], 1)
            step = jac.T @ np.linalg.solve(jac @ jac.T + DAMPING**2 * np.eye(3), error)
            q = np.clip(q + step, lo, hi)
        return None

    reference = np.clip(model.qpos0[free], lo, hi)
    found = [q for q in (solve(reference), solve((lo + hi) / 2)) if q is not None]
    if not found:
        raise EnvConfigError(f"no posture of the arm puts its fingertip at {point.round(3)}")
    best = min(found, key=lambda q: float(np.linalg.norm(q - reference)))
    place(best)
    return data.qpos.copy()
