"""Effort coefficients per arm model: a weight means on every model what it meant in the paper.

The paper's authors chose the effort models' coefficients c_i for their MoBL-class arm. On a
lighter arm with other muscles the same c_i weigh effort differently against distance and
bonus (joint accelerations and torques differ by an order of magnitude), so the paper's
weights, and its guidelines' steps, would mean something else.

The procedure: a pointing policy that succeeds (bonus 8 + exponential distance 1, no effort) is
rolled out on the model, and each raw part an effort coefficient multiplies (||u||^2,
||qacc||^2, ||change of torque||^2, and EJK's energy, jerk and work) is averaged per step and
divided by the mean task reward per step (|bonus term| + |distance term|). A model's c_i is
the authors' c_i times the reference's part over the model's: its effort then stands to its
task reward as on the reference, MoBL-26 with the authors' values.
`benchmarks/calibrate_effort.py --model M` runs it (training the policy if none is given).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from envs.rewards import AUTHORS_EFFORT, EffortCoefficients, RewardConfig, ejk_parts

PARTS = ("u2", "qacc2", "dtau2", "energy", "jerk", "work")
COEFFICIENT_PART = {
    "dc_u": "u2",
    "jac_u": "u2",
    "jac_qacc": "qacc2",
    "ctc_u": "u2",
    "ctc_dtau": "dtau2",
    "ejk_energy": "energy",
    "ejk_jerk": "jerk",
    "ejk_work": "work",
}
CALIBRATION_REWARD = RewardConfig(bonus_weight=8.0, distance_kind="exponential")

# effort_parts of MoBL-26 (`mobl26`) under a pointing policy with 90% success (seed 1 of
# learn_core_tasks.py --model mobl26 at 819k steps), measured by
# `benchmarks/calibrate_effort.py --model mobl26`: the reference every model is calibrated to.
# The parts depend on the policy (one at 36% success gave u2 11.9, qacc2 831): a policy
# trained without effort co-contracts as it happens to.
MOBL26_PARTS = {
    "u2": 3.129,
    "qacc2": 9929.0,
    "dtau2": 2209.0,
    "energy": 0.324,
    "jerk": 0.4212,
    "work": 0.4811,
}


def effort_parts(env: Any, policy: Any, episodes: int = 5, seed: int = 12345) -> dict[str, float]:
    """Each effort part's mean per step over the policy's episodes (deterministic), divided by
    the mean task reward per step. `env` is a pointing env with CALIBRATION_REWARD, `policy`
    anything with SB3's `predict(obs, deterministic=True)`."""
    sim = env.unwrapped.sim
    work_dofs = sim.effort.work_dofs
    sums = dict.fromkeys(PARTS, 0.0)
    task, steps = 0.0, 0
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        prev_qacc, prev_tau = sim.qacc.copy(), sim.tau.copy()
        done = False
        while not done:
            action, _ = policy.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            u = sim.ctrl[:, sim.muscle_ctrl]
            dtau = sim.tau - prev_tau
            energy, jerk, work = ejk_parts(
                u, sim.qacc, prev_qacc, sim.qvel, sim.tau, sim.dt, work_dofs
            )
            values = (np.sum(u * u), np.sum(sim.qacc**2), np.sum(dtau * dtau), energy, jerk, work)
            for name, value in zip(PARTS, values):
                sums[name] += float(np.sum(value))
            terms = info["reward_terms"]
            task += abs(terms["bonus"]) + abs(terms["distance"])
            prev_qacc, prev_tau = sim.qacc.copy(), sim.tau.copy()
            steps += 1
            done = terminated or truncated
    task_per_step = task / steps
    return {name: total / steps / task_per_step for name, total in sums.items()}


def calibrate(
    parts: dict[str, float],
    reference_parts: dict[str, float] = MOBL26_PARTS,
    reference: EffortCoefficients = AUTHORS_EFFORT,
) -> EffortCoefficients:
    """A model's coefficients from its `effort_parts`: each of the reference's c_i times the
    reference's part over the model's."""
    for name in PARTS:
        if not parts[name] > 0:
            raise ValueError(f"effort part {name!r} is {parts[name]}: the policy did not move")
    return EffortCoefficients(
        **{
            name: getattr(reference, name) * reference_parts[part] / parts[part]
            for name, part in COEFFICIENT_PART.items()
        }
    )
