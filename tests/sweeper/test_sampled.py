"""Random and TPE search: the distributions a spec declares, what a trial trains, and proposals
that go on where they stopped when a study is resumed by a new process."""

from pathlib import Path

import optuna
import pytest

from sweeper.errors import SpecError
from sweeper.search import policy_for
from sweeper.search.sampled import IS_ZERO
from sweeper.spec import load_spec, parse_spec
from sweeper.study.records import record

optuna.logging.set_verbosity(optuna.logging.WARNING)
SPACE = {
    "bonus_weight": {"zero_or_loguniform": [0.1, 50]},
    "distance_kind": {"choice": ["absolute", "squared", "exponential"]},
    "distance_weight": {"zero_or_loguniform": [0.05, 2]},
    "effort_model": {"choice": ["zero", "dc", "ctc", "jac", "ejk"]},
    "effort_weight": {"loguniform": [0.01, 20]},
}


def policy(search="random", seed=0, **reward):
    spec = {"study": "x", "search": search, "budget": 8, "seeds": [seed]}
    return policy_for(parse_spec({**spec, "reward": reward or SPACE}))


def proposals(pol, study, n):
    """The rewards of `n` trials asked from `study` with `pol`'s distributions."""
    dists = pol.distributions()
    out = []
    for _ in range(n):
        params = dict(study.ask(fixed_distributions=dists).params)
        params.pop("seed")
        out.append(pol.reward_of(params))
    return out


@pytest.mark.parametrize("search", ["random", "tpe"])
def test_zero_or_loguniform_is_zero_half_the_time_else_in_its_log_range(search):
    pol = policy(search)
    dists = pol.distributions()
    assert dists["bonus_weight" + IS_ZERO].choices == (True, False)
    log = dists["bonus_weight"]
    assert log.log and (log.low, log.high) == (0.1, 50)
    rewards = proposals(pol, optuna.create_study(sampler=pol.sampler()), 200)
    bonus = [r["bonus_weight"] for r in rewards]
    assert 60 <= sum(b == 0.0 for b in bonus) <= 140
    assert all(b == 0.0 or 0.1 <= b <= 50 for b in bonus)
    assert all(not any(k.endswith(IS_ZERO) for k in r) for r in rewards)
    assert {r["effort_model"] for r in rewards} == {"zero", "dc", "ctc", "jac", "ejk"}


@pytest.mark.parametrize("search", ["random", "tpe"])
def test_a_resumed_study_goes_on_with_the_proposals_of_an_uninterrupted_one(search):
    whole = policy(search, seed=3)
    uninterrupted = proposals(whole, optuna.create_study(sampler=whole.sampler()), 6)
    study = optuna.create_study(sampler=policy(search, seed=3).sampler())
    first = proposals(policy(search, seed=3), study, 3)
    study.sampler = policy(search, seed=3).sampler()  # a new process: a fresh sampler
    rest = proposals(policy(search, seed=3), study, 3)
    assert first + rest == uninterrupted
    assert not any(r in first for r in rest)  # a sampler seeded once proposed `first` again
    other = policy(search, seed=4)
    assert proposals(other, optuna.create_study(sampler=other.sampler()), 6) != uninterrupted


def test_a_record_shows_the_reward_trained_not_the_unused_sampled_weight():
    params = {"bonus_weight": 3.2, "bonus_weight" + IS_ZERO: True, "seed": 0}
    trained = {"bonus_weight": 0.0, "distance_kind": "exponential", "distance_weight": 1.0}
    row = record(0, "COMPLETE", 1.0, params, {"reward": trained})
    assert row["params"] == trained
    assert record(1, "FAIL", None, params, {})["params"] == {
        "bonus_weight": 3.2,
        "bonus_weight" + IS_ZERO: True,
    }


@pytest.mark.parametrize(
    ("axis", "expected"),
    [
        (
            {"bonus_weight": {"zero_or_loguniform": [0, 50]}},
            "reward.bonus_weight: {zero_or_loguniform: [0, 50]}: it already includes 0",
        ),
        (
            {"bonus_weight": {"zero_or_loguniform": [50, 0.1]}},
            "has low > high; write {zero_or_loguniform: [0.1, 50]}",
        ),
        (
            {"effort_weight": {"loguniform": [0, 20]}},
            "use {zero_or_loguniform: [a, 20]} with a > 0 to include 0",
        ),
        (
            {"distance_kind": {"zero_or_loguniform": [0.1, 1]}},
            "reward.distance_kind: {zero_or_loguniform: [0.1, 1]} samples numbers",
        ),
        (
            {"bonus_weight": {"zero_or_log_uniform": [0.1, 50]}},
            "did you mean 'zero_or_loguniform'",
        ),
    ],
)
def test_a_bad_distribution_names_the_field_the_value_and_the_fix(axis, expected):
    with pytest.raises(SpecError) as err:
        parse_spec({"study": "x", "search": "random", "budget": 2, "reward": axis}, "s.yaml")
    assert expected in str(err.value) and str(err.value).startswith("s.yaml")


def test_grid_search_refuses_zero_or_loguniform():
    with pytest.raises(SpecError, match="search: random or tpe"):
        policy_for(
            parse_spec({"study": "x", "reward": {"bonus_weight": {"zero_or_loguniform": [1, 5]}}})
        )


def test_the_tuner_benchmarks_space_is_the_papers_whole_space():
    spec = load_spec(Path(__file__).parents[2] / "benchmarks" / "tuner_space.yaml")
    assert spec.reward.model_dump() == {
        k: {kind: tuple(v) if kind != "choice" else v for kind, v in axis.items()}
        for k, axis in SPACE.items()
    }
