"""The paper's reward-design guidelines G1-G5 as an automated search policy.

One decision per finished round of trainings: the tuner reads the round's metrics and behaviour
diagnostics (averaged over seeds), applies the first guideline that the evidence calls for, and
proposes the next reward configuration, or stops. `decide` is a pure function of the history,
so the procedure is reproducible and resumable from the stored rounds.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from envs.rewards import canonical_reward
from envs.tasks.declaration import ONE_SHOT
from envs.tasks.declarations import declaration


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


def decide(
    task: str,
    metric: str,
    history: list[Round],
    params: GuidelineParams,
    tried: list[dict[str, Any]],
) -> Decision:
    """The next decision after the last round of `history` (the first when it is empty)."""
    n = len(history)
    if n == 0:
        return Decision(
            0,
            "start",
            "distance (exponential, w=1) + task bonus, no effort "
            "(G1, G2, G4); bonus weight by bonus kind (G3)",
            reward=start_config(task, params),
        )
    r = history[-1]
    p = params
    reward = dict(r.reward)
    value = r.metrics.get(metric, 0.0)
    d = r.diagnostics
    evidence = {
        metric: value,
        **{k: d[k] for k in ("closest_approach", "reached_rate", "movement", "tremor") if k in d},
    }
    shaky = unstable(r, p)
    one_shot = bonus_ends_trial(task)

    def propose(guideline: str, action: str, **change: Any) -> Decision:
        new = canonical_reward({**reward, **change})
        if new in tried:
            return finish(f"{action} would repeat a configuration already trained")
        return Decision(n, guideline, action, evidence, reward=new)

    def finish(why: str) -> Decision:
        return Decision(n, "stop", why, evidence, best=best_round(history, metric, p))

    if value >= p.success_target and not shaky:
        plateau = steps_to_plateau(r.curve, p.plateau_tolerance)
        slow = plateau is not None and plateau > p.slow_fraction * r.total_timesteps
        if slow and one_shot and reward["bonus_weight"] > p.bonus_one_shot / p.bonus_step**2:
            evidence["steps_to_plateau"] = float(plateau)
            lowered = reward["bonus_weight"] / p.bonus_step
            if canonical_reward({**reward, "bonus_weight": lowered}) not in tried:
                return propose(
                    "G3a",
                    f"succeeded but converged slowly: lower the bonus weight to {lowered:g}",
                    bonus_weight=lowered,
                )
        return finish(f"{metric} {value:.2f} >= {p.success_target} without instability")
    if reward["distance_weight"] == 0.0:
        return propose(
            "G1",
            "no guidance term: add exponential distance (w=1)",
            distance_kind="exponential",
            distance_weight=1.0,
        )
    if reward["bonus_weight"] == 0.0:
        start = p.bonus_one_shot if one_shot else p.bonus_per_step
        return propose("G2", f"no task bonus: add one (w={start:g})", bonus_weight=start)

    def balance(what: str, effort_steps: int) -> Decision:
        """G5, effort against guidance: lower the effort weight (drop it below the minimum) and
        bring a weak distance weight back to the start; without effort, raise the distance."""
        if reward["effort_model"] == "zero":
            raised = reward["distance_weight"] * p.distance_step
            return propose(
                "G5", f"{what}: raise the distance weight to {raised:g}", distance_weight=raised
            )
        lowered = reward["effort_weight"] / p.effort_step**effort_steps
        change: dict[str, Any] = {"effort_weight": lowered}
        actions = [f"lower the effort weight to {lowered:g}"]
        if lowered < p.effort_min:
            change, actions = {"effort_model": "zero"}, ["drop the effort term"]
        if reward["distance_weight"] < p.distance_start:  # "or increase the distance weight"
            change["distance_weight"] = p.distance_start
            actions.append(f"raise the distance weight to {p.distance_start:g}")
        return propose("G5", f"{what}: {' and '.join(actions)}", **change)

    far = d.get("closest_approach", 0.0) > p.approach_ratio
    frozen = d.get("movement", 1.0) < p.frozen_movement
    if far or frozen:
        # a frozen arm is effort outweighing everything: two steps down at once
        return balance("freezes" if frozen else "fails to approach the target", 2 if frozen else 1)
    if shaky:
        evidence.update(shaky)
        if reward["effort_model"] == "zero":
            return propose(
                "G4",
                f"instability ({', '.join(shaky)}): add DC effort (w={p.effort_start:g})",
                effort_model="dc",
                effort_weight=p.effort_start,
            )
        raised = reward["effort_weight"] * p.effort_step
        return propose(
            "G5",
            f"instability ({', '.join(shaky)}): raise the effort weight to {raised:g}",
            effort_weight=raised,
        )
    before = bonus_raise_that_hurt(history, metric, p)
    if one_shot and before is not None:
        lowered = before.reward["bonus_weight"] / p.bonus_step
        evidence[f"{metric}_before_raise"] = before.metrics.get(metric, 0.0)
        return propose(
            "G3a",
            f"raising the bonus weight made it worse (too large a bonus slows learning): "
            f"lower it below the better round's {before.reward['bonus_weight']:g} to {lowered:g}",
            bonus_weight=lowered,
        )
    if one_shot and d.get("reached_rate", 0.0) >= p.reached_rate:
        raised = reward["bonus_weight"] * p.bonus_step
        return propose(
            "G3a",
            f"reaches the target but does not complete the trial: raise the "
            f"bonus weight to {raised:g}",
            bonus_weight=raised,
        )
    if not one_shot:
        lowered = reward["bonus_weight"] / p.bonus_step
        return propose(
            "G3b",
            f"per-step bonus and inaccurate tracking: keep the bonus low ({lowered:g})",
            bonus_weight=lowered,
        )
    return balance("approaches without reaching", 1)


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


def story(decisions: list[dict[str, Any]], metric: str) -> str:
    """The decision trace as text for `sweeper explain`."""
    lines = []
    for d in decisions:
        seen = ", ".join(f"{k} {v:.3g}" for k, v in d["evidence"].items())
        head = f"round {d['round']}: [{d['guideline']}] {d['action']}"
        lines.append(head + (f"\n    because {seen}" if seen else ""))
        if d["reward"]:
            r = d["reward"]
            effort = (
                f"{r['effort_model']} x {r['effort_weight']:g}"
                if r["effort_model"] != "zero"
                else "none"
            )
            lines.append(
                f"    -> train bonus {r['bonus_weight']:g}, distance {r['distance_kind']} "
                f"x {r['distance_weight']:g}, effort {effort}"
            )
        if d.get("best"):
            lines.append(f"    best: {d['best']}")
    return "\n".join(lines)
