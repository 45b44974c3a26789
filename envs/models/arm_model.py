"""`ArmModel`: an arm's MjSpec plus what tasks need to place themselves around it."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from envs.rewards import EffortCoefficients


@dataclass
class ArmModel:
    """A muscle-driven arm ready for tasks to add their objects to `spec`."""

    name: str
    spec: mujoco.MjSpec
    end_effector: str
    shoulder: np.ndarray
    workspace_low: np.ndarray  # world coordinates of the reachable box in front of the body
    workspace_high: np.ndarray
    start_qpos: np.ndarray | None = None
    work_joints: tuple[str, ...] = field(default_factory=tuple)  # shoulder/elbow joints for EJK
    midline_y: float | None = None  # the body's mirror plane y = midline_y (two-hand tasks)
    # the effort models' c_i calibrated for this arm (envs.calibration); None: the authors'
    effort: EffortCoefficients | None = None

    @property
    def workspace_center(self) -> np.ndarray:
        return (self.workspace_low + self.workspace_high) / 2


def moving_root(spec: mujoco.MjSpec, site_name: str) -> str:
    """The outermost body with a joint above a site: its subtree is the moving arm."""
    body = spec.site(site_name).parent
    root = body
    while body is not None and body.name != "world":
        if body.joints:
            root = body
        body = body.parent
    return root.name
