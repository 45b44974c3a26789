"""Each guideline rule fires on a synthetic history that calls for it, and not otherwise."""

import pytest

from sweeper.guideline import GuidelineParams, Round, decide, start_config, story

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


def test_g3b_keeps_per_step_bonus_low():
    r = Round(
        reward=start_config("tracking", P),
        metrics={"time_inside": 0.3},
        diagnostics=GOOD,
        curve=[(1, 0.3)],
        total_timesteps=10,
    )
    d = decide("tracking", "time_inside", [r], P, [r.reward])
    assert d.guideline == "G3b" and d.reward["bonus_weight"] < P.bonus_per_step


def test_g4_adds_dc_effort_on_tremor_and_on_wrong_body_part():
    d = next_([round_(reward(), 0.5, tremor=P.tremor_limit * 2)])
    assert d.guideline == "G4" and d.reward["effort_model"] == "dc"
    assert d.reward["effort_weight"] == P.effort_start and "tremor" in d.evidence
    d = next_([round_(reward(), 0.95, side_contacts=0.8)], task="choice_reaction")
    assert d.guideline == "G4"  # success alone does not stop an unstable policy


@pytest.mark.parametrize("diag, steps", [({"closest_approach": 4.0}, 1), ({"movement": 0.001}, 2)])
def test_g5_lowers_effort_when_not_approaching_or_frozen(diag, steps):
    d = next_([round_(reward(effort_model="jac", effort_weight=20.0), 0.0, **diag)])
    assert d.guideline == "G5" and d.reward["effort_weight"] == 20.0 / P.effort_step**steps
    assert d.reward["distance_weight"] == 1.0  # unchanged at the start value
    # a weak distance term is raised back to the start value in the same step
    d = next_(
        [round_(reward(effort_model="jac", effort_weight=20.0, distance_weight=0.1), 0.0, **diag)]
    )
    assert d.reward["effort_weight"] == 20.0 / P.effort_step**steps
    assert d.reward["distance_weight"] == P.distance_start
    assert "raise the distance weight to 1" in d.action
    # an effort weight that would fall below the minimum is dropped
    d = next_([round_(reward(effort_model="jac", effort_weight=0.2), 0.0, **diag)])
    assert d.reward["effort_model"] == "zero" and "drop the effort term" in d.action
    # without effort, G5 raises the distance weight instead
    d = next_([round_(reward(), 0.0, **diag)])
    assert d.guideline == "G5" and d.reward["distance_weight"] == 2.0


def test_g5_lowers_effort_before_raising_distance_when_approaching_without_reaching():
    near = {"closest_approach": 0.5, "reached_rate": 0.1}
    d = next_([round_(reward(effort_model="jac", effort_weight=4.0), 0.0, **near)])
    assert d.guideline == "G5" and d.reward["effort_weight"] == 4.0 / P.effort_step
    assert d.reward["distance_weight"] == 1.0 and "approaches without reaching" in d.action
    d = next_([round_(reward(), 0.0, **near)])  # no effort to lower: more guidance
    assert d.guideline == "G5" and d.reward["distance_weight"] == 2.0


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
