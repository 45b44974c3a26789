"""MoBL-26: myo-sim's MyoArm reduced with MjSpec to MoBL's arm (optional extra `mobl`).

MyoArm is derived from the MoBL Arms model; its first 26 muscles are MoBL's shoulder, elbow and
forearm muscles. We delete the wrist and finger joints and the 37 wrist/hand muscles, keep the
shoulder girdle (coupled to shoulder elevation by equality constraints), and turn the body so
that it faces +x like every model here. What is left has MoBL's five independent DoF: elevation
plane, shoulder elevation, shoulder rotation, elbow flexion and pronation/supination.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np

from envs.errors import EnvConfigError

MOBL26_MUSCLES = (
    "DELT1",
    "DELT2",
    "DELT3",
    "SUPSP",
    "INFSP",
    "SUBSC",
    "TMIN",
    "TMAJ",
    "PECM1",
    "PECM2",
    "PECM3",
    "LAT1",
    "LAT2",
    "LAT3",
    "CORB",
    "TRIlong",
    "TRIlat",
    "TRImed",
    "ANC",
    "SUP",
    "BIClong",
    "BICshort",
    "BRA",
    "BRD",
    "PT",
    "PQ",
)
MOBL_DOF = ("elv_angle_r", "shoulder_elv_r", "shoulder_rot_r", "elbow_flexion_r", "pro_sup_r")
LAST_KEPT_JOINT = "pro_sup_r"  # joints after it in MyoArm's tree are wrist and fingers
END_EFFECTOR = "IFtip_r"
FACE_PLUS_X = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]  # MyoArm faces -y


def _load_myoarm() -> mujoco.MjSpec:
    try:
        import myo_sim
    except ImportError as exc:
        raise EnvConfigError(
            "model 'mobl26' needs the optional extra: pip install 'reward-sweeper[mobl]' "
            "(see the README: myo-sim is installed with --no-deps)"
        ) from exc
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return myo_sim.load_spec("myoarm")


def reduce_to_mobl26(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """Delete MyoArm's wrist/hand muscles (and their tendons) and wrist/finger joints."""
    kept_tendons = set()
    for actuator in list(spec.actuators):
        if actuator.name in MOBL26_MUSCLES:
            kept_tendons.add(actuator.target)
        else:
            tendon = spec.tendon(actuator.target)
            spec.delete(actuator)
            if tendon is not None and tendon.name not in kept_tendons:
                spec.delete(tendon)
    names = [j.name for j in spec.joints]
    for name in names[names.index(LAST_KEPT_JOINT) + 1 :]:
        spec.delete(spec.joint(name))
    root = spec.worldbody.first_body()
    root.quat = FACE_PLUS_X
    return spec


def build_mobl26() -> ArmModel:  # noqa: F821 (import cycle)
    from envs.models import ArmModel

    spec = reduce_to_mobl26(_load_myoarm())
    with warnings.catch_warnings():  # myo-sim attaches its parts without a prefix
        warnings.simplefilter("ignore")
        model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    shoulder = data.body("humerus_r").xpos.copy()
    length = float(np.linalg.norm(data.site(END_EFFECTOR).xpos - shoulder))
    return ArmModel(
        name="mobl26",
        spec=spec,
        end_effector=END_EFFECTOR,
        shoulder=shoulder,
        workspace_low=shoulder + np.array([0.48, -0.48, -0.34]) * length,
        workspace_high=shoulder + np.array([0.75, 0.2, 0.27]) * length,
        work_joints=MOBL_DOF[:4],
        midline_y=float(data.body("torso").xpos[1]),  # the spine's plane
    )
