"""Trial bookkeeping and the episode's metrics and diagnostics of a `TaskSim` (a mixin: the
attributes it reads, n, dt, t, trial_t, n_trials, ..., are the simulation's)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from envs.tasks.base import StepOutcome


def row_norm(x: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row (faster than np.linalg.norm for small arrays)."""
    return np.sqrt(np.add.reduce(x * x, axis=1))


def path_diagnostics(tips: np.ndarray, inside: np.ndarray, dt: float) -> dict[str, float]:
    """Movement diagnostics of an end-effector path sampled every dt (positions (T + 1, 3) at
    steps 0..T, and whether it was inside the target at each step).

    jerk: RMS fingertip jerk (m/s^3, third differences, so from step 3 on); tremor: the same
    while inside the target (a policy that trembles where it should hold still shows it high);
    movement: path length per second (m/s; near 0 for a frozen arm).
    """
    steps = max(len(tips) - 1, 1)
    step_lengths = row_norm(np.diff(tips, axis=0))
    jerk = np.diff(tips, n=3, axis=0) / dt**3  # empty for paths of fewer than 4 points
    jerk_sq = np.sum(jerk * jerk, axis=1)
    holding = inside[3:]
    return {
        "jerk": float(np.sqrt(jerk_sq.sum() / max(steps - 2, 1))),
        "tremor": float(np.sqrt(jerk_sq[holding].sum() / max(holding.sum(), 1))),
        "movement": float(step_lengths.sum() / (steps * dt)),
    }


class EpisodeRecords:
    """Trials, the end effector's path and the paper's metrics of each simulation's episode."""

    n: int
    n_trials: int
    trial_seconds: float
    episode_steps: int
    dt: float
    t: np.ndarray
    trial_t: np.ndarray

    if TYPE_CHECKING:  # task hooks of TaskSim

        def new_trial(self, i: int) -> None: ...

        def task_diagnostics(self, i: int) -> dict[str, float]: ...

    def _init_bookkeeping(self) -> None:
        n = self.n
        # step counters: whole numbers as floats, the dtype of the operands they meet
        self.t = np.zeros(n)
        self.one_step = np.ones(n)
        self.trial_t = np.zeros(n)
        self.trial_index = np.zeros(n, dtype=int)
        self.finished = np.zeros(n, dtype=bool)  # the task ended the episode
        self.terminal = np.zeros(n, dtype=bool)  # ...in a true terminal state (not time-out)
        self.surface_sum = np.zeros(n)
        self.inside_steps = np.zeros(n)
        self.all_ids = np.arange(n)
        self.none_diverged = np.zeros(n, dtype=bool)
        self.zeros = np.zeros(n)  # an operand: np.maximum(x, self.zeros) is faster than with 0.0
        # end-effector positions at steps 0..t of the episode, and whether it was inside
        self.tip_history = np.zeros((n, self.episode_steps + 1, 3))
        self.inside_history = np.zeros((n, self.episode_steps + 1), dtype=bool)
        self.trial_closest = np.full(n, np.inf)  # min surface distance / target radius
        self.trial_reached = np.zeros(n, dtype=bool)
        self.trials: list[list[dict]] = [[] for _ in range(n)]

    def _reset_bookkeeping(self, i: int, tip: np.ndarray) -> None:
        self.t[i] = self.trial_t[i] = self.trial_index[i] = 0
        self.finished[i] = self.terminal[i] = False
        self.surface_sum[i] = self.inside_steps[i] = 0.0
        self.tip_history[i, 0] = tip
        self.trial_closest[i] = np.inf
        self.trial_reached[i] = False
        self.trials[i] = []

    def _track_metrics(self, tip: np.ndarray, out: StepOutcome) -> None:
        self.surface_sum += out.surface_distance
        self.inside_steps += out.inside
        # the path is kept for the episode's movement diagnostics (computed once, at its end)
        t = np.minimum(self.t, self.episode_steps).astype(int)
        self.tip_history[self.all_ids, t] = tip
        self.inside_history[self.all_ids, t] = out.inside

    def note_approach(self, surface_over_radius: np.ndarray, inside: np.ndarray) -> None:
        """Track the closest approach of the current trial (relative to the target's size)."""
        self.trial_closest = np.minimum(self.trial_closest, surface_over_radius)
        self.trial_reached = self.trial_reached | inside

    def end_trial(self, i: int, success: bool, **record: Any) -> None:
        """Record simulation i's current trial, then start the next or finish the episode."""
        seconds = self.trial_t[i] * self.dt if success else self.trial_seconds
        self.trials[i].append(
            {
                "success": bool(success),
                "completion_time": float(seconds),
                "closest_approach": float(self.trial_closest[i]),
                "reached": bool(self.trial_reached[i]),
                **record,
            }
        )
        self.trial_t[i] = 0
        self.trial_closest[i] = np.inf
        self.trial_reached[i] = False
        self.trial_index[i] += 1
        if self.trial_index[i] >= self.n_trials:
            self.finished[i] = True
        else:
            self.new_trial(i)

    def episode_metrics(self, i: int) -> dict[str, float]:
        """The paper's metrics of simulation i's episode."""
        steps = max(int(self.t[i]), 1)
        metrics = {
            "mean_distance": float(self.surface_sum[i] / steps),
            "time_inside": float(self.inside_steps[i] / steps),
        }
        if self.n_trials:
            trials = self.trials[i]
            # trials cut off by the episode limit count as failures with the full timeout
            missing = self.n_trials - len(trials)
            successes = sum(t["success"] for t in trials)
            times = [t["completion_time"] for t in trials] + [self.trial_seconds] * missing
            metrics["success_rate"] = successes / self.n_trials
            metrics["completion_time"] = float(np.mean(times))
        return metrics

    def episode_diagnostics(self, i: int) -> dict[str, Any]:
        """What a person watching the episode would notice, as numbers for the tuner."""
        steps = min(int(self.t[i]), self.episode_steps)
        diagnostics: dict[str, Any] = path_diagnostics(
            self.tip_history[i, : steps + 1], self.inside_history[i, : steps + 1], self.dt
        )
        trials = self.trials[i]
        if trials:
            closest = [min(t["closest_approach"], 10.0) for t in trials]
            diagnostics["closest_approach"] = float(np.mean(closest))
            diagnostics["reached_rate"] = float(np.mean([t["reached"] for t in trials]))
            diagnostics["reached_without_success"] = float(
                np.mean([t["reached"] and not t["success"] for t in trials])
            )
            diagnostics["trials"] = trials
        diagnostics.update(self.task_diagnostics(i))
        return diagnostics
