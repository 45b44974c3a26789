"""What a guideline decision reads: the procedure's parameters, the rounds trained so far and
the evidence the rules test (success, instability, approach, the learning curve's plateau)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import cached_property
from typing import Any

from envs.rewards import canonical_reward
from envs.tasks.declaration import ONE_SHOT
from envs.tasks.declarations import declaration

SHOWN = ("closest_approach", "reached_rate", "movement", "tremor")
"""Diagnostics every decision shows (when the round has them), after the main metric."""


def bonus_ends_trial(task: str) -> bool:
    """Whether the task's bonus ends a trial (its declaration; an undeclared task: yes)."""
    decl = declaration(task)
    return decl is None or decl.bonus == ONE_SHOT


@dataclass(frozen=True)
class GuidelineParams:
    """Thresholds and step factors of the procedure, with the paper's results behind them."""

    success_target: float = 0.9
    """Stop when the task's main metric reaches this (the paper calls >= 90% success)."""
    bonus_one_shot: float = 8.0
    """Start bonus when the bonus ends a trial: the paper's baseline w_bonus = 8 (G3)."""
    bonus_per_step: float = 0.5
    """Start bonus when it is earned every step: the paper's tracking baseline 0.5 (G3)."""
    bonus_step: float = 4.0
    """Factor to raise/lower the bonus: the paper's grid (0.5, 8, 50) steps by ~6-16x; 4x moves
    one grid cell without skipping the working range."""
    distance_step: float = 2.0
    """Factor for the distance weight: the paper's grid doubles (0.125 ... 1)."""
    distance_start: float = 1.0
    """Distance weight of the start (G1); G5 restores it while lowering a dominating effort."""
    effort_start: float = 1.0
    """Effort weight when an effort model is added: the paper's baseline w_effort = 1 (G4)."""
    effort_step: float = 5.0
    """Factor for the effort weight: the paper's grid 0.2, 1, 5 steps by 5x."""
    effort_min: float = 0.05
    """Below this the effort term is dropped instead of lowered further."""
    reached_rate: float = 0.5
    """G3a: 'reaches the target but does not complete' = at least this share of trials reached
    the target (entered the sphere / touched the button) while success stays below target."""
    approach_ratio: float = 1.5
    """G5: 'fails to approach' = the closest approach stays farther than this many target sizes
    from the target surface, averaged over trials."""
    frozen_movement: float = 0.03
    """G5: 'freezes' = the fingertip moves less than this (m/s) on average (effort too strong)."""
    tremor_limit: float = 1000.0
    """G4: 'instability' = RMS fingertip jerk while inside the target above this (m/s^3).
    Measured on the arm model: policies that succeed without effort 380-670 (pointing,
    choice reaction), with an effort term 30-150; only trembling beyond what successful
    policies show counts."""
    contact_limit: float = 0.3
    """G4: 'presses with the wrong body part / wrong button' in more than this share of trials."""
    slow_fraction: float = 0.8
    """G3a: 'converged slowly' = the learning curve's plateau comes after this fraction of the
    training budget."""
    plateau_tolerance: float = 0.05
    """The plateau is the first evaluation within this of the final objective."""
    worse_margin: float = 0.05
    """G3a back-off: a bonus raise 'made it worse' when the main metric fell by more than this
    (smaller drops are within the evaluation-to-evaluation noise, as for the plateau)."""


@dataclass
class Decision:
    """One step of the procedure: what it saw, which guideline it applied, what it proposes."""

    round: int
    guideline: str  # G1..G5, 'start' or 'stop'
    action: str
    evidence: dict[str, float] = field(default_factory=dict)
    reward: dict[str, Any] | None = None  # the next configuration (None when stopping)
    best: dict[str, Any] | None = None  # set when stopping

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class Round:
    """A finished round: the reward trained and its results averaged over seeds."""

    reward: dict[str, Any]
    metrics: dict[str, float]
    diagnostics: dict[str, float]
    curve: list[tuple[int, float]]
    total_timesteps: int


def start_config(task: str, params: GuidelineParams) -> dict[str, Any]:
    """G1, G2, G4: exponential distance (w = 1) + bonus, no effort; G3: bonus by bonus kind."""
    bonus = params.bonus_one_shot if bonus_ends_trial(task) else params.bonus_per_step
    return canonical_reward(
        {
            "bonus_weight": bonus,
            "distance_kind": "exponential",
            "distance_weight": params.distance_start,
            "effort_model": "zero",
            "effort_weight": 0.0,
        }
    )


def steps_to_plateau(curve: list[tuple[int, float]], tolerance: float) -> int | None:
    """The first evaluation step whose objective is within `tolerance` of the final one."""
    if not curve:
        return None
    final = curve[-1][1]
    for step, value in curve:
        if value >= final - tolerance:
            return int(step)
    return int(curve[-1][0])


def unstable(r: Round, p: GuidelineParams) -> dict[str, float]:
    """The instability evidence of a round (empty when stable)."""
    d = r.diagnostics
    evidence = {}
    if d.get("tremor", 0.0) > p.tremor_limit:
        evidence["tremor"] = d["tremor"]
    for key in ("side_contacts", "wrong_presses"):
        if d.get(key, 0.0) > p.contact_limit:
            evidence[key] = d[key]
    return evidence


def bonus_raise_that_hurt(history: list[Round], metric: str, p: GuidelineParams) -> Round | None:
    """The round before the last when the last only raised the bonus weight and did worse (by
    more than `worse_margin`); None otherwise."""
    if len(history) < 2:
        return None
    before, last = history[-2], history[-1]
    raised = last.reward["bonus_weight"] > before.reward["bonus_weight"]
    only_bonus = {**before.reward, "bonus_weight": last.reward["bonus_weight"]} == last.reward
    drop = before.metrics.get(metric, 0.0) - last.metrics.get(metric, 0.0)
    return before if raised and only_bonus and drop > p.worse_margin else None


def best_round(history: list[Round], metric: str, p: GuidelineParams) -> dict[str, Any]:
    """The best stable configuration so far (any, if none is stable)."""
    stable = [r for r in history if not unstable(r, p)] or history
    best = max(stable, key=lambda r: r.metrics.get(metric, 0.0))
    return {"reward": best.reward, metric: best.metrics.get(metric, 0.0)}


@dataclass
class Evidence:
    """The history a decision reads, seen through the last round: what the rules test."""

    task: str
    metric: str
    history: list[Round]
    params: GuidelineParams

    @property
    def last(self) -> Round:
        return self.history[-1]

    @property
    def reward(self) -> dict[str, Any]:
        """The last round's reward (none before the first round)."""
        return dict(self.last.reward) if self.history else {}

    @property
    def value(self) -> float:
        """The last round's main metric."""
        return self.last.metrics.get(self.metric, 0.0)

    def diagnostic(self, key: str, default: float = 0.0) -> float:
        return self.last.diagnostics.get(key, default)

    @cached_property
    def one_shot(self) -> bool:
        return bonus_ends_trial(self.task)

    @property
    def has_effort(self) -> bool:
        return self.reward["effort_model"] != "zero"

    @cached_property
    def shaky(self) -> dict[str, float]:
        """The instability evidence of the last round (empty when stable)."""
        return unstable(self.last, self.params)

    @cached_property
    def ever_unstable(self) -> bool:
        """Whether any round so far was unstable (what calls for an effort term, G4)."""
        return any(unstable(r, self.params) for r in self.history)

    @property
    def succeeded(self) -> bool:
        """The main metric reached the target without instability."""
        return self.value >= self.params.success_target and not self.shaky

    @cached_property
    def plateau(self) -> int | None:
        return steps_to_plateau(self.last.curve, self.params.plateau_tolerance)

    @property
    def slow(self) -> bool:
        """The learning curve plateaued late in the training budget."""
        limit = self.params.slow_fraction * self.last.total_timesteps
        return self.plateau is not None and self.plateau > limit

    @property
    def far(self) -> bool:
        return self.diagnostic("closest_approach") > self.params.approach_ratio

    @property
    def frozen(self) -> bool:
        return self.diagnostic("movement", 1.0) < self.params.frozen_movement

    @cached_property
    def before_raise(self) -> Round | None:
        """The better round before a bonus raise that made things worse (None if none)."""
        return bonus_raise_that_hurt(self.history, self.metric, self.params)

    def shown(self) -> dict[str, float]:
        """The numbers every decision shows: the main metric and the diagnostics in SHOWN."""
        d = self.last.diagnostics
        return {self.metric: self.value, **{k: d[k] for k in SHOWN if k in d}}
