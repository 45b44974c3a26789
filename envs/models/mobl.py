"""MoBL-26: myo-sim's MyoArm reduced with MjSpec to MoBL's arm (optional extra `mobl`).

MyoArm is derived from the MoBL Arms model; its first 26 muscles are MoBL's shoulder, elbow and
forearm muscles. We delete the wrist and finger joints and the 37 wrist/hand muscles, keep the
shoulder girdle (coupled to shoulder elevation by equality constraints), and turn the body so
that it faces +x like every model here. What is left has MoBL's five independent DoF: elevation
plane, shoulder elevation, shoulder rotation, elbow flexion and pronation/supination.

`mobl26_reference` keeps myo-sim's simulation settings; `mobl26` is the same arm made cheaper to
step without moving it further from the converged motion (`benchmarks/mobl_fidelity.py`
measures both; docs/benchmarks.md lists each option's speed and fidelity).
"""

from __future__ import annotations

import sys
import warnings
from xml.etree import ElementTree

import mujoco
import numpy as np

from envs.errors import EnvConfigError
from envs.model_declarations import MOBL26_EFFORT
from envs.models.arm_model import ArmModel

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
            "model 'mobl26' needs the myo-sim package: pip install --no-deps 'myo-sim==0.2.4' "
            "(it pins mujoco<4 but runs on mujoco 4; `make venv` installs it so)"
        ) from exc
    # myo-sim attaches its parts without a prefix, which MuJoCo's C side warns of on stderr
    # (not through Python's warnings): that warning is kept from users, any other passes on
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(_warn_unless_prefix)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return myo_sim.load_spec("myoarm")
    finally:
        mujoco.set_mju_user_warning(previous)


def _warn_unless_prefix(message: str) -> None:
    if "empty prefix" not in message:
        print(f"WARNING: {message}", file=sys.stderr)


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


FAST_OPTIONS = ("sites", "fuse", "type_collisions", "solver")  # the fast model
OPTIONS_TRIED = ("sites", "visual_geoms", "fuse", "type_collisions", "solver", "actearly")


def _used_by_tendons(compiled: mujoco.MjModel) -> tuple[set[str], set[str]]:
    """Names of the sites and geoms that tendons pass or wrap, and the explicit contact pairs."""
    sites, geoms = {END_EFFECTOR}, set()
    for i in range(compiled.nwrap):
        kind, obj = int(compiled.wrap_type[i]), int(compiled.wrap_objid[i])
        if kind == mujoco.mjtWrap.mjWRAP_SITE:
            sites.add(compiled.site(obj).name)
        elif kind in (mujoco.mjtWrap.mjWRAP_SPHERE, mujoco.mjtWrap.mjWRAP_CYLINDER):
            geoms.add(compiled.geom(obj).name)
            side = int(compiled.wrap_prm[i])
            if side >= 0:
                sites.add(compiled.site(side).name)
    pairs = np.concatenate([compiled.pair_geom1, compiled.pair_geom2]).tolist()
    geoms.update(compiled.geom(g).name for g in pairs)
    return sites, geoms


def _without_elements(spec: mujoco.MjSpec, names: dict[str, set[str]]) -> mujoco.MjSpec:
    """A copy of `spec` without the named elements ({tag: names}); through the XML, because
    `MjSpec.delete` costs ~16 ms an element on MyoArm."""
    root = ElementTree.fromstring(spec.to_xml())
    for parent in root.iter():
        for child in list(parent):
            if child.get("name") in names.get(child.tag, ()):
                parent.remove(child)
    return mujoco.MjSpec.from_string(ElementTree.tostring(root, encoding="unicode"))


def make_fast(spec: mujoco.MjSpec, options: tuple[str, ...] = FAST_OPTIONS) -> mujoco.MjSpec:
    """A copy of MoBL-26's spec with cheaper steps; `options` picks from OPTIONS_TRIED, and the
    fast model uses FAST_OPTIONS, which leave the motion exactly as it is:

    - sites: no sites but those tendons pass and the end effector (MyoArm has 1,169, mostly
      of the removed hand muscles; their poses were half of the kinematics' time);
    - visual_geoms (not used): no visual-only geoms; faster, but some bodies take their mass
      from these geoms, so the motion changes (and pictures lose the bones);
    - fuse: bodies without joints (the hand's bones) fused into the forearm;
    - type_collisions: no geom collides by its type bits; the arm's only contacts are the
      explicit humerus/radius vs thorax pairs (the floor and the seat are out of reach);
    - solver: 5 constraint-solver iterations instead of 100 (it converges in 1-3 here);
    - actearly (not used): a step's muscle force uses that step's activation; closer to the
      converged path on some sequences, further on others.
    """
    unknown = set(options) - set(OPTIONS_TRIED)
    if unknown:
        raise EnvConfigError(f"unknown mobl26 options {sorted(unknown)}; use {OPTIONS_TRIED}")
    with warnings.catch_warnings():  # myo-sim attaches its parts without a prefix
        warnings.simplefilter("ignore")
        used_sites, used_geoms = _used_by_tendons(spec.compile())
        removed: dict[str, set[str]] = {"site": set(), "geom": set()}
        if "sites" in options:
            removed["site"] = {s.name for s in spec.sites} - used_sites
        if "visual_geoms" in options:
            for k, geom in enumerate(spec.geoms):
                if geom.contype == 0 and geom.conaffinity == 0 and geom.name not in used_geoms:
                    geom.name = geom.name or f"visual_geom_{k}"
                    removed["geom"].add(geom.name)
        spec = _without_elements(spec, removed)
    if "type_collisions" in options:
        for geom in spec.geoms:
            geom.contype, geom.conaffinity = 0, 0
    spec.compiler.fusestatic = "fuse" in options
    if "solver" in options:
        spec.option.iterations, spec.option.ls_iterations = 5, 5
    for actuator in spec.actuators:
        actuator.actearly = int("actearly" in options)
    return spec


def build_mobl26_reference() -> ArmModel:
    """MoBL-26 with myo-sim's own simulation settings (model "mobl26_reference")."""
    return build_mobl26(fast=False)


def build_mobl26(fast: bool = True) -> ArmModel:
    """The fast MoBL-26 (model "mobl26"), or with fast=False myo-sim's own settings."""
    spec = reduce_to_mobl26(_load_myoarm())
    with warnings.catch_warnings():  # myo-sim attaches its parts without a prefix
        warnings.simplefilter("ignore")
        model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    shoulder = data.body("humerus_r").xpos.copy()
    length = float(np.linalg.norm(data.site(END_EFFECTOR).xpos - shoulder))
    midline_y = float(data.body("torso").xpos[1])  # the spine's plane
    if fast:
        spec = make_fast(spec)
    return ArmModel(
        name="mobl26" if fast else "mobl26_reference",
        spec=spec,
        end_effector=END_EFFECTOR,
        shoulder=shoulder,
        workspace_low=shoulder + np.array([0.48, -0.48, -0.34]) * length,
        workspace_high=shoulder + np.array([0.75, 0.2, 0.27]) * length,
        work_joints=MOBL_DOF[:4],
        midline_y=midline_y,
        effort=MOBL26_EFFORT,
    )
