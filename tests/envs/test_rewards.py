import numpy as np
import pytest

from envs.errors import EnvConfigError
from envs.rewards import (
    AUTHORS_EFFORT,
    Effort,
    EffortCoefficients,
    RewardConfig,
    compose,
    distance_term,
)

C = AUTHORS_EFFORT


def test_distance_formulas_on_known_values():
    d = np.array([0.0, 0.1, 0.5])
    np.testing.assert_allclose(distance_term(d, "absolute"), d)
    np.testing.assert_allclose(distance_term(d, "squared"), [0.0, 0.01, 0.25])
    np.testing.assert_allclose(
        distance_term(d, "exponential"), [0.0, (1 - np.exp(-1)) / 10, (1 - np.exp(-5)) / 10]
    )


def _effort(model, dofs=3):
    return Effort(model, 1, dofs, 0.05, np.arange(dofs))


def test_dc_jac_ctc_on_hand_made_state():
    u = np.array([[0.5, 0.5, 0.0]])
    qacc = np.array([[10.0, 0.0, 0.0]])
    qvel = np.zeros((1, 3))
    tau = np.array([[2.0, 0.0, 0.0]])
    assert _effort("dc").step(u, qacc, qvel, tau)[0] == pytest.approx(C.dc_u * 0.5)
    assert _effort("jac").step(u, qacc, qvel, tau)[0] == pytest.approx(
        C.jac_u * 0.5 + C.jac_qacc * 100.0
    )
    ctc = _effort("ctc")
    ctc.reset(np.array([0]), np.zeros((1, 3)), np.zeros((1, 3)))
    assert ctc.step(u, qacc, qvel, tau)[0] == pytest.approx(C.ctc_u * 0.5 + C.ctc_dtau * 4.0)
    # torque unchanged on the next step: only the control part remains
    assert ctc.step(u, qacc, qvel, tau)[0] == pytest.approx(C.ctc_u * 0.5)


def test_a_model_s_own_coefficients_scale_its_effort():
    u, qacc, qvel, tau = np.full((1, 3), 0.5), np.ones((1, 3)), np.zeros((1, 3)), np.ones((1, 3))
    light = EffortCoefficients(dc_u=C.dc_u / 10, jac_u=C.jac_u / 10, jac_qacc=C.jac_qacc / 10)
    for model in ("dc", "jac"):
        base = _effort(model).step(u, qacc, qvel, tau)[0]
        own = Effort(model, 1, 3, 0.05, np.arange(3), light).step(u, qacc, qvel, tau)[0]
        assert own == pytest.approx(base / 10)


def test_ejk_jerk_nonzero_when_acceleration_changes_and_history_is_a_copy():
    ejk = _effort("ejk")
    u = np.zeros((1, 3))
    qvel = np.zeros((1, 3))
    tau = np.zeros((1, 3))
    qacc = np.array([[1.0, 0.0, 0.0]])
    ejk.reset(np.array([0]), qacc, tau)
    assert ejk.step(u, qacc, qvel, tau)[0] == 0.0  # same acceleration: no jerk
    qacc[0, 0] = 101.0  # written in place, as MuJoCo does with its buffers
    value = ejk.step(u, qacc, qvel, tau)[0]
    assert value > 0.0
    assert ejk.prev_qacc[0, 0] == 101.0 and ejk.prev_qacc is not qacc


def test_ejk_work_uses_joint_torques_and_velocities():
    ejk = _effort("ejk")
    zeros = np.zeros((1, 3))
    ejk.reset(np.array([0]), zeros, zeros)
    still = ejk.step(zeros, zeros, zeros, np.array([[5.0, 0, 0]]))[0]
    moving = ejk.step(zeros, zeros, np.array([[2.0, 0, 0]]), np.array([[5.0, 0, 0]]))[0]
    assert still == 0.0 and moving > 0.0


def test_compose_terms_sum_exactly_and_carry_the_weights():
    cfg = RewardConfig(bonus_weight=8, distance_weight=3, effort_model="dc", effort_weight=0.7)
    terms = (np.array([1.0]), np.array([0.02]), np.array([0.1]))
    reward, weighted, raw = compose(cfg.signed_weights(), *terms)
    assert reward[0] == sum(weighted[0].tolist())
    np.testing.assert_allclose(weighted[0], [8.0, -0.06, -0.07])
    np.testing.assert_allclose(raw[0], [1.0, 0.02, 0.1])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"bonus_weight": -1}, "bonus_weight=-1"),
        ({"distance_weight": float("nan")}, "finite"),
        ({"distance_kind": "exponentail"}, "did you mean 'exponential'"),
        ({"effort_model": "DCC"}, "valid: ctc, dc, ejk, jac, zero"),
    ],
)
def test_bad_configs_raise_typed_errors(kwargs, message):
    with pytest.raises(EnvConfigError, match=message):
        RewardConfig(**kwargs)


def test_from_dict_rejects_unknown_keys_with_suggestion():
    with pytest.raises(EnvConfigError, match="did you mean 'bonus_weight'"):
        RewardConfig.from_dict({"bonus_wieght": 8})
