"""Effort coefficients per arm model: a weight means on every model what it meant in the paper.

The paper's authors chose the effort models' coefficients c_i for their MoBL-class arm, and its
findings say which effort weights still let a user model do the task there: on choice reaction
(bonus 8, exponential distance 1) DC works at every weight tested up to 20, JAC and CTC work up
to 2 and fail above, EJK works up to 10 and fails at 20. With the same c_i the compact arm
froze at DC 10 and CTC 0.5.

A weight and its coefficients enter the reward only as their product, so scaling one effort
model's c_i by k moves the weight at which a model stops succeeding (its break weight) by 1/k.
The procedure: measure the model's break weight for each effort model with short PPO trainings
on pointing (`next_weight` picks the weights, doubling or halving from the paper's break weight
until success crosses 50%; `break_weight` is the geometric mean of the last weight that worked
and the first that failed) and scale the model's c_i by break weight / the paper's
(`calibrate`). With more workers than effort models left to search, `speculate` lets a free
one train the weight after one still training. Pointing calibrates; choice reaction, the
paper's sensitivity task, is left to check the result (`benchmarks/effort_sensitivity.py`).
`benchmarks/calibrate_effort.py --model M` runs it.

Matching effort parts instead (c_i scaled so that ||u||^2, ||qacc||^2, ... of a reaching
movement stand to its task reward as on MoBL-26) did not reproduce the paper: the parts of a
policy trained without effort depend on how it happens to co-contract (4-12x between two
policies of one model), and the policy-independent references measured (the least ||u||^2 to
hold a pose, the parts of PPO's initial exploration) are alike on both arms, while the break
weights are not.
"""

from __future__ import annotations

import math
from dataclasses import replace

from envs.rewards import EffortCoefficients

# the break weights of the paper's choice reaction sensitivity (weights tested: 0.05 ... 20):
# between the last weight that worked and the first that failed; DC never failed up to 20, so
# one doubling above that is taken
PAPER_BREAK_WEIGHT = {
    "dc": 40.0,
    "jac": math.sqrt(2 * 5),
    "ctc": math.sqrt(2 * 5),
    "ejk": math.sqrt(10 * 20),
}
BREAK_SUCCESS = 0.5  # a training that ends below this success rate has failed
COEFFICIENTS = {  # the c_i each effort model applies
    "dc": ("dc_u",),
    "jac": ("jac_u", "jac_qacc"),
    "ctc": ("ctc_u", "ctc_dtau"),
    "ejk": ("ejk_energy", "ejk_jerk", "ejk_work"),
}
MAX_DOUBLINGS = 8  # 256x either way: a model that still does not cross is reported


def _sides(success: dict[float, float]) -> tuple[float | None, float | None]:
    """The largest weight that worked below every weight that failed, and the smallest failing."""
    failed = [w for w, s in success.items() if s < BREAK_SUCCESS]
    first_fail = min(failed) if failed else None
    worked = [
        w
        for w, s in success.items()
        if s >= BREAK_SUCCESS and (first_fail is None or w < first_fail)
    ]
    return (max(worked) if worked else None), first_fail


def next_weight(success: dict[float, float], start: float) -> float | None:
    """The next effort weight to train given the success rates so far (weight -> success), or
    None once a working and a failing weight lie a factor 2 apart."""
    if not success:
        return start
    worked, failed = _sides(success)
    if worked is not None and failed is not None:
        # weights are trained rounded to 4 digits: a factor 2 within 1%
        return None if failed <= 2 * worked * (1 + 1e-2) else math.sqrt(worked * failed)
    tried = sorted(success)
    if failed is None:  # everything worked: go up
        if tried[-1] >= start * 2**MAX_DOUBLINGS:
            raise ValueError(f"success at every weight up to {tried[-1]:g}: no break found")
        return tried[-1] * 2
    if tried[0] <= start / 2**MAX_DOUBLINGS:
        raise ValueError(f"failure at every weight down to {tried[0]:g}: no break found")
    return tried[0] / 2


def speculate(success: dict[float, float], pending: list[float]) -> dict[float, float] | None:
    """The success rates so far, each weight still training assumed to continue the search's
    trend (failing while every weight so far failed, working while every one worked), so that
    a free worker can train the weight after it; None while there is no trend to continue."""
    if not pending:
        return success
    outcomes = {s >= BREAK_SUCCESS for s in success.values()}
    if len(outcomes) != 1:  # nothing trained yet, or already bisecting
        return None
    assumed = 1.0 if outcomes == {True} else 0.0
    return {**success, **dict.fromkeys(pending, assumed)}


def break_weight(success: dict[float, float]) -> float:
    """The geometric mean of the last working and the first failing weight."""
    worked, failed = _sides(success)
    if worked is None or failed is None:
        raise ValueError(f"no working and failing weight among {success}: train more weights")
    return math.sqrt(worked * failed)


def calibrate(
    coefficients: EffortCoefficients, break_weights: dict[str, float]
) -> EffortCoefficients:
    """The coefficients under which each measured break weight becomes the paper's: every c_i
    of an effort model times its break weight (measured with `coefficients`) over the paper's."""
    changes = {}
    for model, measured in break_weights.items():
        factor = measured / PAPER_BREAK_WEIGHT[model]
        for name in COEFFICIENTS[model]:
            changes[name] = getattr(coefficients, name) * factor
    return replace(coefficients, **changes)
