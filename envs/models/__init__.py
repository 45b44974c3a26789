"""Arm models: the bundled compact arm, MoBL-26 from myo-sim, and user MJCF files.

A model is an `MjSpec` plus what tasks need to place themselves around it: the end-effector
site, the muscle actuators, the start pose (arm hanging down), the shoulder position and a
reachable workspace box in front of the body.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from envs.errors import EnvConfigError, unknown_name
from envs.model_declarations import ARM_EFFORT, MODELS
from envs.models.arm_model import ArmModel, moving_root

HERE = Path(__file__).parent


def build_arm() -> ArmModel:
    """The bundled compact arm (model "arm")."""
    spec = mujoco.MjSpec.from_file(str(HERE / "arm.xml"))
    shoulder = np.array([0.0, -0.02, 1.4])
    return ArmModel(
        name="arm",
        spec=spec,
        end_effector="fingertip",
        shoulder=shoulder,
        workspace_low=shoulder + np.array([0.35, -0.35, -0.25]),
        workspace_high=shoulder + np.array([0.55, 0.15, 0.2]),
        start_qpos=np.zeros(3),
        work_joints=("shoulder_flex", "shoulder_abd", "elbow_flex"),
        midline_y=0.17,  # the torso's centre
        effort=ARM_EFFORT,
    )


# name -> builder of each built-in model (declared in `envs.model_declarations`)
BUILTIN: dict[str, Callable[[], ArmModel]] = {name: d.load for name, d in MODELS.items()}


def user_model(
    xml: str | Path,
    end_effector: str,
    midline_y: float | None = None,
    shoulder: list[float] | None = None,
    reach: float = 0.6,
) -> ArmModel:
    """A user's MJCF model; fails clearly when the file, the site or muscles are missing.

    midline_y: the body's mirror plane (two-hand typing); shoulder: its position (default:
    `reach` m above the end effector in the model's initial pose); reach: the arm's length (m),
    which scales the workspace in front of the shoulder.
    """
    path = Path(xml)
    if not path.is_file():
        raise EnvConfigError(
            f"model xml {str(path)!r} does not exist; give a path to an MJCF file"
        )
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        for k, joint in enumerate(spec.joints):  # the tasks find the arm's joints by name
            joint.name = joint.name or f"unnamed_joint_{k}"
        compiled = spec.compile()
    except Exception as exc:  # mujoco raises ValueError with the XML error
        raise EnvConfigError(f"model xml {str(path)!r} does not compile: {exc}") from exc
    sites = [compiled.site(i).name for i in range(compiled.nsite)]
    if end_effector not in sites:
        raise unknown_name(f"end_effector site in {path}", end_effector, sites or ["<no sites>"])
    muscles = muscle_actuators(compiled)
    if len(muscles) == 0:
        raise EnvConfigError(
            f"model xml {str(path)!r} has no muscle actuators; tasks drive muscles "
            "(add <muscle> actuators or <general dyntype='muscle'>)"
        )
    data = mujoco.MjData(compiled)
    mujoco.mj_forward(compiled, data)
    tip = data.site(end_effector).xpos.copy()
    reach = float(reach)
    top = tip + np.array([0.0, 0.0, reach])
    shoulder = np.asarray(top if shoulder is None else shoulder, dtype=float)
    return ArmModel(
        name=path.stem,
        spec=spec,
        end_effector=end_effector,
        shoulder=shoulder,
        workspace_low=shoulder + np.array([0.5, -0.5, -0.35]) * reach,
        workspace_high=shoulder + np.array([0.75, 0.2, 0.3]) * reach,
        work_joints=tuple(
            compiled.joint(i).name
            for i in range(compiled.njnt)
            if compiled.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
        ),
        midline_y=None if midline_y is None else float(midline_y),
    )


def muscle_actuators(model: mujoco.MjModel) -> np.ndarray:
    """Indices of the actuators with muscle dynamics."""
    return np.flatnonzero(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE)


def load_model(model: str | dict | ArmModel) -> ArmModel:
    """A built-in name ('arm', 'mobl26'), a `{xml: ..., end_effector: ...}` mapping, or a model."""
    if isinstance(model, ArmModel):
        return model
    if isinstance(model, dict):
        missing = {"xml", "end_effector"} - set(model)
        if missing:
            raise EnvConfigError(
                "a user model needs keys xml and end_effector; missing: "
                f"{', '.join(sorted(missing))}"
            )
        valid = inspect.signature(user_model).parameters
        for key in model:
            if key not in valid:
                raise unknown_name("user model key", key, valid)
        return user_model(**model)
    if model not in BUILTIN:
        raise unknown_name("model", model, BUILTIN)
    return BUILTIN[model]()


__all__ = [
    "ARM_EFFORT",
    "BUILTIN",
    "MODELS",
    "ArmModel",
    "load_model",
    "moving_root",
    "muscle_actuators",
    "user_model",
]
