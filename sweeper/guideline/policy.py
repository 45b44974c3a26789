"""The procedure: one decision from the rule table per finished round, and its trace as text."""

from __future__ import annotations

from typing import Any

from envs.rewards import canonical_reward
from sweeper.guideline.evidence import Decision, Evidence, GuidelineParams, Round, best_round
from sweeper.guideline.rules import REPEATS, RULES, START, TABLE, rule_of


def decide(
    task: str,
    metric: str,
    history: list[Round],
    params: GuidelineParams,
    tried: list[dict[str, Any]],
) -> Decision:
    """The next decision after the last round of `history` (the first when it is empty): the
    first rule of RULES that applies; a proposal already in `tried` stops the procedure."""
    e = Evidence(task, metric, history, params)
    if not history:
        return Decision(0, START.guideline, START.action(START.act(e)), reward=START.act(e).change)
    n, shown = len(history), e.shown()
    for rule in RULES:
        if not rule.applies(e):
            continue
        outcome = rule.act(e)
        shown.update(outcome.evidence)
        action = rule.action(outcome)
        if outcome.change is None:
            return Decision(n, "stop", action, shown, best=best_round(history, metric, params))
        proposal = canonical_reward({**e.reward, **outcome.change})
        if proposal not in tried:
            return Decision(n, rule.guideline, action, shown, reward=proposal)
        if not rule.once:
            best = best_round(history, metric, params)
            return Decision(n, "stop", action + REPEATS, shown, best=best)
    raise AssertionError("the last rule always applies")


def story(
    decisions: list[dict[str, Any]], metric: str, params: GuidelineParams | None = None
) -> str:
    """The decision trace as text for `sweeper explain`: each decision with its evidence, the
    rule that made it (numbered as in the rule table of docs/cli.md) and what it trains next."""
    lines = []
    for d in decisions:
        seen = ", ".join(f"{k} {v:.3g}" for k, v in d["evidence"].items())
        head = f"round {d['round']}: [{d['guideline']}] {d['action']}"
        lines.append(head + (f"\n    because {seen}" if seen else ""))
        rule = rule_of(d)
        if rule is not None:
            when, does = rule.described(params or GuidelineParams())
            lines.append(f"    rule {TABLE.index(rule)}: {when} => {does}")
            lines.append(f"    why: {rule.why}")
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
