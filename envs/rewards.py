"""The paper's reward (eq. 1):

    r = w_bonus * f_bonus - w_distance * f_distance - w_effort * f_effort

Every function here is vectorised over a batch of simulations (leading axis n), so the single env
and the batched VecEnv share one implementation. Effort models keep state between steps (the
previous joint accelerations and torques); that state is always a copy, never a view into
MuJoCo's memory (the EJK jerk bug of the original code).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from envs.errors import EnvConfigError, unknown_name

DISTANCE_KINDS = ("absolute", "squared", "exponential")
EFFORT_MODELS = ("zero", "dc", "ctc", "jac", "ejk")
WEIGHT_FIELDS = ("bonus_weight", "distance_weight", "effort_weight")
NAME_FIELDS = {"distance_kind": DISTANCE_KINDS, "effort_model": EFFORT_MODELS}

# Coefficients of the effort models, from the paper's authors' setup (see FACTS.md), scaled to
# the units below so that w_effort = 1 changes behaviour without freezing the arm.
DC_C1 = 0.1477
JAC_C1, JAC_C2 = 0.0198, 6.67e-5  # ||u||^2, ||qacc||^2 (rad/s^2)
CTC_C1, CTC_C2 = 0.649, 0.0177  # ||u||^2, ||change of joint torque per control step||^2 (N m)
EJK_C1, EJK_C2, EJK_C3, EJK_SCALE = 1.0, 8.0, 1.0, 0.8
EJK_JERK_UNIT = 1e4  # rad/s^3: jerk is reported in units of 10^4 rad/s^3
EJK_WORK_UNIT = 100.0  # W: mechanical power in units of 100 W


@dataclass(frozen=True)
class RewardConfig:
    """Weights and kinds of the three reward components; validated on construction."""

    bonus_weight: float = 8.0
    distance_kind: str = "exponential"
    distance_weight: float = 1.0
    effort_model: str = "zero"
    effort_weight: float = 0.0

    def __post_init__(self) -> None:
        for field in WEIGHT_FIELDS:
            value = getattr(self, field)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise EnvConfigError(f"{field}={value!r} must be a number >= 0")
            if not math.isfinite(value) or value < 0:
                raise EnvConfigError(
                    f"{field}={value!r} must be a finite number >= 0 (the paper's weights are "
                    "non-negative; the sign is part of eq. 1)"
                )
        for field in NAME_FIELDS:  # frozen: canonical names are set through object
            object.__setattr__(self, field, canonical_name(field, getattr(self, field)))

    @classmethod
    def from_dict(cls, values: dict) -> RewardConfig:
        """Build from a mapping, rejecting unknown keys with the nearest valid one."""
        fields = cls.__dataclass_fields__
        for key in values:
            if key not in fields:
                raise unknown_name("reward key", key, fields)
        return cls(**values)

    def weights(self) -> dict[str, float]:
        """The weights as the env applies them, by term name."""
        return {
            "bonus": float(self.bonus_weight),
            "distance": float(self.distance_weight),
            "effort": float(self.effort_weight),
        }

    def signed_weights(self) -> np.ndarray:
        """(w_bonus, -w_distance, -w_effort): the weights with eq. 1's signs."""
        return np.array([self.bonus_weight, -self.distance_weight, -self.effort_weight], float)

    def to_dict(self) -> dict:
        return asdict(self)


REWARD_FIELDS = tuple(RewardConfig.__dataclass_fields__)


def canonical_name(field: str, value: Any) -> str:
    """A distance kind or effort model name in lower case ('DC' is 'dc'); unknown names raise
    `EnvConfigError` with the nearest valid one."""
    valid = NAME_FIELDS[field]
    name = value.lower() if isinstance(value, str) else value
    if name not in valid:
        raise unknown_name(field, value, valid)
    return name


def canonical_reward(reward: dict[str, Any]) -> dict[str, Any]:
    """The same reward written one way: names in lower case, weights as floats, zero effort
    ignoring its weight and vice versa, and a zero distance weight ignoring the kind."""
    r = {k: reward[k] for k in REWARD_FIELDS}
    for w in WEIGHT_FIELDS:
        r[w] = float(r[w])
    for name in NAME_FIELDS:
        r[name] = canonical_name(name, r[name])
    if r["effort_model"] == "zero" or r["effort_weight"] == 0.0:
        r["effort_model"], r["effort_weight"] = "zero", 0.0
    if r["distance_weight"] == 0.0:
        r["distance_kind"] = "exponential"
    return r


def distance_term(d: np.ndarray, kind: str) -> np.ndarray:
    """f_distance of distances d (m): absolute d, squared d^2, exponential (1 - e^-10d) / 10."""
    if kind == "absolute":
        return d
    if kind == "squared":
        return d * d
    if kind == "exponential":
        return (1.0 - np.exp(-10.0 * d)) / 10.0
    raise unknown_name("distance_kind", kind, DISTANCE_KINDS)


class Effort:
    """f_effort of one effort model, computed from muscle controls and joint dynamics.

    `step` takes per-simulation arrays: controls u (n, nu) in [0, 1], joint accelerations qacc,
    velocities qvel and actuator torques tau (n, nv), and returns (value (n,), components) where
    components are the unweighted parts of the model.
    """

    def __init__(self, model: str, n: int, nv: int, dt: float, work_dofs: np.ndarray) -> None:
        if model not in EFFORT_MODELS:
            raise unknown_name("effort_model", model, EFFORT_MODELS)
        self.model = model
        self.dt = dt
        self.work_dofs = work_dofs
        self.prev_qacc = np.zeros((n, nv))
        self.prev_tau = np.zeros((n, nv))

    def reset(self, ids: np.ndarray, qacc: np.ndarray, tau: np.ndarray) -> None:
        """Start the history of the given simulations from their current state (no jerk yet)."""
        self.prev_qacc[ids] = qacc[ids]
        self.prev_tau[ids] = tau[ids]

    def step(
        self, u: np.ndarray, qacc: np.ndarray, qvel: np.ndarray, tau: np.ndarray
    ) -> np.ndarray:
        """f_effort for this control step; updates the kept history (by copy)."""
        m = self.model
        if m == "zero":
            value = np.zeros(len(u))
        elif m == "dc":
            value = DC_C1 * np.sum(u * u, axis=1)
        elif m == "jac":
            value = JAC_C1 * np.sum(u * u, axis=1) + JAC_C2 * np.sum(qacc * qacc, axis=1)
        elif m == "ctc":
            dtau = tau - self.prev_tau
            value = CTC_C1 * np.sum(u * u, axis=1) + CTC_C2 * np.sum(dtau * dtau, axis=1)
        else:  # ejk
            value = ejk(u, qacc, self.prev_qacc, qvel, tau, self.dt, self.work_dofs)
        if m in ("ctc", "ejk"):  # the models that use the previous step
            self.prev_qacc[:] = qacc
            self.prev_tau[:] = tau
        return value


def ejk(
    u: np.ndarray,
    qacc: np.ndarray,
    prev_qacc: np.ndarray,
    qvel: np.ndarray,
    tau: np.ndarray,
    dt: float,
    work_dofs: np.ndarray,
) -> np.ndarray:
    """EJK: (c1 mean(u) + c2 jerk + c3 work) / (c1 + c2 + c3), scaled.

    jerk = ||qacc_t - qacc_{t-1}|| / dt, work = sum |tau * qvel| over shoulder and elbow joints
    (joint torques, not muscle controls: the second bug of the original code).
    """
    energy = np.mean(u, axis=1)
    jerk = np.linalg.norm(qacc - prev_qacc, axis=1) / dt / EJK_JERK_UNIT
    work = np.sum(np.abs(tau[:, work_dofs] * qvel[:, work_dofs]), axis=1) / EJK_WORK_UNIT
    total = EJK_C1 * energy + EJK_C2 * jerk + EJK_C3 * work
    return EJK_SCALE * total / (EJK_C1 + EJK_C2 + EJK_C3)


TERM_NAMES = ("bonus", "distance", "effort")


def compose(
    signed_weights: np.ndarray, bonus: np.ndarray, distance: np.ndarray, effort: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. 1 for a batch, with `RewardConfig.signed_weights()`. Returns (reward (n,), weighted
    terms (n, 3), raw terms (n, 3)).

    The weighted terms carry their sign (distance and effort are negative), so
    reward == weighted.sum(axis=1) exactly.
    """
    raw = np.array((bonus, distance, effort), dtype=float).T
    weighted = raw * signed_weights
    return np.add.reduce(weighted, axis=1), weighted, raw
