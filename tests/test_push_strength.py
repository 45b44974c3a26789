"""benchmarks/push_strength.py: the largest push found is one the physics holds."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import envs
from tests.helpers.benchmark_module import benchmark_module

push_strength = benchmark_module("push_strength")


@pytest.mark.parametrize("model_name", ["arm", "mobl26"])
def test_the_arm_holds_still_with_the_found_activations_against_the_found_push(model_name):
    sim = envs.make("remote_control", model=model_name).sim
    model = sim.model
    arm_qpos = np.arange(model.nq)[sim.start_pose_qpos[0]]
    site = model.site(sim.arm.end_effector).id
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    point = data.site_xpos[sim.knob] + [0.0, -0.032, 0.0]  # the knob's right side
    qpos = push_strength.postures(model, arm_qpos, site, point)[0]
    direction = np.array([0.0, 1.0, 0.0])
    force, activations = push_strength.push_capacity(model, qpos, arm_qpos, site, direction)
    assert force > 1.0

    def free_net_force(push: float) -> np.ndarray:
        """The free joints' net generalized force, the knob pushing back with `push` N."""
        data.qpos[:] = qpos
        data.qvel[:] = 0.0
        data.act[:] = activations
        data.qfrc_applied[:] = 0.0
        mujoco.mj_forward(model, data)
        jacobian = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacobian, None, site)
        held = data.qfrc_actuator + data.qfrc_passive - data.qfrc_bias
        net = held - jacobian.T @ (push * direction)
        return push_strength.free_coordinates(model, arm_qpos, qpos).T @ net

    balanced = np.abs(free_net_force(force)).max()
    unbalanced = np.abs(free_net_force(0.0)).max()
    assert balanced < 1e-6 * unbalanced + 1e-6
