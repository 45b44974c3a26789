"""A start posture by inverse kinematics: the arm's joints that put its fingertip at a point.

The arm's joints that a joint equality couples to another (the shoulder girdle of a MoBL-class
arm follows the humerus) are set from their driver's value, as the constraint holds them; the
others are searched by damped least squares within their ranges, from several starts. Of the
postures found, the one the relaxed arm holds best is taken (its fingertip moves least in the
first 0.1 s): from a posture far from its muscles' rest lengths, their passive forces fling the
arm away (a first posture found for `mobl26` moved the fingertip 25 cm in 0.1 s).
"""

from __future__ import annotations

import mujoco
import numpy as np

from envs.errors import EnvConfigError

TOLERANCE = 1e-4  # m
ITERATIONS = 100
DAMPING = 1e-2
STEP = 1e-6  # rad, for the finite-difference Jacobian
STARTS = 8  # the reference pose, the middle of the ranges and random ones (a fixed seed)
HOLD_S = 0.1  # how long the relaxed arm is let go to see how well it holds a posture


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


def free_joints(arm_qpos: np.ndarray, coupled: list[tuple[int, int, np.ndarray]]) -> np.ndarray:
    """The arm's qpos addresses that none of the `coupled` joints (`couplings`) makes follow
    another joint."""
    dependent = {c[0] for c in coupled}
    return np.array([a for a in arm_qpos if a not in dependent])


def follow_couplings(
    model: mujoco.MjModel, qpos: np.ndarray, coupled: list[tuple[int, int, np.ndarray]]
) -> None:
    """Set the `coupled` joints of `qpos` (in place) from their drivers, as the equalities
    hold."""
    for dep, driver, poly in coupled:
        x = qpos[driver] - model.qpos0[driver] if driver >= 0 else 0.0
        qpos[dep] = model.qpos0[dep] + np.polyval(poly[::-1], x)


def postures(
    model: mujoco.MjModel, arm_qpos: np.ndarray, site: int, point: np.ndarray
) -> list[np.ndarray]:
    """The model's qpos (its reference pose elsewhere) with the arm's joints (`arm_qpos`, hinge
    joints' addresses) placing `site` at `point`, one per start that converged."""
    data = mujoco.MjData(model)
    coupled = couplings(model)
    free = free_joints(arm_qpos, coupled)
    joint_of = {int(model.jnt_qposadr[j]): j for j in range(model.njnt)}
    limited = np.array([bool(model.jnt_limited[joint_of[a]]) for a in free])
    ranges = np.array([model.jnt_range[joint_of[a]] for a in free])
    lo = np.where(limited, ranges[:, 0], -np.pi)
    hi = np.where(limited, ranges[:, 1], np.pi)

    def place(q: np.ndarray) -> np.ndarray:
        data.qpos[:] = model.qpos0
        data.qpos[free] = q
        follow_couplings(model, data.qpos, coupled)
        mujoco.mj_kinematics(model, data)
        return data.site_xpos[site].copy()

    def solve(q: np.ndarray) -> np.ndarray | None:
        for _ in range(ITERATIONS):
            tip = place(q)
            error = point - tip
            if np.linalg.norm(error) < TOLERANCE:
                return data.qpos.copy()
            jac = np.stack([(place(q + STEP * e) - tip) / STEP for e in np.eye(len(q))], 1)
            step = jac.T @ np.linalg.solve(jac @ jac.T + DAMPING**2 * np.eye(3), error)
            q = np.clip(q + step, lo, hi)
        return None

    rng = np.random.default_rng(0)
    starts = [np.clip(model.qpos0[free], lo, hi), (lo + hi) / 2]
    starts += [rng.uniform(lo, hi) for _ in range(STARTS - 2)]
    return [qpos for qpos in map(solve, starts) if qpos is not None]


def drift(model: mujoco.MjModel, qpos: np.ndarray, site: int) -> float:
    """How far `site` moves (m) in `HOLD_S` when the arm, relaxed, is let go at `qpos`."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    start = data.site_xpos[site].copy()
    for _ in range(round(HOLD_S / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return float(np.linalg.norm(data.site_xpos[site] - start))


def reaching_posture(
    model: mujoco.MjModel, arm_qpos: np.ndarray, site: int, point: np.ndarray
) -> np.ndarray:
    """The model's qpos placing `site` at `point` that the relaxed arm holds best."""
    found = postures(model, arm_qpos, site, point)
    if not found:
        raise EnvConfigError(f"no posture of the arm puts its fingertip at {point.round(3)}")
    return min(found, key=lambda qpos: drift(model, qpos, site))
