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

# EJK's mix of its parts, from the paper's authors' setup (see FACTS.md)
EJK_C1, EJK_C2, EJK_C3, EJK_SCALE = 1.0, 8.0, 1.0, 0.8
EJK_JERK_UNIT = 1e4  # rad/s^3: jerk is reported in units of 10^4 rad/s^3
EJK_WORK_UNIT = 100.0  # W: mechanical power in units of 100 W


@dataclass(frozen=True)
class EffortCoefficients:
    """The c_i of the effort models for one arm model. The defaults are the paper's authors'
    values for their MoBL-class arm; `envs.calibration` derives a model's own so that a weight
    means what it meant there. Each multiplies one raw part (EJK's scale its part before the
    authors' mix)."""

    dc_u: float = 0.1477  # ||u||^2
    jac_u: float = 0.0198  # ||u||^2
    jac_qacc: float = 6.67e-5  # ||qacc||^2 (rad/s^2)
    ctc_u: float = 0.649  # ||u||^2
    ctc_dtau: float = 0.0177  # ||change of joint torque per control step||^2 (N m)
    ejk_energy: float = 1.0  # mean(u)
    ejk_jerk: float = 1.0  # ||change of qacc|| / dt in 10^4 rad/s^3
    ejk_work: float = 1.0  # sum |tau * qvel| of shoulder and elbow, in 100 W

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


AUTHORS_EFFORT = EffortCoefficients()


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

    def __init__(
        self,
        model: str,
        n: int,
        nv: int,
        dt: float,
        work_dofs: np.ndarray,
        coefficients: EffortCoefficients = AUTHORS_EFFORT,
    ) -> None:
        if model not in EFFORT_MODELS:
            raise unknown_name("effort_model", model, EFFORT_MODELS)
        self.model = model
        self.coefficients = c = coefficients
        self.c = {  # the coefficients each model applies, looked up once
            "dc": (c.dc_u,),
            "jac": (c.jac_u, c.jac_qacc),
            "ctc": (c.ctc_u, c.ctc_dtau),
            "ejk": (c.ejk_energy, c.ejk_jerk, c.ejk_work),
            "zero": (),
        }[model]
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
        m, c = self.model, self.c
        if m == "zero":
            value = np.zeros(len(u))
        elif m == "dc":
            value = c[0] * np.sum(u * u, axis=1)
        elif m == "jac":
            value = c[0] * np.sum(u * u, axis=1) + c[1] * np.sum(qacc * qacc, axis=1)
        elif m == "ctc":
            dtau = tau - self.prev_tau
            value = c[0] * np.sum(u * u, axis=1) + c[1] * np.sum(dtau * dtau, axis=1)
        else:  # ejk
            energy, jerk, work = ejk_parts(
                u, qacc, self.prev_qacc, qvel, tau, self.dt, self.work_dofs
            )
            total = EJK_C1 * c[0] * energy + EJK_C2 * c[1] * jerk + EJK_C3 * c[2] * work
            value = EJK_SCALE * total / (EJK_C1 + EJK_C2 + EJK_C3)
        if m in ("ctc", "ejk"):  # the models that use the previous step
            self.prev_qacc[:] = qacc
            self.prev_tau[:] = tau
        return value


def ejk_parts(
    u: np.ndarray,
    qacc: np.ndarray,
    prev_qacc: np.ndarray,
    qvel: np.ndarray,
    tau: np.ndarray,
    dt: float,
    work_dofs: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """EJK's parts (energy, jerk, work): mean(u); ||qacc_t - qacc_{t-1}|| / dt in 10^4 rad/s^3;
    sum |tau * qvel| over shoulder and elbow joints in 100 W (joint torques, not muscle controls:
    the second bug of the original code). EJK = 0.8 (c1 energy + c2 jerk + c3 work) / sum(c)."""
    energy = np.mean(u, axis=1)
    jerk = np.linalg.norm(qacc - prev_qacc, axis=1) / dt / EJK_JERK_UNIT
    work = np.sum(np.abs(tau[:, work_dofs] * qvel[:, work_dofs]), axis=1) / EJK_WORK_UNIT
    return energy, jerk, work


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
