"""The paper's guidelines G1-G5 as an ordered rule table.

A decision applies the first rule whose condition holds on the evidence of the last round. Each
rule carries its guideline, its condition and change in words (the rule table of docs/cli.md and
`sweeper explain` print them), one line of the paper's rationale, the text of the decisions it
makes, and the code of its condition and change. `decide` reads nothing else.
"""

from __future__ import annotations

import re
import string
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

from sweeper.guideline.evidence import Evidence, GuidelineParams, start_config

REPEATS = " would repeat a configuration already trained"
"""Appended to a rule's action when its proposal was trained before: the procedure stops."""


@dataclass(frozen=True)
class Outcome:
    """What a rule that applies does: the reward change (None: stop), the values its action is
    written with, and the evidence it adds to the decision's."""

    change: dict[str, Any] | None
    words: dict[str, Any] = field(default_factory=dict)
    evidence: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Rule:
    """One guideline rule: when it applies, what it changes and why."""

    guideline: str
    """G1..G5, 'start' or 'stop'."""
    when: str
    """The condition in words; `{name}` is a GuidelineParams field."""
    does: str
    """The change in words; `{name}` is a GuidelineParams field."""
    why: str
    """One line of the paper's rationale."""
    says: str
    """The action of its decisions; `{name}` is one of its outcome's words."""
    applies: Callable[[Evidence], bool]
    """The condition on the evidence."""
    act: Callable[[Evidence], Outcome]
    """The change it makes (called only when it applies)."""
    once: bool = False
    """A proposal trained before passes on to the next rule instead of stopping."""

    def action(self, outcome: Outcome) -> str:
        return self.says.format(**outcome.words)

    def described(self, params: GuidelineParams) -> tuple[str, str]:
        """(when, does) with the parameters' values."""
        values = asdict(params)
        return self.when.format(**values), self.does.format(**values)

    def made(self, action: str) -> bool:
        """Whether an action (without REPEATS) is one this rule writes."""
        parts = string.Formatter().parse(self.says)
        pattern = "".join(
            re.escape(text) + (".+" if name is not None else "") for text, name, *_ in parts
        )
        return re.fullmatch(pattern, action) is not None


def _distance_back(e: Evidence, change: dict[str, Any], actions: list[str]) -> Outcome:
    """`change`, and a distance weight below the start's back to it (G5's "or increase the
    distance weight")."""
    start = e.params.distance_start
    if e.reward["distance_weight"] < start:
        change["distance_weight"] = start
        actions.append(f"raise the distance weight to {start:g}")
    return Outcome(change, {"actions": " and ".join(actions)})


def without_effort(e: Evidence) -> Outcome:
    """Drop the effort term (and bring a weak distance weight back to the start)."""
    return _distance_back(e, {"effort_model": "zero"}, ["drop the effort term"])


def balance(e: Evidence, effort_steps: int) -> Outcome:
    """G5, effort against guidance: lower the effort weight (drop it below the minimum) and bring
    a weak distance weight back to the start; without effort, raise the distance weight."""
    p, reward = e.params, e.reward
    if not e.has_effort:
        raised = reward["distance_weight"] * p.distance_step
        return Outcome(
            {"distance_weight": raised}, {"actions": f"raise the distance weight to {raised:g}"}
        )
    lowered = reward["effort_weight"] / p.effort_step**effort_steps
    if lowered < p.effort_min:
        return without_effort(e)
    return _distance_back(
        e, {"effort_weight": lowered}, [f"lower the effort weight to {lowered:g}"]
    )


def _bonus(bonus: float, **evidence: float) -> Outcome:
    """Set the bonus weight."""
    return Outcome({"bonus_weight": bonus}, {"bonus": bonus}, evidence)


def _lower_bonus(e: Evidence) -> float:
    return e.reward["bonus_weight"] / e.params.bonus_step


def _instability(e: Evidence, change: dict[str, Any], effort: float) -> Outcome:
    return Outcome(change, {"shaky": ", ".join(e.shaky), "effort": effort}, dict(e.shaky))


def _back_off(e: Evidence) -> Outcome:
    """Below the better round's bonus weight, before a raise that made it worse."""
    before = e.before_raise
    assert before is not None  # the rule applies only then
    bonus = before.reward["bonus_weight"] / e.params.bonus_step
    seen = {f"{e.metric}_before_raise": before.metrics.get(e.metric, 0.0)}
    return Outcome(
        {"bonus_weight": bonus}, {"before": before.reward["bonus_weight"], "bonus": bonus}, seen
    )


def _start_bonus(e: Evidence) -> float:
    return e.params.bonus_one_shot if e.one_shot else e.params.bonus_per_step


START = Rule(
    "start",
    "first round",
    "exponential distance w={distance_start:g} + bonus, no effort; bonus {bonus_one_shot:g} when "
    "it ends a trial, {bonus_per_step:g} when it is earned every step",
    "G1: a distance term guides; G2: a bonus marks the goal state; G4: effort only when needed; "
    "G3: the bonus weight depends on whether it ends a trial",
    "distance (exponential, w=1) + task bonus, no effort (G1, G2, G4); bonus weight by bonus "
    "kind (G3)",
    lambda e: not e.history,
    lambda e: Outcome(start_config(e.task, e.params)),
)
"""The first decision, before any round (not in RULES: it needs no evidence)."""

RULES: tuple[Rule, ...] = (
    Rule(
        "G3a",
        "succeeded (as for rule 2), but the learning curve plateaued after {slow_fraction:.0%} of "
        "the budget; a bonus that ends a trial, above {bonus_one_shot:g} / {bonus_step:g}²",
        "bonus ÷ {bonus_step:g} (once: if that was trained, rule 2 stops)",
        "G3a: too large a bonus slows learning",
        "succeeded but converged slowly: lower the bonus weight to {bonus:g}",
        lambda e: (
            e.succeeded
            and e.slow
            and e.one_shot
            and e.reward["bonus_weight"] > e.params.bonus_one_shot / e.params.bonus_step**2
        ),
        lambda e: _bonus(_lower_bonus(e), steps_to_plateau=float(e.plateau or 0)),
        once=True,
    ),
    Rule(
        "stop",
        "main metric >= {success_target} without instability",
        "stop; report the best stable configuration",
        "the paper counts a task as solved at >= 90% success",
        "{metric} {value:.2f} >= {target} without instability",
        lambda e: e.succeeded,
        lambda e: Outcome(
            None, {"metric": e.metric, "value": e.value, "target": e.params.success_target}
        ),
    ),
    Rule(
        "G1",
        "no distance term",
        "add exponential distance w=1",
        "G1: without a distance term nothing guides the arm towards the target",
        "no guidance term: add exponential distance (w=1)",
        lambda e: e.reward["distance_weight"] == 0.0,
        lambda e: Outcome({"distance_kind": "exponential", "distance_weight": 1.0}),
    ),
    Rule(
        "G2",
        "no bonus",
        "add the start bonus ({bonus_one_shot:g} when it ends a trial, {bonus_per_step:g} "
        "when it is earned every step)",
        "G2: distance alone brings the arm near the target but does not complete the task",
        "no task bonus: add one (w={bonus:g})",
        lambda e: e.reward["bonus_weight"] == 0.0,
        lambda e: _bonus(_start_bonus(e)),
    ),
    Rule(
        "G4",
        "an effort term that no instability called for: no round so far was unstable (as for "
        "rule 8)",
        "drop the effort term (a distance weight below {distance_start:g} back to it)",
        "G4: try without effort models first; add one only if instabilities arise",
        "effort that no instability called for: {actions}",
        lambda e: e.has_effort and not e.ever_unstable,
        without_effort,
    ),
    Rule(
        "G5",
        "freezes: the fingertip moves < {frozen_movement:g} m/s on average",
        "effort ÷ {effort_step:g}² (dropped below {effort_min:g}), a distance weight below "
        "{distance_start:g} back to it; without effort: distance × {distance_step:g}",
        "G5: an effort term that outweighs the task terms keeps the arm from moving",
        "freezes: {actions}",
        lambda e: e.frozen,
        lambda e: balance(e, 2),
    ),
    Rule(
        "G5",
        "fails to approach: the closest approach stays > {approach_ratio:g} target sizes away",
        "effort ÷ {effort_step:g} (dropped below {effort_min:g}), a distance weight below "
        "{distance_start:g} back to it; without effort: distance × {distance_step:g}",
        "G5: balance effort against distance: reduce effort or increase the distance weight",
        "fails to approach the target: {actions}",
        lambda e: e.far,
        lambda e: balance(e, 1),
    ),
    Rule(
        "G4",
        "instability without effort: tremor (RMS fingertip jerk inside the target) > "
        "{tremor_limit:g} m/s³, or side contacts / wrong presses in > {contact_limit:.0%} of "
        "trials",
        "add DC effort w={effort_start:g}",
        "G4: effort only where needed: against trembling or pressing with the wrong body part",
        "instability ({shaky}): add DC effort (w={effort:g})",
        lambda e: bool(e.shaky) and not e.has_effort,
        lambda e: _instability(
            e,
            {"effort_model": "dc", "effort_weight": e.params.effort_start},
            e.params.effort_start,
        ),
    ),
    Rule(
        "G5",
        "instability (as for rule 8) with an effort term",
        "effort × {effort_step:g}",
        "G5: the effort term is too weak against the task terms to calm the movement",
        "instability ({shaky}): raise the effort weight to {effort:g}",
        lambda e: bool(e.shaky),
        lambda e: _instability(
            e,
            {"effort_weight": e.reward["effort_weight"] * e.params.effort_step},
            e.reward["effort_weight"] * e.params.effort_step,
        ),
    ),
    Rule(
        "G3a",
        "a bonus that ends a trial; the last round only raised it and did worse (by > "
        "{worse_margin:g})",
        "back off: the better round's bonus ÷ {bonus_step:g}",
        "G3a: too large a bonus slows learning",
        "raising the bonus weight made it worse (too large a bonus slows learning): lower it "
        "below the better round's {before:g} to {bonus:g}",
        lambda e: e.one_shot and e.before_raise is not None,
        _back_off,
    ),
    Rule(
        "G3a",
        "a bonus that ends a trial, no effort term; the target is reached in >= "
        "{reached_rate:.0%} of trials without completing them (with effort: the last rule)",
        "bonus × {bonus_step:g}",
        "G3a: a bonus that ends a trial must outweigh staying near the target",
        "reaches the target but does not complete the trial: raise the bonus weight to {bonus:g}",
        lambda e: (
            e.one_shot
            and not e.has_effort
            and e.diagnostic("reached_rate") >= e.params.reached_rate
        ),
        lambda e: _bonus(e.reward["bonus_weight"] * e.params.bonus_step),
    ),
    Rule(
        "G3b",
        "a bonus earned every step and above the start's {bonus_per_step:g}, main metric still "
        "low (at or below it: the next rule)",
        "bonus back to the start's {bonus_per_step:g} (keep it low)",
        "G3b: a bonus earned every step is kept small",
        "per-step bonus and inaccurate tracking: keep the bonus low ({bonus:g})",
        lambda e: not e.one_shot and e.reward["bonus_weight"] > e.params.bonus_per_step,
        lambda e: _bonus(e.params.bonus_per_step),
    ),
    Rule(
        "G5",
        "approaches without reaching (none of the above)",
        "as for 'fails to approach': effort ÷ {effort_step:g} first; without effort, "
        "distance × {distance_step:g}",
        "G5: near the target effort and distance compete: lower effort before raising guidance",
        "approaches without reaching: {actions}",
        lambda e: True,
        lambda e: balance(e, 1),
    ),
)
"""The rules in the order a decision tries them; the last one always applies."""

TABLE: tuple[Rule, ...] = (START, *RULES)
"""Every rule, numbered as the rule table of docs/cli.md and `sweeper explain` number them."""


def rule_of(decision: dict[str, Any]) -> Rule | None:
    """The rule that made a stored decision (None for one no rule makes, e.g. a budget stop)."""
    action = decision["action"]
    proposed = action.removesuffix(REPEATS)
    guideline = decision["guideline"] if proposed == action else None
    return next(
        (r for r in TABLE if guideline in (None, r.guideline) and r.made(proposed)),
        None,
    )


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def markdown_table(params: GuidelineParams | None = None) -> str:
    """The rule table of docs/cli.md, in the order a decision tries the rules."""
    p = params or GuidelineParams()
    rows = ["| # | guideline | when | change | why |", "| --- | --- | --- | --- | --- |"]
    for k, rule in enumerate(TABLE):
        when, does = rule.described(p)
        rows.append(
            f"| {k} | {rule.guideline} | {_cell(when)} | {_cell(does)} | {_cell(rule.why)} |"
        )
    return "\n".join(rows) + "\n"
