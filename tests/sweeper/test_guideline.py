"""Each guideline rule fires on a synthetic history that calls for it, and not otherwise."""

from dataclasses import replace
from pathlib import Path

import pytest

from sweeper.guideline import (
    TABLE,
    GuidelineParams,
    Round,
    decide,
    markdown_table,
    rule_of,
    start_config,
    story,
)
from sweeper.guideline.evidence import Decision

P = GuidelineParams()
GOOD = {"tremor": 10.0, "movement": 0.3, "closest_approach": 0.0, "reached_rate": 1.0}


def reward(**change):
    base = start_config("pointing", P)
    return {**base, **change}


def round_(rew, success, curve=None, **diag):
    return Round(
        reward=rew,
        metrics={"success_rate": success},
        diagnostics={**GOOD, **diag},
        curve=curve or [(100_000, success * 0.5), (200_000, success)],
        total_timesteps=1_000_000,
    )


def after_tremor(*rounds):
    """`rounds` after a round without effort that trembled (what called for an effort term);
    its squared distance keeps a later proposal without effort from repeating it."""
    return [round_(reward(distance_kind="squared"), 0.5, tremor=P.tremor_limit * 2), *rounds]


def next_(history, task="pointing"):
    return decide(task, "success_rate", history, P, [r.reward for r in history])


def test_start_follows_g1_g2_g3_g4():
    one_shot = next_([])
    assert one_shot.guideline == "start"
    assert one_shot.reward == reward()
    assert one_shot.reward["bonus_weight"] == P.bonus_one_shot
    assert one_shot.reward["distance_kind"] == "exponential"
    assert one_shot.reward["effort_model"] == "zero"
    per_step = decide("tracking", "time_inside", [], P, [])
    assert per_step.reward["bonus_weight"] == P.bonus_per_step


def test_stops_on_success_without_instability():
    d = next_([round_(reward(), 0.95)])
    assert d.guideline == "stop" and d.best["reward"] == reward()


def test_g1_adds_distance_only_when_missing():
    d = next_([round_(reward(distance_weight=0.0), 0.1, closest_approach=5.0)])
    assert d.guideline == "G1" and d.reward["distance_weight"] == 1.0
    assert next_([round_(reward(), 0.1, closest_approach=5.0)]).guideline != "G1"


def test_g2_adds_bonus_only_when_missing():
    d = next_([round_(reward(bonus_weight=0.0), 0.1)])
    assert d.guideline == "G2" and d.reward["bonus_weight"] == P.bonus_one_shot
    assert next_([round_(reward(), 0.1, reached_rate=0.9)]).guideline != "G2"


def test_g3a_raises_bonus_when_reaching_without_completing():
    d = next_([round_(reward(), 0.3, reached_rate=0.8)])
    assert d.guideline == "G3a" and d.reward["bonus_weight"] == 8.0 * P.bonus_step
    # not when the target is not even reached
    assert next_([round_(reward(), 0.3, reached_rate=0.1)]).guideline != "G3a"


def test_g3a_lowers_bonus_after_slow_convergence():
    slow = [(100_000 * i, 0.1 * i) for i in range(1, 11)]
    d = next_([round_(reward(bonus_weight=32.0), 1.0, curve=slow)])
    assert d.guideline == "G3a" and d.reward["bonus_weight"] == 32.0 / P.bonus_step
    fast = [(100_000, 0.95), (1_000_000, 1.0)]
    assert next_([round_(reward(bonus_weight=32.0), 1.0, curve=fast)]).guideline == "stop"


def test_g3a_backs_off_when_raising_the_bonus_made_it_worse():
    first = round_(reward(), 0.84, reached_rate=0.9)
    worse = round_(reward(bonus_weight=32.0), 0.6, reached_rate=0.9)
    d = next_([first, worse])
    assert d.guideline == "G3a" and d.reward["bonus_weight"] == 8.0 / P.bonus_step
    assert d.evidence["success_rate_before_raise"] == 0.84
    # a raise that helped (or held) keeps raising; a change besides the bonus is no evidence
    better = round_(reward(bonus_weight=32.0), 0.87, reached_rate=0.9)
    assert next_([first, better]).reward["bonus_weight"] == 32.0 * P.bonus_step
    other = round_(reward(bonus_weight=32.0, distance_weight=2.0), 0.6, reached_rate=0.9)
    assert next_([first, other]).reward["bonus_weight"] == 32.0 * P.bonus_step


def tracking_round(time_inside, **change):
    return Round(
        reward={**start_config("tracking", P), **change},
        metrics={"time_inside": time_inside},
        diagnostics=GOOD,
        curve=[(1, time_inside)],
        total_timesteps=10,
    )


def test_g3b_lowers_a_per_step_bonus_above_the_start_s_to_the_start_s():
    # the tuner benchmark's remote-control trace from bonus 8: G3b's ÷4 gave 2 (success 0.7,
    # as at 8) and only the next round's 0.5 succeeded; from 50 it would take four rounds
    for bonus in (8.0, 50.0, 0.6):
        r = tracking_round(0.3, bonus_weight=bonus)
        d = decide("tracking", "time_inside", [r], P, [r.reward])
        assert d.guideline == "G3b" and d.reward["bonus_weight"] == P.bonus_per_step


def test_at_the_start_s_per_step_bonus_an_effort_term_is_lowered_not_the_bonus():
    # the tuner benchmark's tracking trace from JAC x 10: G3b lowered the bonus 0.5 -> 0.125
    # -> ... -> 0.0005 over five rounds while the effort kept time inside at 0.01-0.10
    shaky = replace(tracking_round(0.3), diagnostics={**GOOD, "tremor": P.tremor_limit * 2})
    r = tracking_round(0.09, effort_model="jac", effort_weight=10.0)
    d = decide("tracking", "time_inside", [shaky, r], P, [shaky.reward, r.reward])
    assert d.guideline == "G5" and rule_of(d.to_dict()) is TABLE[13]
    assert d.reward["bonus_weight"] == P.bonus_per_step
    assert d.reward["effort_weight"] == 10.0 / P.effort_step
    weak = tracking_round(0.005, distance_weight=0.1, effort_model="jac", effort_weight=1.0)
    d = decide("tracking", "time_inside", [shaky, weak], P, [shaky.reward, weak.reward])
    assert d.reward["distance_weight"] == P.distance_start and d.reward["effort_weight"] == 0.2


def test_g4_drops_an_effort_term_that_no_instability_called_for():
    # the tuner benchmark's remote-control trace from JAC x 10: four rounds of G5 lowered the
    # effort 10 -> 2 -> 0.4 -> 0.08 with success 0 each, and only dropping it succeeded
    for start in ({"effort_weight": 10.0}, {"effort_weight": 1.0, "distance_weight": 0.1}):
        r = tracking_round(0.09, effort_model="jac", **start)
        d = decide("tracking", "time_inside", [r], P, [r.reward])
        assert d.guideline == "G4" and rule_of(d.to_dict()) is TABLE[5]
        assert d.reward["effort_model"] == "zero" and "drop the effort term" in d.action
        assert d.reward["bonus_weight"] == P.bonus_per_step
        assert d.reward["distance_weight"] == P.distance_start
    frozen = round_(reward(effort_model="jac", effort_weight=20.0), 0.0, movement=0.001)
    assert next_([frozen]).guideline == "G4"  # before G5's "freezes"
    assert next_(after_tremor(frozen)).guideline == "G5"  # effort was called for: lower it
    shaky = round_(reward(effort_model="dc", effort_weight=1.0), 0.4, tremor=5000.0)
    assert next_([shaky]).guideline == "G5"  # unstable now: raise the effort, as before


def test_g4_adds_dc_effort_on_tremor_and_on_wrong_body_part():
    d = next_([round_(reward(), 0.5, tremor=P.tremor_limit * 2)])
    assert d.guideline == "G4" and d.reward["effort_model"] == "dc"
    assert d.reward["effort_weight"] == P.effort_start and "tremor" in d.evidence
    d = next_([round_(reward(), 0.95, side_contacts=0.8)], task="choice_reaction")
    assert d.guideline == "G4"  # success alone does not stop an unstable policy


@pytest.mark.parametrize("diag, steps", [({"closest_approach": 4.0}, 1), ({"movement": 0.001}, 2)])
def test_g5_lowers_effort_when_not_approaching_or_frozen(diag, steps):
    d = next_(after_tremor(round_(reward(effort_model="jac", effort_weight=20.0), 0.0, **diag)))
    assert d.guideline == "G5" and d.reward["effort_weight"] == 20.0 / P.effort_step**steps
    assert d.reward["distance_weight"] == 1.0  # unchanged at the start value
    # a weak distance term is raised back to the start value in the same step
    weak = reward(effort_model="jac", effort_weight=20.0, distance_weight=0.1)
    d = next_(after_tremor(round_(weak, 0.0, **diag)))
    assert d.reward["effort_weight"] == 20.0 / P.effort_step**steps
    assert d.reward["distance_weight"] == P.distance_start
    assert "raise the distance weight to 1" in d.action
    # an effort weight that would fall below the minimum is dropped
    d = next_(after_tremor(round_(reward(effort_model="jac", effort_weight=0.2), 0.0, **diag)))
    assert d.guideline == "G5"
    assert d.reward["effort_model"] == "zero" and "drop the effort term" in d.action
    # without effort, G5 raises the distance weight instead
    d = next_([round_(reward(), 0.0, **diag)])
    assert d.guideline == "G5" and d.reward["distance_weight"] == 2.0


def test_g5_lowers_effort_before_raising_distance_when_approaching_without_reaching():
    near = {"closest_approach": 0.5, "reached_rate": 0.1}
    d = next_(after_tremor(round_(reward(effort_model="jac", effort_weight=4.0), 0.0, **near)))
    assert d.guideline == "G5" and d.reward["effort_weight"] == 4.0 / P.effort_step
    assert d.reward["distance_weight"] == 1.0 and "approaches without reaching" in d.action
    d = next_([round_(reward(), 0.0, **near)])  # no effort to lower: more guidance
    assert d.guideline == "G5" and d.reward["distance_weight"] == 2.0


def test_with_effort_reaching_without_completing_lowers_effort_before_raising_the_bonus():
    # the tuner benchmark's trace (pointing, JAC 2 after JAC 10 froze): reached the targets
    # without completing at 0.76; raising the bonus gave 0.82, then 0.50, and the run stopped
    jac = reward(effort_model="jac", effort_weight=2.0)
    d = next_(after_tremor(round_(jac, 0.76, reached_rate=0.9)))
    assert d.guideline == "G5" and d.reward["effort_weight"] == 2.0 / P.effort_step
    assert d.reward["bonus_weight"] == 8.0
    d = next_([round_(reward(), 0.76, reached_rate=0.9)])  # without effort: the bonus
    assert d.guideline == "G3a" and d.reward["bonus_weight"] == 8.0 * P.bonus_step


def test_g5_raises_effort_on_instability_with_effort():
    d = next_(
        [round_(reward(effort_model="dc", effort_weight=1.0), 0.4, tremor=P.tremor_limit * 3)]
    )
    assert d.guideline == "G5" and d.reward["effort_weight"] == P.effort_step


def test_never_repeats_a_trained_config():
    first = round_(reward(), 0.3, reached_rate=0.8)
    again = round_(reward(bonus_weight=32.0), 0.3, reached_rate=0.1, closest_approach=0.0)
    history = [first, again]
    d = decide(
        "pointing",
        "success_rate",
        history,
        P,
        [reward(), reward(bonus_weight=32.0), reward(bonus_weight=32.0, distance_weight=2.0)],
    )
    assert d.guideline == "stop" and "repeat" in d.action


def test_story_reads_as_a_trace():
    d0 = next_([]).to_dict()
    d1 = next_([round_(reward(), 0.95)]).to_dict()
    text = story([d0, d1], "success_rate")
    assert "round 0: [start]" in text and "round 1: [stop]" in text and "success_rate 0.95" in text


ROOT = Path(__file__).resolve().parents[2]
JAC = {"effort_model": "jac", "effort_weight": 20.0}
SLOW = [(100_000 * i, 0.1 * i) for i in range(1, 11)]
FIRES = {  # a history that calls for each rule of the table, by its number
    0: lambda: [],
    1: lambda: [round_(reward(bonus_weight=32.0), 1.0, curve=SLOW)],
    2: lambda: [round_(reward(), 0.95)],
    3: lambda: [round_(reward(distance_weight=0.0), 0.1)],
    4: lambda: [round_(reward(bonus_weight=0.0), 0.1)],
    5: lambda: [round_(reward(**JAC), 0.0, closest_approach=4.0)],
    6: lambda: after_tremor(round_(reward(**JAC), 0.0, movement=0.001)),
    7: lambda: after_tremor(round_(reward(**JAC), 0.0, closest_approach=4.0)),
    8: lambda: [round_(reward(), 0.5, tremor=P.tremor_limit * 2)],
    9: lambda: [round_(reward(effort_model="dc", effort_weight=1.0), 0.4, tremor=5000.0)],
    10: lambda: [
        round_(reward(), 0.84, reached_rate=0.9),
        round_(reward(bonus_weight=32.0), 0.6, reached_rate=0.9),
    ],
    11: lambda: [round_(reward(), 0.3, reached_rate=0.8)],
    12: lambda: [round_({**start_config("tracking", P), "bonus_weight": 8.0}, 0.3)],
    13: lambda: after_tremor(round_(reward(**JAC), 0.0, closest_approach=0.5, reached_rate=0.1)),
}


def test_readme_rule_table_is_the_rule_table():
    readme = (ROOT / "docs" / "cli.md").read_text()
    table = readme[readme.index("<!-- rule table:") :].split("\n", 1)[1]
    assert table.split("<!-- end of rule table -->")[0] == markdown_table(), (
        "docs/cli.md's rule table differs from sweeper/guideline/rules.py: paste "
        "`python -c 'from sweeper.guideline import markdown_table as t; print(t())'`"
    )


@pytest.mark.parametrize("number", range(len(TABLE)))
def test_each_rule_makes_the_decision_its_history_calls_for_and_explain_finds_it(number):
    assert set(FIRES) == set(range(len(TABLE)))  # every rule has its history
    history = FIRES[number]()
    task = "tracking" if number == 12 else "pointing"
    d = next_(history, task=task).to_dict()
    rule = TABLE[number]
    assert d["guideline"] == rule.guideline and rule_of(d) is rule
    assert f"rule {number}: {rule.described(P)[0]} => " in story([d], "success_rate")


def test_a_repeated_proposal_stops_and_is_explained_by_the_rule_that_proposed_it():
    history = FIRES[11]()
    d = decide("pointing", "success_rate", history, P, [reward(), reward(bonus_weight=32.0)])
    assert d.guideline == "stop" and d.action.endswith(
        "would repeat a configuration already trained"
    )
    assert rule_of(d.to_dict()) is TABLE[11]


def test_a_once_rule_whose_proposal_was_trained_passes_on_to_the_next():
    history = FIRES[1]()
    d = decide("pointing", "success_rate", history, P, [reward(bonus_weight=32.0), reward()])
    assert rule_of(d.to_dict()) is TABLE[2] and d.guideline == "stop"
    assert d.evidence["steps_to_plateau"] == 1_000_000  # what the passed-on rule saw is kept


def test_a_decision_no_rule_makes_has_no_rule_line_and_params_shape_the_rule_text():
    budget = Decision(3, "stop", "budget of 4 trainings spent").to_dict()
    assert rule_of(budget) is None and "rule" not in story([budget], "success_rate")
    d = next_(FIRES[11]()).to_dict()
    own = story([d], "success_rate", GuidelineParams(reached_rate=0.7))
    assert "reached in >= 70% of trials" in own and "50%" in story([d], "success_rate")
