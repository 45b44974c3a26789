"""The typing task's keyboard: its QWERTY layout, where each key lies, and its bodies in the
model (key caps on sprung slide joints on a mocap base)."""

from __future__ import annotations

import mujoco
import numpy as np

from envs.tasks.base import FINGERTIP_BIT

ROWS = ("qwertyuiop", "asdfghjkl", "zxcvbnm")
ROW_STAGGER = (0.0, 0.25, 0.75)  # a standard keyboard's row offsets, in key pitches
SPACE_CENTRE, SPACE_WIDTH = 4.75, 5.0  # in pitches from the left edge of the top row
KEYS = "".join(ROWS) + " "
SPACE_INDEX = len(KEYS) - 1
KEY_HEIGHT = 0.006  # half height of a key cap (m)
# the keyboard's centre in front of (x) and below (z) the shoulder (m); on the compact arm only
# b, the right hand's key nearest the body at the midline, lies out of reach here (by 6 mm, less
# than the key cap's half width; at (0.40, -0.32) b was 4.7 cm and v 2.7 cm out of reach, and
# seed 0 typed at CER 0.113 instead of 0.097); (0.45, -0.36) brings every key within reach
KEYBOARD_OFFSET = (0.43, -0.35)
KEYBOARD_HALF_DEPTH = 2.3  # the base's half depth (forward), in key pitches
# the desk under the keyboard (`desk: true`): its top carries the base, its near edge is the
# keyboard's, and it reaches this far beyond the far edge, to each side and down (m)
DESK_BEYOND, DESK_HALF_WIDTH, DESK_DEPTH = 0.5, 0.6, 0.8

KeyPositions = dict[str, tuple[float, float, float]]  # key -> (x, y, half width in pitches)


def key_names() -> list[str]:
    """The keys' names in the model (`key_NAME` bodies, joints, geoms and sites), in KEYS'
    order."""
    return [k if k != " " else "space" for k in KEYS]


def key_positions(pitch: float, x: float, midline_y: float) -> KeyPositions:
    """Each key's centre (x, y in m) and half width (in pitches) on a keyboard whose centre
    lies at `x` on the body's midline: rows step back from the body, the space bar nearest."""
    positions = {}
    for r, row in enumerate((*ROWS, " ")):
        row_x = x + (1.5 - r) * pitch
        if row == " ":
            h, half_w = SPACE_CENTRE, SPACE_WIDTH / 2
            positions[" "] = (row_x, midline_y - (h - 4.5) * pitch, half_w)
            continue
        for c, key in enumerate(row):
            h = c + ROW_STAGGER[r]
            positions[key] = (row_x, midline_y - (h - 4.5) * pitch, 0.5)
    return positions


def add_keyboard(
    spec: mujoco.MjSpec,
    pos: np.ndarray,
    keys: KeyPositions,
    pitch: float,
    travel: float,
    stiffness: float,
    desk: bool = False,
) -> None:
    """The keyboard as a mocap body at `pos` (so that practice can shift it): a base, and a key
    cap per key on a sprung slide joint of `travel` (m), pressed by the fingertip only, with a
    site on its top; the space bar has a target site near each end (one per hand's thumb).
    With `desk`, a solid desk under the base that the arm cannot pass beneath."""
    base = spec.worldbody.add_body(name="keyboard", pos=pos, mocap=True)
    near_edge = KEYBOARD_HALF_DEPTH * pitch
    base.add_geom(
        name="keyboard_base",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[0, 0, -0.02],
        size=[near_edge, 5.6 * pitch, 0.01],
        contype=0,
        conaffinity=2,
        rgba=[0.25, 0.25, 0.28, 1],
    )
    if desk:
        half_x = near_edge + DESK_BEYOND / 2  # the near edge to DESK_BEYOND past the far one
        base.add_geom(
            name="desk",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[DESK_BEYOND / 2, 0, -0.03 - DESK_DEPTH / 2],
            size=[half_x, DESK_HALF_WIDTH, DESK_DEPTH / 2],
            contype=0,
            conaffinity=2,
            rgba=[0.55, 0.42, 0.3, 1],
        )
    for key, name in zip(KEYS, key_names()):
        x, y, half_w = keys[key]
        body = base.add_body(name=f"key_{name}", pos=[x - pos[0], y - pos[1], 0.0])
        body.add_joint(
            name=f"key_{name}",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0, 0, 1],
            range=[-travel, 0.0],
            stiffness=stiffness,
            damping=3.0,
        )
        body.add_geom(
            name=f"key_{name}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.42 * pitch, (half_w - 0.08) * pitch, KEY_HEIGHT],
            mass=0.02,
            contype=0,
            conaffinity=FINGERTIP_BIT,  # pressed by the fingertip; the hand passes over
            rgba=[0.92, 0.92, 0.9, 1],
        )
        body.add_site(name=f"key_{name}_top", pos=[0, 0, KEY_HEIGHT], size=[0.003, 0, 0])
    # a thumb hits the space bar near its own end: one target point per hand
    space = spec.body("key_space")
    for side, sign in (("right", -1.0), ("left", 1.0)):
        end = sign * (SPACE_WIDTH / 2 - 1.0) * pitch
        space.add_site(name=f"space_{side}", pos=[0, end, KEY_HEIGHT], size=[0.003, 0, 0])
