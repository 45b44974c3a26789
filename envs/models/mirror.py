"""A second arm as the mirror image of the first across the body's midline (two-hand tasks).

The mirror is the reflection S = diag(1, -1, 1) across the plane y = midline_y. Reflecting every
local frame of the moving subtree in its own x-z plane (positions y -> -y, rotations R -> S R S,
rotation axes -> -S a) gives the reflected arm, with the same joint angles giving the mirrored
posture. The copy hangs from the same fixed body as the original (which may be rotated), and
the muscle paths' anchors on the fixed trunk (origins on the chest, wrapping surfaces on the
thorax) get mirrored twins, so that the left muscles pull as the right ones do.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from envs.errors import EnvConfigError
from envs.models.arm_model import moving_root

SITE, GEOM = "site", "geom"


def _flip_y(v: Any) -> list[float]:
    """A vector in a frame reflected in its x-z plane."""
    return [v[0], -v[1], v[2]]


def reflect_point(point: np.ndarray, midline_y: float) -> np.ndarray:
    """A world point reflected across the plane y = midline_y."""
    return point * [1.0, -1.0, 1.0] + [0.0, 2 * midline_y, 0.0]


def mirror_quat(q: Any) -> list[float]:
    """A rotation seen in a mirror across the x-z plane: (w, x, y, z) -> (w, -x, y, -z)."""
    return [q[0], -q[1], q[2], -q[3]]


class FixedFrames:
    """World poses of a model's bodies at qpos0, to express mirrored poses in a fixed body."""

    def __init__(self, spec: mujoco.MjSpec, midline_y: float) -> None:
        unfused = spec.copy()  # every body kept, also those a fast model fuses (mobl26)
        unfused.compiler.fusestatic = False
        self.model = unfused.compile()
        self.data = mujoco.MjData(self.model)
        mujoco.mj_kinematics(self.model, self.data)
        self.midline_y = midline_y

    def mirrored(self, body: str, pos: Any, quat: Any) -> tuple[np.ndarray, np.ndarray]:
        """A local pose (pos, quat) in `body` reflected across the midline, in `body`'s frame."""
        b = self.data.body(body)
        rot = b.xmat.reshape(3, 3)
        world_pos = b.xpos + rot @ np.asarray(pos, dtype=float)
        world_quat = np.zeros(4)
        quat = np.asarray(quat, dtype=float)
        mujoco.mju_mulQuat(world_quat, b.xquat, quat / np.linalg.norm(quat))
        mirrored_pos = reflect_point(world_pos, self.midline_y)
        inverse, local_quat = np.zeros(4), np.zeros(4)
        mujoco.mju_negQuat(inverse, b.xquat)
        mujoco.mju_mulQuat(local_quat, inverse, np.asarray(mirror_quat(world_quat)))
        return rot.T @ (mirrored_pos - b.xpos), local_quat


def _mirror_subtree(body: mujoco.MjsBody, is_root: bool) -> None:
    """Reflect a body's contents across its frame's x-z plane, recursively; the children's
    frames are reflected too, the root's own pose is set by the caller."""
    if not is_root:
        body.pos = _flip_y(body.pos)
        body.quat = mirror_quat(body.quat)
    body.ipos = _flip_y(body.ipos)
    body.iquat = mirror_quat(body.iquat)
    if not np.isnan(body.fullinertia[0]):  # (ixx, iyy, izz, ixy, ixz, iyz): y products flip
        f = body.fullinertia
        body.fullinertia = [f[0], f[1], f[2], -f[3], f[4], -f[5]]
    for j in body.joints:
        a = j.axis
        j.pos = _flip_y(j.pos)
        if j.type == mujoco.mjtJoint.mjJNT_SLIDE:
            j.axis = _flip_y(a)
        else:  # a rotation axis is a pseudo-vector: it flips the other way
            j.axis = [-a[0], a[1], -a[2]]
    for g in body.geoms:
        g.pos = _flip_y(g.pos)
        g.quat = mirror_quat(g.quat)
        if not np.isnan(g.fromto[0]):
            f = g.fromto
            g.fromto = [f[0], -f[1], f[2], f[3], -f[4], f[5]]
    for site in body.sites:
        site.pos = _flip_y(site.pos)
        site.quat = mirror_quat(site.quat)
    for child in body.bodies:
        _mirror_subtree(child, False)


def _subtree_names(body: mujoco.MjsBody) -> set[str]:
    names = {body.name}
    for child in body.bodies:
        names |= _subtree_names(child)
    return names


def _twin_trunk_anchors(
    spec: mujoco.MjSpec, copy: mujoco.MjSpec, moving: set[str], frames: FixedFrames, prefix: str
) -> None:
    """Give every tendon anchor outside the moving arm (a site or wrapping geom on the fixed
    trunk) a mirrored twin in `spec`, and point the copied tendons at the twins: the copy's
    anchor is renamed to the twin's name, which attaching leaves as it is."""
    twins: set[tuple[str, str]] = set()  # (kind, name) of the twins made
    for tendon in copy.tendons:
        for wrap in tendon.path:
            for element in (wrap.target, wrap.sidesite):
                if element is None or element.parent.name in moving:
                    continue
                kind = GEOM if isinstance(element, mujoco.MjsGeom) else SITE
                if (kind, element.name) in twins:  # an anchor shared by several tendons
                    continue
                twin = prefix + element.name
                _add_twin(spec, kind, element, frames, twin)
                element.name = twin
                twins.add((kind, twin))


def _add_twin(
    spec: mujoco.MjSpec, kind: str, element: Any, frames: FixedFrames, name: str
) -> None:
    body = spec.body(element.parent.name)
    pos, quat = frames.mirrored(body.name, element.pos, element.quat)
    if kind == SITE:
        body.add_site(name=name, pos=pos, quat=quat, size=element.size, group=element.group)
        return
    body.add_geom(
        name=name,
        type=element.type,
        size=element.size,
        pos=pos,
        quat=quat,
        contype=element.contype,
        conaffinity=element.conaffinity,
        group=element.group,
        rgba=element.rgba,
    )


def mirror_arm(spec: mujoco.MjSpec, arm: Any, prefix: str = "left_") -> dict[str, Any]:
    """Add the arm's mirror image across its body midline to `spec` (names get `prefix`):
    bodies, joints, muscles, tendons and equality constraints are copied and reflected.
    Returns the new arm's end effector, joints and shoulder."""
    if arm.midline_y is None:
        raise EnvConfigError(f"model {arm.name!r} has no midline_y: it cannot be mirrored")
    root_name = moving_root(spec, arm.end_effector)
    parent = spec.body(root_name).parent
    frames = FixedFrames(spec, arm.midline_y)
    copy = spec.copy()
    for mesh in copy.meshes:  # mirrored vertices (a negative scale flips the mesh)
        mesh.scale = [mesh.scale[0], -mesh.scale[1], mesh.scale[2]]
    root = copy.body(root_name)
    _twin_trunk_anchors(spec, copy, _subtree_names(root), frames, prefix)
    pos, quat = frames.mirrored(parent.name, root.pos, root.quat)
    _mirror_subtree(root, True)
    root.pos, root.quat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
    joints = [j.name for j in spec.joints]
    parent.add_frame(pos=pos, quat=quat).attach_body(root, prefix, "")
    shoulder = reflect_point(arm.shoulder, arm.midline_y)
    return {
        "end_effector": prefix + arm.end_effector,
        "joints": [prefix + j for j in joints if spec.joint(prefix + j) is not None],
        "shoulder": shoulder,
    }
