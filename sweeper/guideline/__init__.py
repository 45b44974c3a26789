"""The paper's reward-design guidelines G1-G5 as an automated search policy.

One decision per finished round of trainings: the tuner reads the round's metrics and behaviour
diagnostics (averaged over seeds), applies the first rule of the rule table (`RULES`) that the
evidence calls for, and proposes the next reward configuration, or stops. `decide` is a pure
function of the history, so the procedure is reproducible and resumable from the stored rounds.
"""

from sweeper.guideline.evidence import (
    Decision,
    Evidence,
    GuidelineParams,
    Round,
    best_round,
    bonus_ends_trial,
    bonus_raise_that_hurt,
    start_config,
    steps_to_plateau,
    unstable,
)
from sweeper.guideline.policy import decide, story
from sweeper.guideline.rules import RULES, START, TABLE, Outcome, Rule, markdown_table, rule_of

__all__ = [
    "RULES",
    "START",
    "TABLE",
    "Decision",
    "Evidence",
    "GuidelineParams",
    "Outcome",
    "Round",
    "Rule",
    "best_round",
    "bonus_ends_trial",
    "bonus_raise_that_hurt",
    "decide",
    "markdown_table",
    "rule_of",
    "start_config",
    "steps_to_plateau",
    "story",
    "unstable",
]
