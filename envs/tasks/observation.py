"""The observed arm of a `TaskSim` and its proprioceptive observation (a mixin: the attributes
it reads, n, arm, model, the batch's arrays, ..., are the simulation's).

The arm's joints, muscles and end effector are found in the compiled model once; views of their
rows in the batch's arrays are made once (and again when a two-hand task switches the observed
arm), and every step writes the observation in place into one buffer: on arrays of a few
numbers a numpy call costs far more than its arithmetic.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from envs.errors import EnvConfigError

if TYPE_CHECKING:
    import mujoco

    from envs.models import ArmModel

QVEL_SCALE = 0.1
QACC_SCALE = 0.01


def as_slice(indices: list[int]) -> slice | np.ndarray:
    """A slice when the indices are one contiguous run (cheaper to index with), else an array."""
    first = int(indices[0])
    if list(indices) == list(range(first, first + len(indices))):
        return slice(first, first + len(indices))
    return np.array(indices, dtype=int)


class ArmObservation:
    """Where the observed arm is in the model and the batch, and the observation of it."""

    n: int
    arm: ArmModel
    model: mujoco.MjModel
    muscles: np.ndarray
    task_obs_parts: tuple[int, ...]
    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray
    act: np.ndarray
    site_xpos: np.ndarray

    if TYPE_CHECKING:  # task hooks of TaskSim

        @property
        def name(self) -> str: ...

        def observed_muscles(self) -> np.ndarray: ...

        def task_observation(self, parts: tuple[np.ndarray, ...]) -> None: ...

    def _find_arm(self, arm_joints: list[str]) -> list[int]:
        """The arm's end effector, joints and observed muscles in the compiled model and the
        observation's scale operands; returns the arm's degrees of freedom."""
        m = self.model
        self.ee = m.site(self.arm.end_effector).id
        joints = [m.joint(j) for j in arm_joints]
        dofs = [j.dofadr[0] for j in joints]
        self.arm_qpos = as_slice([j.qposadr[0] for j in joints])
        self.arm_dofs = as_slice(dofs)
        self.start_pose_qpos = [self.arm_qpos]  # every arm starts in the model's start pose
        # the observed arm (a two-hand task switches these to the active arm): its muscles'
        # activations (other actuators' activation states are not observed)
        self.act_cols = as_slice(m.actuator_actadr[self.observed_muscles()].tolist())
        self.shoulder = np.asarray(self.arm.shoulder, dtype=float).reshape(1, 3)
        self.frame_sign = np.ones((1, 3))  # (1, -1, 1) observes a mirrored arm as the right one
        # the observation's operands as arrays of the operands' shape (see TaskSim.__init__)
        shape = (self.n, len(joints))
        self.obs_scales = tuple(np.full(shape, v) for v in (QVEL_SCALE, QACC_SCALE, -10.0, 10.0))
        return dofs

    def bind_observed_arm(self) -> None:
        """Views of the observed arm's end effector and state in the batch's arrays, made once
        instead of indexing every step; call again after switching the observed arm."""
        views = {
            "ee_xpos": (self.site_xpos, self.site_xpos[:, self.ee]),
            "obs_qpos": (self.qpos, self.qpos[:, self.arm_qpos]),
            "obs_qvel": (self.qvel, self.qvel[:, self.arm_dofs]),
            "obs_qacc": (self.qacc, self.qacc[:, self.arm_dofs]),
            "obs_act": (self.act, self.act[:, self.act_cols]),
        }
        for name, (source, view) in views.items():
            if view.size and not np.shares_memory(view, source):  # indexed by an id array
                raise EnvConfigError(
                    f"task {self.name!r} on model {self.arm.name!r}: the arm's {name[4:]} "
                    "are not one contiguous block of the model; use hinge or slide joints and "
                    "declare the arm's joints and muscles together"
                )
            setattr(self, name, view)
        self.mirrored = bool(np.any(self.frame_sign < 0))  # its fingertip is observed flipped
        self._bind_observation()

    def _bind_observation(self) -> None:
        """The observation buffer and views of its parts, which `observation` writes in place."""
        nq, nv = self.obs_qpos.shape[1], self.obs_qvel.shape[1]
        widths = (nq, nq, nv, nv, self.obs_act.shape[1], 3, *self.task_obs_parts)
        self.obs_buffer = np.zeros((self.n, sum(widths)))
        ends = np.cumsum(widths).tolist()
        parts = [self.obs_buffer[:, end - w : end] for w, end in zip(widths, ends)]
        task_parts = [part[:, 0] if part.shape[1] == 1 else part for part in parts[6:]]
        self.proprioception_parts, self.task_obs_views = parts[:6], tuple(task_parts)

    def observation(self) -> np.ndarray:
        """Proprioception of the observed arm (joint angles, velocities, accelerations, muscle
        activations, end effector position relative to the shoulder) followed by the task's
        observation."""
        sin, cos, qvel, qacc, act, tip = self.proprioception_parts
        qvel_scale, qacc_scale, qacc_low, qacc_high = self.obs_scales
        np.sin(self.obs_qpos, out=sin)
        np.cos(self.obs_qpos, out=cos)
        np.multiply(self.obs_qvel, qvel_scale, out=qvel)
        np.multiply(self.obs_qacc, qacc_scale, out=qacc)
        np.maximum(qacc, qacc_low, out=qacc)
        np.minimum(qacc, qacc_high, out=qacc)
        act[...] = self.obs_act
        np.subtract(self.ee_xpos, self.shoulder, out=tip)
        if self.mirrored:
            np.multiply(tip, self.frame_sign, out=tip)
        self.task_observation(self.task_obs_views)
        return self.obs_buffer.astype(np.float32)
