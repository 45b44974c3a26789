"""A trial's result: what `run_trial` returns, a Ray worker sends back and the store keeps.

The objective becomes the Optuna trial's value, the curve its intermediate values, and every
other field a user attribute of the same name (`attrs`); `RECORDED` are the fields that
`sweeper results` reads back (with the trial's identity and failure reason).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any


@dataclass(frozen=True)
class TrialResult:
    """One finished training: the paper's evaluation and what it took."""

    objective: float  # the spec's objective metric of the final evaluation
    metrics: dict[str, float]
    diagnostics: dict[str, float]
    applied_weights: dict[str, float]  # the weights the evaluation env reported applying
    effort_coefficients: dict[str, float]
    curve: list[list[float]]  # [step, objective] of each evaluation during training
    steps: int
    resumed_from: int | None  # the checkpoint's steps this run started from
    attempts: list[list[int]]  # [start, reached] per run of the trial
    wall_s: float
    cpu_s: float
    node: str
    artifacts: dict[str, str] = field(default_factory=dict)  # dir, model, tensorboard, evaluation

    def attrs(self) -> dict[str, Any]:
        """The user attributes the store writes (all but the objective and the curve)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name in STORED}


STORED = tuple(f.name for f in fields(TrialResult) if f.name not in ("objective", "curve"))
RECORDED = ("metrics", "diagnostics", "steps", "wall_s", "node")
