"""The observed arm and its proprioceptive observation.

`ObservedArm` is where one arm is in the compiled model (end effector, joints, muscles'
activation columns) and the frame its fingertip is observed in; `Proprioception` is the
observation buffer of a batch for one observed arm: views of that arm's rows in the batch's
arrays are made once, and every step writes the observation in place into the buffer (on
arrays of a few numbers a numpy call costs far more than its arithmetic). A two-hand task has
one of each per hand and switches between them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from envs.errors import EnvConfigError

if TYPE_CHECKING:
    import mujoco

QVEL_SCALE = 0.1
QACC_SCALE = 0.01


def as_slice(indices: Sequence[int]) -> slice | np.ndarray:
    """A slice when the indices are one contiguous run (cheaper to index with), else an array."""
    first = int(indices[0])
    if list(indices) == list(range(first, first + len(indices))):
        return slice(first, first + len(indices))
    return np.array(indices, dtype=int)


@dataclass(frozen=True)
class ObservedArm:
    """One arm as the policy observes it."""

    end_effector: int  # site id
    qpos: slice | np.ndarray  # its joints' qpos addresses
    dofs: slice | np.ndarray  # its joints' dof addresses
    act_cols: slice | np.ndarray  # its muscles' activation columns
    shoulder: np.ndarray  # (1, 3): the fingertip is observed relative to it
    # (1, -1, 1) observes a mirrored (left) arm as the right one
    frame_sign: np.ndarray = field(default_factory=lambda: np.ones((1, 3)))

    @classmethod
    def find(
        cls,
        model: mujoco.MjModel,
        end_effector: str,
        joints: Sequence[str],
        muscles: np.ndarray,
        shoulder: Sequence[float],
        frame_sign: Sequence[float] = (1.0, 1.0, 1.0),
    ) -> ObservedArm:
        """The arm of these named end-effector site and joints and these muscle actuators."""
        found = [model.joint(j) for j in joints]
        return cls(
            end_effector=model.site(end_effector).id,
            qpos=as_slice([j.qposadr[0] for j in found]),
            dofs=as_slice([j.dofadr[0] for j in found]),
            act_cols=as_slice(model.actuator_actadr[muscles].tolist()),
            shoulder=np.asarray(shoulder, dtype=float).reshape(1, 3),
            frame_sign=np.asarray(frame_sign, dtype=float).reshape(1, 3),
        )

    @property
    def mirrored(self) -> bool:
        return bool(np.any(self.frame_sign < 0))


@dataclass(frozen=True)
class BatchState:
    """The batch's arrays (n rows each) that the observation reads."""

    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray
    act: np.ndarray
    site_xpos: np.ndarray


class Proprioception:
    """The observation of one observed arm in a batch: proprioception (joint angles as sin and
    cos, velocities, accelerations, muscle activations, end effector relative to the shoulder)
    followed by the task's parts (`task_parts`, views the task writes; (n,) for a width of 1)."""

    def __init__(
        self, arm: ObservedArm, state: BatchState, task_widths: Sequence[int], where: str
    ) -> None:
        self.arm = arm
        self.mirrored = arm.mirrored
        views = {
            "end effector": state.site_xpos[:, arm.end_effector],
            "joint angles (qpos)": state.qpos[:, arm.qpos],
            "joint velocities (qvel)": state.qvel[:, arm.dofs],
            "joint accelerations (qacc)": state.qacc[:, arm.dofs],
            "muscle activations (act)": state.act[:, arm.act_cols],
        }
        sources = (state.site_xpos, state.qpos, state.qvel, state.qacc, state.act)
        for (name, view), source in zip(views.items(), sources):
            if view.size and not np.shares_memory(view, source):  # indexed by an id array
                raise EnvConfigError(
                    f"{where}: the arm's {name} are not one contiguous block of the model; use "
                    "hinge or slide joints and declare the arm's joints and muscles together"
                )
        self.ee_xpos, self.qpos, self.qvel, self.qacc, self.act = views.values()
        n, nq = self.qpos.shape
        nv = self.qvel.shape[1]
        # the operands as arrays of the operands' shape (numpy is cheapest without broadcasting)
        self.scales = tuple(np.full((n, nv), v) for v in (QVEL_SCALE, QACC_SCALE, -10.0, 10.0))
        widths = (nq, nq, nv, nv, self.act.shape[1], 3, *task_widths)
        self.buffer = np.zeros((n, sum(widths)))
        ends = np.cumsum(widths).tolist()
        parts = [self.buffer[:, end - w : end] for w, end in zip(widths, ends)]
        self.parts = parts[:6]
        self.task_parts = tuple(part[:, 0] if part.shape[1] == 1 else part for part in parts[6:])

    def write(self) -> None:
        """Write the proprioceptive part of the buffer from the batch's current state."""
        sin, cos, qvel, qacc, act, tip = self.parts
        qvel_scale, qacc_scale, qacc_low, qacc_high = self.scales
        np.sin(self.qpos, out=sin)
        np.cos(self.qpos, out=cos)
        np.multiply(self.qvel, qvel_scale, out=qvel)
        np.multiply(self.qacc, qacc_scale, out=qacc)
        np.maximum(qacc, qacc_low, out=qacc)
        np.minimum(qacc, qacc_high, out=qacc)
        act[...] = self.act
        np.subtract(self.ee_xpos, self.arm.shoulder, out=tip)
        if self.mirrored:
            np.multiply(tip, self.arm.frame_sign, out=tip)
