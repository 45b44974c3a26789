"""Choice reaction: press the button whose colour the display shows, with force in a window."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from envs.errors import require_interval, require_positive
from envs.models.arm_model import moving_root
from envs.tasks.base import Marker, StepOutcome, TaskSim
from envs.tasks.declarations import CHOICE_REACTION
from envs.tasks.env import HCIEnv
from envs.tasks.records import row_norm

COLOURS = ("red", "green", "blue", "yellow")
ONE_HOT = np.eye(len(COLOURS))  # row k: the observation of colour k
RGBA = ([0.9, 0.2, 0.2, 1], [0.2, 0.8, 0.3, 1], [0.2, 0.3, 0.9, 1], [0.9, 0.85, 0.2, 1])
PER_BUTTON = 5  # sensor values per button: tip found, tip force (3), any arm contact found
BUTTON_HALF = (0.01, 0.035, 0.035)  # depth, width, height (m)


class ChoiceReactionSim(TaskSim):
    """Four buttons (real bodies with contact) on a panel in front; a one-hot display colour.

    A goal state is a press of the matching button by the end effector with a contact force
    inside `force_window` (N) at any physics substep. A press of another button, or a touch of
    a button by any other part of the arm, is not a success (both are counted).
    """

    declaration = CHOICE_REACTION
    n_trials = 10
    trial_seconds = 4.0
    episode_seconds = 40.0
    # the colour shown (one-hot), button faces - fingertip, time in trial / limit, the
    # fingertip's force on each button / the window's top
    task_obs_parts = (4, 12, 1, 4)
    substep_sensors = True

    def __init__(
        self,
        n: int = 1,
        *,
        force_window: tuple[float, float] = (25.0, 50.0),
        button_spacing: float = 0.1,
        **kwargs: Any,
    ) -> None:
        require_positive("choice_reaction", button_spacing=button_spacing)
        require_interval("choice_reaction", "force_window", force_window)
        self.force_window = tuple(float(f) for f in force_window)
        self.button_spacing = button_spacing
        self.colour = np.zeros(n, dtype=int)
        self.tip_force = np.zeros((n, 4))
        self.counts = np.zeros((n, 4))  # wrong presses, side contacts, touches, peak force
        super().__init__(n, **kwargs)

    def build_scene(self, spec: mujoco.MjSpec) -> None:
        arm = self.arm
        face_x = arm.workspace_center[0]
        cy, cz = arm.workspace_center[1], arm.workspace_center[2]
        s = self.button_spacing
        offsets = [(s, s), (-s, s), (s, -s), (-s, -s)]
        self.button_face = np.array([[face_x, cy + dy, cz + dz] for dy, dz in offsets])
        panel = spec.worldbody.add_body(name="panel", pos=[face_x + 0.03, cy, cz])
        panel.add_geom(
            name="panel",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.01, 2.5 * s, 2.5 * s],
            contype=0,
            conaffinity=2,
            rgba=[0.3, 0.3, 0.3, 0.35],  # see-through in pictures: buttons face the user
        )
        root = moving_root(spec, arm.end_effector)
        for k, (dy, dz) in enumerate(offsets):
            button = spec.worldbody.add_body(
                name=f"button_{COLOURS[k]}", pos=[face_x + BUTTON_HALF[0], cy + dy, cz + dz]
            )
            geom = f"button_{COLOURS[k]}"
            button.add_geom(
                name=geom,
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=list(BUTTON_HALF),
                contype=0,
                conaffinity=2,
                rgba=RGBA[k],
                solref=[0.02, 1.0],
            )
            for data, obj1, kind1 in (
                ("found force", "ee_contact", mujoco.mjtObj.mjOBJ_GEOM),
                ("found", root, mujoco.mjtObj.mjOBJ_XBODY),
            ):
                spec.add_sensor(
                    name=f"{geom}_{'tip' if kind1 == mujoco.mjtObj.mjOBJ_GEOM else 'arm'}",
                    type=mujoco.mjtSensor.mjSENS_CONTACT,
                    objtype=kind1,
                    objname=obj1,
                    reftype=mujoco.mjtObj.mjOBJ_GEOM,
                    refname=geom,
                    intprm=[_data_bits(data), 3, 1],  # data bits, reduce=netforce, num=1
                )

    def new_trial(self, i: int) -> None:
        rng = self.rngs[i]
        previous = self.colour[i] if self.trial_index[i] > 0 else -1
        choices = [k for k in range(4) if k != previous]
        self.colour[i] = choices[rng.integers(len(choices))]
        self.counts[i] = 0.0

    def task_observation(self, parts: tuple[np.ndarray, ...]) -> None:
        colour, buttons, time, force = parts
        colour[...] = ONE_HOT[self.colour]
        faces = self.button_face[None, :, :] - self.ee_xpos[:, None, :]
        buttons[...] = faces.reshape(self.n, 12)
        np.divide(self.trial_t, self.trial_limit, out=time)
        np.divide(self.tip_force, self.force_window[1], out=force)

    def update(self, tip: np.ndarray, sensors: np.ndarray | None) -> StepOutcome:
        assert sensors is not None
        s = sensors.reshape(self.n, self.frame_skip, 4, PER_BUTTON)
        tip_found = s[..., 0] > 0
        force = np.linalg.norm(s[..., 1:4], axis=-1) * tip_found  # (n, substeps, 4)
        arm_found = s[..., 4]
        lo, hi = self.force_window
        rows = np.arange(self.n)
        correct = force[rows, :, self.colour]  # (n, substeps)
        success = ((correct >= lo) & (correct <= hi)).any(axis=1)
        other = force.copy()
        other[rows, :, self.colour] = 0.0
        wrong = (other >= lo).any(axis=(1, 2))
        side = (arm_found > tip_found).any(axis=(1, 2))
        touched = tip_found[rows, :, self.colour].any(axis=1)
        self.tip_force = force[:, -1, :]
        self.counts[:, 0] += wrong
        self.counts[:, 1] += side
        self.counts[:, 2] += touched
        np.maximum(self.counts[:, 3], correct.max(axis=1), out=self.counts[:, 3])
        d = row_norm(tip - self.button_face[self.colour])
        self.note_approach(d / BUTTON_HALF[1], touched)
        timeout = self.trial_t >= self.trial_limit
        ended = success | timeout
        for i in ended.nonzero()[0].tolist():
            wrong_n, side_n, touch_n, peak = self.counts[i]
            self.end_trial(
                i,
                bool(success[i]),
                button=COLOURS[self.colour[i]],
                wrong_presses=int(wrong_n),
                side_contacts=int(side_n),
                touch_steps=int(touch_n),
                peak_force=float(peak),
            )
        return StepOutcome(success.astype(float), d, d, touched)

    def markers(self, i: int) -> list[Marker]:
        # the display: a lamp above the panel in the colour of the button to press
        lamp = self.button_face.mean(axis=0) + [0.0, 0.0, 3.2 * self.button_spacing]
        return [Marker(lamp, 0.03, tuple(RGBA[self.colour[i]]))]

    def task_diagnostics(self, i: int) -> dict[str, float]:
        trials = self.trials[i]
        if not trials:
            return {}
        peaks = [t["peak_force"] for t in trials if t["success"]]
        return {
            "wrong_presses": float(np.mean([t["wrong_presses"] > 0 for t in trials])),
            "side_contacts": float(np.mean([t["side_contacts"] > 0 for t in trials])),
            "contact_without_success": float(
                np.mean([t["touch_steps"] > 0 and not t["success"] for t in trials])
            ),
            "median_press_force": float(np.median(peaks)) if peaks else 0.0,
        }


def _data_bits(data: str) -> int:
    bits = {"found": 1, "force": 2, "torque": 4, "dist": 8, "pos": 16, "normal": 32, "tangent": 64}
    return sum(bits[d] for d in data.split())


class ChoiceReactionEnv(HCIEnv):
    task_class = ChoiceReactionSim
