"""Mid-air pointing: keep the fingertip inside a target sphere for 0.5 s; 10 trials of 4 s."""

from __future__ import annotations

from typing import Any

import numpy as np

from envs.errors import require_interval, require_positive
from envs.tasks.base import Marker, StepOutcome, TaskSim
from envs.tasks.declarations import POINTING
from envs.tasks.env import HCIEnv
from envs.tasks.records import row_norm


class PointingSim(TaskSim):
    """Targets of radius U[0.05, 0.15] m anywhere in the model's workspace in front.

    The distance term uses the distance to the target's surface (0 inside), so distance alone
    gives no reason to stay inside: the dwell must be learned from the bonus, as in the paper.
    """

    declaration = POINTING
    n_trials = 10
    trial_seconds = 4.0
    episode_seconds = 40.0
    # target - fingertip, target radius, dwell so far / dwell needed, time in trial / limit
    task_obs_parts = (3, 1, 1, 1)

    def __init__(
        self,
        n: int = 1,
        *,
        dwell_seconds: float = 0.5,
        radius_range: tuple[float, float] = (0.05, 0.15),
        **kwargs: Any,
    ) -> None:
        require_positive("pointing", dwell_seconds=dwell_seconds)
        require_interval("pointing", "radius_range", radius_range, low=1e-3)
        self.dwell_seconds = dwell_seconds
        self.radius_range = tuple(radius_range)
        self.target = np.zeros((n, 3))
        self.radius = np.full(n, 0.1)
        self.dwell = np.zeros(n)  # consecutive steps inside (a step counter, see TaskSim)
        super().__init__(n, **kwargs)
        self.dwell_steps = max(1, int(round(dwell_seconds / self.dt)))
        self.dwell_limit = np.full(n, float(self.dwell_steps))  # the same, as an operand

    def new_trial(self, i: int) -> None:
        rng = self.rngs[i]
        self.target[i] = rng.uniform(self.arm.workspace_low, self.arm.workspace_high)
        self.radius[i] = rng.uniform(*self.radius_range)
        self.dwell[i] = 0

    def task_observation(self, parts: tuple[np.ndarray, ...]) -> None:
        offset, radius, dwell, time = parts
        np.subtract(self.target, self.ee_xpos, out=offset)
        radius[:] = self.radius
        np.divide(self.dwell, self.dwell_limit, out=dwell)
        np.divide(self.trial_t, self.trial_limit, out=time)

    def update(self, tip: np.ndarray, sensors: np.ndarray | None) -> StepOutcome:
        d = row_norm(tip - self.target)
        surface = np.maximum(d - self.radius, self.zeros)
        inside = d < self.radius
        self.note_approach(surface / self.radius, inside)
        self.dwell = (self.dwell + self.one_step) * inside
        success = self.dwell >= self.dwell_limit
        timeout = self.trial_t >= self.trial_limit
        ended = success | timeout
        for i in ended.nonzero()[0].tolist():
            self.end_trial(i, bool(success[i]), radius=float(self.radius[i]))
        return StepOutcome(success.astype(float), surface, surface, inside)

    def markers(self, i: int) -> list[Marker]:
        # green while the fingertip dwells inside, else orange
        rgba = (0.2, 0.8, 0.3, 0.5) if self.dwell[i] else (0.95, 0.55, 0.1, 0.5)
        return [Marker(self.target[i].copy(), float(self.radius[i]), rgba)]


class PointingEnv(HCIEnv):
    task_class = PointingSim
