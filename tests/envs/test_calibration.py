"""The effort calibration procedure (envs/calibration.py) on the compact arm."""

import dataclasses

import numpy as np
import pytest

import envs
from envs.calibration import CALIBRATION_REWARD, PARTS, calibrate, effort_parts
from envs.models import ARM_EFFORT
from envs.rewards import AUTHORS_EFFORT


class Constant:
    """A policy holding every muscle at one excitation."""

    def __init__(self, level: float) -> None:
        self.level = level

    def predict(self, obs, deterministic=True):
        return np.full(10, self.level, dtype=np.float32), None


def parts_of(level: float) -> dict[str, float]:
    env = envs.make("pointing", reward=CALIBRATION_REWARD)
    return effort_parts(env, Constant(level), episodes=1)


def test_parts_follow_the_excitations():
    low, high = parts_of(0.1), parts_of(0.3)
    assert set(low) == set(PARTS) and all(v > 0 for v in low.values())
    assert high["u2"] / high["energy"] > 2.5 * low["u2"] / low["energy"]  # ||u||^2 vs mean u


def test_a_model_calibrated_to_itself_keeps_the_reference_coefficients():
    parts = parts_of(0.2)
    calibrated = calibrate(parts, reference_parts=parts)
    for name, value in calibrated.to_dict().items():
        assert value == pytest.approx(getattr(AUTHORS_EFFORT, name))


def test_twice_the_effort_part_halves_its_coefficient():
    parts = parts_of(0.2)
    doubled = {**parts, "qacc2": 2 * parts["qacc2"]}
    calibrated = calibrate(doubled, reference_parts=parts)
    assert calibrated.jac_qacc == pytest.approx(AUTHORS_EFFORT.jac_qacc / 2)
    assert calibrated.jac_u == pytest.approx(AUTHORS_EFFORT.jac_u)


def test_a_policy_that_does_not_move_cannot_be_calibrated():
    with pytest.raises(ValueError, match="did not move"):
        calibrate(parts_of(0.0))


def test_envs_apply_their_model_s_coefficients():
    env = envs.make("pointing", reward={"effort_model": "dc", "effort_weight": 1.0})
    assert env.unwrapped.sim.effort.coefficients == ARM_EFFORT
    assert dataclasses.asdict(ARM_EFFORT).keys() == dataclasses.asdict(AUTHORS_EFFORT).keys()
