"""Remote control: the joystick is a real sprung lever and its tilt drives the car."""

import numpy as np
import pytest

import envs
from envs.errors import EnvConfigError
from envs.rewards import RewardConfig


def tilt_with_force(env, force, steps):
    """Push the joystick's lever to the left (force > 0, +y) or right, or forward (+x) or back
    with `joystick_axis: forward`; record tilt and car."""
    sim = env.sim
    xfrc = sim.batch.bind("xfrc_applied")
    xfrc[:] = 0.0
    xfrc[0, sim.model.body("joystick").id, 0 if sim.joystick_axis == "forward" else 1] = force
    tilts, cars = [], [sim.car[0]]
    for _ in range(steps):
        env.step(np.zeros(env.action_space.shape))
        tilts.append(sim.tilt()[0])
        cars.append(sim.car[0])
    xfrc[:] = 0.0
    return np.array(tilts), np.array(cars)


@pytest.mark.parametrize("axis", ["sideways", "forward"])
@pytest.mark.parametrize("force, direction", [(1.5, 1.0), (-1.5, -1.0)])
def test_the_joystick_moves_the_car_the_right_way_by_the_right_amount(force, direction, axis):
    # a long rail: no end stop here
    env = envs.make("remote_control", rail_half_length=2.0, joystick_axis=axis)
    env.reset(seed=0)
    tilts, cars = tilt_with_force(env, force, 20)
    assert np.all(np.sign(tilts[3:]) == direction)  # the lever tilts the way it is pushed
    # the car moves by speed x tilt x dt in every control step
    expected = np.diff(cars)
    np.testing.assert_allclose(expected, env.sim.car_speed * tilts * env.sim.dt, atol=1e-12)
    assert np.sign(cars[-1] - cars[0]) == direction


def test_the_spring_returns_the_joystick_and_the_car_stops():
    env = envs.make("remote_control")
    env.reset(seed=0)
    tilt_with_force(env, 1.5, 10)
    tilts, cars = tilt_with_force(env, 0.0, 40)
    assert abs(tilts[-1]) < 0.02 and abs(cars[-1] - cars[-2]) < 1e-3


def test_full_tilt_saturates_at_the_lever_range():
    env = envs.make("remote_control", rail_half_length=2.0)
    env.reset(seed=0)
    tilts, cars = tilt_with_force(env, 20.0, 15)
    assert tilts[-1] == pytest.approx(1.0, abs=0.02)
    assert cars[-1] - cars[-2] == pytest.approx(env.sim.car_speed * env.sim.dt, rel=0.02)


def test_a_parked_car_succeeds_and_earns_the_bonus_every_step():
    env = envs.make("remote_control", reward=RewardConfig(bonus_weight=1.0))
    env.reset(seed=0)
    env.sim.car[0] = env.sim.goal[0]
    bonuses, done, info = [], False, {}
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
        bonuses.append(info["reward_terms"]["bonus"])
        done = terminated or truncated
    assert truncated and len(bonuses) == 200  # 10 s, no early termination
    assert all(b == 1.0 for b in bonuses)
    m = info["episode_metrics"]
    assert m["success_rate"] == 1.0 and m["time_to_first_entry"] == pytest.approx(0.05)
    assert m["final_distance"] == 0.0


def test_two_distance_terms_and_the_contact_bonus_have_their_own_weights():
    cfg = RewardConfig(bonus_weight=1.0, distance_weight=2.0)
    env = envs.make(
        "remote_control", reward=cfg, joystick_distance_weight=0.5, contact_bonus_weight=3.0
    )
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(env.action_space.shape))
    w = info["reward_weights"]
    assert (w["distance"], w["joystick_distance"], w["contact_bonus"]) == (2.0, 0.5, 3.0)
    terms, raw = info["reward_terms"], info["reward_raw"]
    assert terms["joystick_distance"] == -0.5 * raw["joystick_distance"] < 0
    assert terms["contact_bonus"] == 0.0  # the hanging hand does not touch the joystick
    assert reward == sum(terms.values())


def test_the_gamepad_offset_moves_the_knob_by_it():
    def knob(**options):
        sim = envs.make("remote_control", model="mobl26", **options).sim
        sim.reset()
        return sim.site_xpos[0, sim.knob].copy()

    moved = knob(gamepad_offset=[0.08, -0.02, 0.15]) - knob()
    np.testing.assert_allclose(moved, [0.08, -0.02, 0.15], atol=1e-9)


def test_bad_remote_control_configs_fail_clearly():
    with pytest.raises(EnvConfigError, match="car_speed"):
        envs.make("remote_control", car_speed=0)
    with pytest.raises(EnvConfigError, match="joystick_axis 'up' must be one of"):
        envs.make("remote_control", joystick_axis="up")
    with pytest.raises(EnvConfigError, match="contact_bonus_weight"):
        envs.make("remote_control", contact_bonus_weight=-1)
    with pytest.raises(EnvConfigError, match=r"gamepad_offset \[0.1\] must be \[forward, left"):
        envs.make("remote_control", gamepad_offset=[0.1])
    with pytest.raises(EnvConfigError, match="gamepad_offset"):
        envs.make("remote_control", gamepad_offset=["up", 0, 0])
