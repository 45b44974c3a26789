import pytest

from envs.rewards import canonical_reward
from sweeper.errors import SpecError
from sweeper.expand import expand
from sweeper.spec import parse_spec


def spec(**reward):
    return parse_spec({"study": "x", "seeds": [0, 1], "reward": reward})


def test_grid_times_seeds():
    trials = expand(spec(bonus_weight=[0, 8, 50], distance_weight=[0.5, 1]))
    assert len(trials) == 3 * 2 * 2
    assert len({t.config_id for t in trials}) == 6


def test_same_rewards_collapse():
    # zero effort with any weight is one reward; distance weight 0 with any kind is one
    trials = expand(
        spec(
            effort_model=["zero", "dc"],
            effort_weight=[0, 1, 10],
            distance_weight=[0, 1],
            distance_kind=["absolute", "squared"],
        )
    )
    configs = {t.config_id for t in trials}
    # distance: w=0 (1) + w=1 x 2 kinds = 3; effort: zero (1) + dc x {1, 10} = 3 -> 9 configs
    assert len(configs) == 9
    assert len(trials) == 18


def test_exclude_leaves_out_the_configurations_it_matches():
    # the paper's component tables: bonus {0, 8} x distance {none, 3 kinds}, all but "neither"
    reward = {"bonus_weight": [0, 8], "distance_kind": ["absolute", "squared", "exponential"]}
    reward["distance_weight"] = [0, 1]
    base = {"study": "x", "seeds": [0, 1], "reward": reward}
    neither = {"bonus_weight": 0, "distance_weight": 0}
    assert len({t.config_id for t in expand(parse_spec(base))}) == 8
    trials = expand(parse_spec({**base, "exclude": [neither]}))
    assert len({t.config_id for t in trials}) == 7 and len(trials) == 14
    assert not [t for t in trials if t.reward["bonus_weight"] == t.reward["distance_weight"] == 0]
    # names match in any case, and an entry matches only configurations with all its fields
    squared = expand(parse_spec({**base, "exclude": [{"distance_kind": "SQUARED"}]}))
    assert len({t.config_id for t in squared}) == 6
    assert all(t.reward["distance_kind"] != "squared" for t in squared)


def test_config_id_is_stable_and_ignores_seed():
    a = expand(spec(bonus_weight=[8]))
    b = expand(spec(bonus_weight=[8.0]))
    assert [t.config_id for t in a] == [t.config_id for t in b]
    assert a[0].config_id == a[1].config_id and a[0].seed != a[1].seed


def test_canonical_reward():
    r = canonical_reward(
        {
            "bonus_weight": 1,
            "distance_kind": "squared",
            "distance_weight": 0,
            "effort_model": "dc",
            "effort_weight": 0,
        }
    )
    assert r == {
        "bonus_weight": 1.0,
        "distance_kind": "exponential",
        "distance_weight": 0.0,
        "effort_model": "zero",
        "effort_weight": 0.0,
    }


def test_a_distribution_has_no_grid():
    grid = parse_spec({"study": "x", "reward": {"bonus_weight": {"loguniform": [1, 50]}}})
    with pytest.raises(SpecError, match="reward.bonus_weight: a distribution needs search"):
        expand(grid)
