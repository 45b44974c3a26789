"""Remote control: tilt a gamepad's joystick with the fingertip to park a toy car in a target.

The joystick is a real lever on a sprung hinge (one axis: left-right, or forward-backward as in
the paper with `joystick_axis: forward`) with a knob the fingertip pushes; its tilt drives a car
along a rail in front of the body at a speed proportional to the tilt.
Success: the car is inside the target area at the end of the 10 s episode (no early
termination; the bonus is earned in every step the car is inside). Reward: the car-target
distance (weight `distance_weight`), the fingertip-joystick distance (its own weight,
`joystick_distance_weight`, by default the same), the bonus, optionally a bonus for touching
the joystick (`contact_bonus_weight`), and effort.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from envs.errors import EnvConfigError
from envs.rewards import distance_term
from envs.tasks.base import FINGERTIP_RADIUS, Marker, StepOutcome, TaskSim
from envs.tasks.declarations import REMOTE_CONTROL
from envs.tasks.env import HCIEnv
from envs.tasks.records import row_norm

KNOB_RADIUS = 0.02
STICK_LENGTH = 0.07
# the hinge's axis per `joystick_axis`: a positive tilt moves the knob to the user's left (+y)
# or away from the body (+x)
JOYSTICK_AXES = {"sideways": [-1.0, 0.0, 0.0], "forward": [0.0, 1.0, 0.0]}


class RemoteControlSim(TaskSim):
    """Gamepad in front of the body; the car's rail runs left-right beyond it."""

    declaration = REMOTE_CONTROL
    episode_seconds = 10.0
    # knob - fingertip, tilt, tilt velocity, goal - car, car velocity, time in episode / length
    task_obs_parts = (3, 1, 1, 1, 1, 1)

    def __init__(
        self,
        n: int = 1,
        *,
        max_tilt: float = 0.5,
        car_speed: float = 0.3,
        rail_half_length: float = 0.4,
        target_half_width: float = 0.06,
        joystick_distance_weight: float | None = None,
        contact_bonus_weight: float = 0.0,
        joystick_axis: str = "sideways",
        gamepad_offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
        **kwargs: Any,
    ) -> None:
        try:
            self.gamepad_offset = np.array(gamepad_offset, dtype=float)
        except (TypeError, ValueError):
            self.gamepad_offset = np.array([np.nan])
        if self.gamepad_offset.shape != (3,) or not np.all(np.isfinite(self.gamepad_offset)):
            raise EnvConfigError(
                f"remote_control: gamepad_offset {gamepad_offset!r} must be [forward, left, up]"
                " in m from the gamepad's default place (default [0, 0, 0])"
            )
        if joystick_axis not in JOYSTICK_AXES:
            raise EnvConfigError(
                f"remote_control: joystick_axis {joystick_axis!r} must be one of "
                f"{sorted(JOYSTICK_AXES)}"
            )
        self.joystick_axis = joystick_axis
        for name, value in (
            ("max_tilt", max_tilt),
            ("car_speed", car_speed),
            ("rail_half_length", rail_half_length),
            ("target_half_width", target_half_width),
        ):
            if value <= 0:
                raise EnvConfigError(f"remote_control: {name} {value!r} must be positive")
        for name, value in (
            ("joystick_distance_weight", joystick_distance_weight),
            ("contact_bonus_weight", contact_bonus_weight),
        ):
            if value is not None and value < 0:
                raise EnvConfigError(f"remote_control: {name} {value!r} must be >= 0")
        self.max_tilt, self.car_speed = max_tilt, car_speed
        self.rail, self.half_width = rail_half_length, target_half_width
        self.car = np.zeros(n)
        self.car_vel = np.zeros(n)
        self.goal = np.zeros(n)
        self.first_entry = np.full(n, np.nan)
        self.contact_steps = np.zeros(n)
        self.car_curve: list[list[float]] = [[] for _ in range(n)]
        super().__init__(n, **kwargs)
        cfg = self.reward_config
        self.joystick_weight = (
            cfg.distance_weight if joystick_distance_weight is None else joystick_distance_weight
        )
        self.contact_weight = contact_bonus_weight
        m = self.model
        self.tilt_qpos = m.joint("joystick").qposadr[0]
        self.tilt_dof = m.joint("joystick").dofadr[0]
        self.knob = m.site("joystick_knob").id

    def build_scene(self, spec: mujoco.MjSpec) -> None:
        arm = self.arm
        c = arm.workspace_center
        pad = np.array([c[0] - 0.05, c[1], arm.shoulder[2] - 0.3]) + self.gamepad_offset
        self.rail_origin = np.array([c[0] + 0.35, c[1], pad[2] - 0.05])
        gamepad = spec.worldbody.add_body(name="gamepad", pos=pad)
        gamepad.add_geom(
            name="gamepad",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.05, 0.08, 0.015],
            contype=0,
            conaffinity=2,
            rgba=[0.15, 0.15, 0.18, 1],
        )
        stick = gamepad.add_body(name="joystick", pos=[0, 0, 0.015])
        # tilting one way or the other along its axis, so the fingertip can push it either
        # way; a spring brings it back upright
        stick.add_joint(
            name="joystick",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=JOYSTICK_AXES[self.joystick_axis],
            range=[-self.max_tilt, self.max_tilt],
            stiffness=0.4,
            damping=0.02,
            armature=0.001,
        )
        stick.add_geom(
            name="stick",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0, 0, 0, 0, 0, STICK_LENGTH],
            size=[0.006, 0, 0],
            mass=0.02,
            contype=0,
            conaffinity=2,
            rgba=[0.3, 0.3, 0.3, 1],
        )
        stick.add_geom(
            name="knob",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            pos=[0, 0, STICK_LENGTH],
            size=[KNOB_RADIUS, 0, 0],
            mass=0.01,
            contype=0,
            conaffinity=2,
            rgba=[0.8, 0.1, 0.1, 1],
        )
        stick.add_site(name="joystick_knob", pos=[0, 0, STICK_LENGTH], size=[0.004, 0, 0])

    def reset_task(self, i: int) -> None:
        rng = self.rngs[i]
        self.goal[i] = rng.uniform(-self.rail + self.half_width, self.rail - self.half_width)
        while True:  # start the car clearly outside the target
            self.car[i] = rng.uniform(-self.rail, self.rail)
            if abs(self.car[i] - self.goal[i]) > self.half_width + 0.1:
                break
        self.car_vel[i] = 0.0
        self.first_entry[i] = np.nan
        self.contact_steps[i] = 0.0
        self.car_curve[i] = []

    def tilt(self) -> np.ndarray:
        """Joystick tilt in [-1, 1] (knob to the user's left, or forward, positive)."""
        return np.clip(self.qpos[:, self.tilt_qpos] / self.max_tilt, -1.0, 1.0)

    def task_observation(self, parts: tuple[np.ndarray, ...]) -> None:
        knob, tilt, tilt_velocity, goal, car_velocity, time = parts
        np.subtract(self.site_xpos[:, self.knob], self.ee_xpos, out=knob)
        tilt[:] = self.tilt()
        tilt_velocity[:] = self.qvel[:, self.tilt_dof] * 0.1
        np.subtract(self.goal, self.car, out=goal)
        car_velocity[:] = self.car_vel
        time[:] = self.t * self.dt / self.episode_seconds

    def update(self, tip: np.ndarray, sensors: np.ndarray | None) -> StepOutcome:
        # the car follows the knob: tilted left (+y) or forward it drives left, else right
        self.car_vel = self.car_speed * self.tilt()
        self.car = np.clip(self.car + self.car_vel * self.dt, -self.rail, self.rail)
        off = np.abs(self.car - self.goal)
        inside = off < self.half_width
        car_distance = np.maximum(off - self.half_width, self.zeros)
        knob_distance = row_norm(self.site_xpos[:, self.knob] - tip)
        touching = knob_distance < KNOB_RADIUS + FINGERTIP_RADIUS + 0.004  # the radii and 4 mm
        self.contact_steps += touching
        now = self.t * self.dt
        self.first_entry = np.where(np.isnan(self.first_entry) & inside, now, self.first_entry)
        for i in range(self.n):
            if self.t[i] % 10 == 0:  # the car-target distance over time, every 0.5 s
                self.car_curve[i].append(float(car_distance[i]))
        kind = self.reward_config.distance_kind
        extra = (
            ("joystick_distance", self.joystick_weight, -1.0, distance_term(knob_distance, kind)),
            ("contact_bonus", self.contact_weight, 1.0, touching.astype(float)),
        )
        return StepOutcome(inside.astype(float), car_distance, car_distance, inside, extra)

    def episode_metrics(self, i: int) -> dict[str, float]:
        steps = max(int(self.t[i]), 1)
        inside = abs(self.car[i] - self.goal[i]) < self.half_width
        entry = self.first_entry[i]
        return {
            "success_rate": float(inside),  # parked inside at the end
            "mean_distance": float(self.surface_sum[i] / steps),  # car to target area (m)
            "final_distance": float(max(abs(self.car[i] - self.goal[i]) - self.half_width, 0)),
            "time_inside": float(self.inside_steps[i] / steps),
            "time_to_first_entry": float(self.episode_seconds if np.isnan(entry) else entry),
        }

    def task_diagnostics(self, i: int) -> dict[str, Any]:
        steps = max(int(self.t[i]), 1)
        return {
            "joystick_contact": float(self.contact_steps[i] / steps),
            "car_distance_curve": self.car_curve[i],
        }

    def markers(self, i: int) -> list[Marker]:
        along = np.array([0.0, 1.0, 0.0])
        car = self.rail_origin + along * self.car[i]
        goal = self.rail_origin + along * self.goal[i]
        return [
            Marker(goal, self.half_width, (0.2, 0.8, 0.3, 0.4)),
            Marker(car, 0.03, (0.2, 0.4, 0.9, 1.0)),
        ]


class RemoteControlEnv(HCIEnv):
    task_class = RemoteControlSim
