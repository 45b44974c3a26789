"""Object tracking: follow a sphere (radius 0.05 m) moving as a sum of sines for 10 s."""

from __future__ import annotations

from typing import Any

import numpy as np

from envs.errors import require_interval, require_positive
from envs.tasks.base import Marker, StepOutcome, TaskSim
from envs.tasks.declarations import TRACKING
from envs.tasks.env import HCIEnv
from envs.tasks.records import row_norm

N_SINES = 2


class TrackingSim(TaskSim):
    """Goal state in every step the fingertip is inside the moving target (bonus each step)."""

    declaration = TRACKING
    episode_seconds = 10.0
    task_obs_parts = (3, 3, 1)  # target - fingertip, target velocity, time in episode / length

    def __init__(
        self,
        n: int = 1,
        *,
        radius: float = 0.05,
        frequency_range: tuple[float, float] = (0.1, 0.5),
        **kwargs: Any,
    ) -> None:
        require_positive("tracking", radius=radius)
        require_interval("tracking", "frequency_range", frequency_range)
        self.target_radius = radius
        self.frequency_range = tuple(frequency_range)
        self.freq = np.zeros((n, 3, N_SINES))
        self.phase = np.zeros((n, 3, N_SINES))
        self.target = np.zeros((n, 3))
        self.target_vel = np.zeros((n, 3))
        super().__init__(n, **kwargs)
        half = (self.arm.workspace_high - self.arm.workspace_low) / 2
        self.amplitude = half / N_SINES  # the path never leaves the workspace

    def reset_task(self, i: int) -> None:
        rng = self.rngs[i]
        self.freq[i] = rng.uniform(*self.frequency_range, size=(3, N_SINES))
        self.phase[i] = rng.uniform(0, 2 * np.pi, size=(3, N_SINES))
        self._move(np.array([i]))

    def _move(self, ids: np.ndarray) -> None:
        t = (self.t[ids] * self.dt)[:, None, None]
        w = 2 * np.pi * self.freq[ids]
        angle = w * t + self.phase[ids]
        amp = self.amplitude[None, :]
        self.target[ids] = self.arm.workspace_center + amp * np.sin(angle).sum(axis=2)
        self.target_vel[ids] = amp * (w * np.cos(angle)).sum(axis=2)

    def task_observation(self, parts: tuple[np.ndarray, ...]) -> None:
        offset, velocity, time = parts
        np.subtract(self.target, self.ee_xpos, out=offset)
        velocity[...] = self.target_vel
        time[:] = self.t * self.dt / self.episode_seconds

    def update(self, tip: np.ndarray, sensors: np.ndarray | None) -> StepOutcome:
        self._move(np.arange(self.n))
        d = row_norm(tip - self.target)
        surface = np.maximum(d - self.target_radius, self.zeros)
        inside = d < self.target_radius
        return StepOutcome(inside.astype(float), surface, surface, inside)

    def markers(self, i: int) -> list[Marker]:
        return [Marker(self.target[i].copy(), self.target_radius, (0.95, 0.55, 0.1, 0.5))]


class TrackingEnv(HCIEnv):
    task_class = TrackingSim
