"""What the tuner benchmark trains per task (steps, target, evaluation episodes, options) and
the guideline tuner's failing starts, the same five for every task."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Task:
    """What a task's trainings get: steps (from the learning benchmarks, with a margin), the
    target of its main metric, evaluation episodes, options."""

    steps: int
    target: float
    why: str
    episodes: int = 5
    task_kwargs: dict[str, Any] = field(default_factory=dict)


TASKS = {
    "pointing": Task(
        400_000, 0.9, "90% at 213k-266k steps (learn_core_tasks, 3 seeds; one at 86% at 370k)"
    ),
    "choice_reaction": Task(320_000, 0.9, "90% at 160k-213k steps (learn_core_tasks, 3 seeds)"),
    "tracking": Task(1_000_000, 0.8, "time inside 0.87-0.90 after 1M steps (learn_core_tasks)"),
    "remote_control": Task(
        1_250_000,
        0.9,
        "distance + bonus: 70% at 0.75M-1M, 100% at 1.25M steps (learn_case_studies, seed 0); "
        "10 evaluation episodes as the paper's case study (one trial each)",
        episodes=10,
    ),
    "typing": Task(
        1_750_000,
        0.9,
        "CER 7% at 1.75M steps with the case study's practice options (learn_case_studies); "
        "not in the default tasks: ~20 min per training",
        task_kwargs={
            "keys_per_episode": 5,
            "keyboard_jitter": 0.03,
            "stop_at_mistake": False,
            "rest_between_keys": 1.0,
        },
    ),
}
DEFAULT_TASKS = ("pointing", "choice_reaction", "tracking", "remote_control")


def starts(task: str) -> dict[str, dict[str, Any]]:
    """The failing starts of the guideline tuner: the guidelines' own start (exponential distance
    w=1 + the task's bonus, no effort) with one of the paper's failures put in.

    - no_bonus: distance only (the arm hovers near the target, touches without pressing);
    - no_distance: bonus only (nothing guides the arm);
    - effort_dominates: + JAC effort x 10 (the arm freezes);
    - bonus_mismatched: the other bonus kind's weight: 0.5 for a bonus that ends a trial
      (pointing, choice reaction, typing), 8 for one earned every step (tracking, remote
      control);
    - weak_distance: distance x 0.1 with JAC effort x 1 (the paper: small distance weights
      with JAC/CTC fail; G5 must restore the distance while lowering the effort).
    """
    from sweeper.guideline import GuidelineParams, bonus_ends_trial, start_config

    params = GuidelineParams()
    base = start_config(task, params)
    one_shot = bonus_ends_trial(task)
    return {
        "no_bonus": {**base, "bonus_weight": 0.0},
        "no_distance": {**base, "distance_weight": 0.0},
        "effort_dominates": {**base, "effort_model": "jac", "effort_weight": 10.0},
        "bonus_mismatched": {
            **base,
            "bonus_weight": params.bonus_per_step if one_shot else params.bonus_one_shot,
        },
        "weak_distance": {
            **base,
            "distance_weight": 0.1,
            "effort_model": "jac",
            "effort_weight": 1.0,
        },
    }
