"""The built-in arm models, declared once: name, loader, effort coefficients, PPO changes.

`envs.models.load_model` builds a model from its loader; `sweeper.spec` checks model names
against `MODELS`; `sweeper.trial` reads each model's PPO changes. This module
imports no MuJoCo (the loaders are imported when a model is first built; it lies outside
`envs.models`, whose imports include MuJoCo), so the spec can read it cheaply, as it reads the
tasks' declarations.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from envs.rewards import EffortCoefficients

if TYPE_CHECKING:
    from envs.models.arm_model import ArmModel


@dataclass(frozen=True)
class ModelDeclaration:
    """A built-in model's facts: its name, the 'module:function' that builds it, the effort
    coefficients calibrated for it (None: the authors' MoBL values), the changes it needs to
    the PPO defaults (a sweep's `train.hyperparameters` override both), whether PPO
    standardises its observations by default (True, or "task": only the task's part; a sweep's
    `train.normalize_observations` overrides it), how many simulations PPO trains on at once by
    default (a sweep's `train.n_envs` overrides it) and a one-line doc."""

    name: str
    loader: str
    effort: EffortCoefficients | None
    ppo: Mapping[str, Any] = field(default_factory=dict, hash=False)
    doc: str = ""
    normalize_observations: bool | Literal["task"] = False
    n_envs: int = 16

    def load(self) -> ArmModel:
        module, _, function = self.loader.partition(":")
        return getattr(importlib.import_module(module), function)()


# the compact arm's effort coefficients from `benchmarks/calibrate_effort.py --model arm`
# (benchmarks/results/calibrate_effort.json): break weights on pointing under the coefficients
# before (DC 0.88, JAC 1.12, CTC 0.021, EJK 2.1) moved to the paper's (40, 3.2, 3.2, 14)
ARM_EFFORT = EffortCoefficients(
    dc_u=0.001623,
    jac_u=0.003481,
    jac_qacc=9.868e-06,
    ctc_u=0.002116,
    ctc_dtau=7.375e-05,
    ejk_energy=0.0649,
    ejk_jerk=0.0817,
    ejk_work=0.06725,
)
# MoBL-26's effort coefficients from `benchmarks/calibrate_effort.py --model mobl26`
# (benchmarks/results/calibrate_effort.json): break weights on pointing under the authors'
# coefficients (DC 2.5, JAC 0.018, CTC 0.037, EJK 0.16 at 1.6M steps) moved to the paper's
# (40, 3.2, 3.2, 14); `mobl26_reference` is the same arm and shares them
MOBL26_EFFORT = EffortCoefficients(
    dc_u=0.0094,
    jac_u=0.0001107,
    jac_qacc=3.729e-07,
    ctc_u=0.007546,
    ctc_dtau=0.0002058,
    ejk_energy=0.01125,
    ejk_jerk=0.01125,
    ejk_work=0.01125,
)
# 26 muscles start with less exploration noise than SB3's std 1 on excitations in [0, 1]
# (which co-contracts every muscle at random) and get a wider network. Rollouts of 32 envs x
# 128 steps (the same 4,096 steps per update as 16 x 256, from twice as many episodes) with
# the task's observation standardised: 7+ of 8 seeds reach 90% pointing within 1.5M steps on
# an AMD EPYC VM, where 16 x 256 reached 5 of 8 (benchmarks/results/learn_reliability.json)
MOBL26_PPO = {"n_steps": 128, "policy_kwargs": {"net_arch": [128, 128], "log_std_init": -1.0}}
MOBL26_N_ENVS = 32

MODELS: dict[str, ModelDeclaration] = {
    d.name: d
    for d in (
        ModelDeclaration(
            "arm", "envs.models:build_arm", ARM_EFFORT, {}, "the compact 3-DoF, 9-muscle arm"
        ),
        ModelDeclaration(
            "mobl26",
            "envs.models.mobl:build_mobl26",
            MOBL26_EFFORT,
            MOBL26_PPO,
            "MoBL Arms' 5 DoF and 26 muscles from myo-sim's MyoArm, fast settings",
            normalize_observations="task",
            n_envs=MOBL26_N_ENVS,
        ),
        ModelDeclaration(
            "mobl26_reference",
            "envs.models.mobl:build_mobl26_reference",
            MOBL26_EFFORT,
            MOBL26_PPO,
            "the same arm with myo-sim's own simulation settings",
            normalize_observations="task",
            n_envs=MOBL26_N_ENVS,
        ),
    )
}


def declared_n_envs(model: Any) -> int:
    """How many simulations PPO trains a model on at once by default: a built-in's
    declaration, 16 for a user's model (a dict)."""
    declared = MODELS.get(model) if isinstance(model, str) else None
    return declared.n_envs if declared else ModelDeclaration.n_envs
