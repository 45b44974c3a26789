"""The effort calibration procedure (envs/calibration.py)."""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import envs
from envs.calibration import (
    COEFFICIENTS,
    PAPER_BREAK_WEIGHT,
    break_weight,
    calibrate,
    next_weight,
    speculate,
)
from envs.models import ARM_EFFORT
from envs.rewards import AUTHORS_EFFORT

RESULTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results"


def search(works_below: float, start: float) -> dict[float, float]:
    """The weights next_weight trains for a model that succeeds below `works_below`."""
    success: dict[float, float] = {}
    while (weight := next_weight(success, start)) is not None:
        success[weight] = 1.0 if weight < works_below else 0.0
    return success


@pytest.mark.parametrize("works_below", [0.3, 3.0, 50.0])
def test_the_search_brackets_the_break_within_a_factor_two(works_below):
    success = search(works_below, start=3.0)
    worked = max(w for w, s in success.items() if s >= 0.5)
    failed = min(w for w, s in success.items() if s < 0.5)
    assert worked < works_below <= failed <= 2 * worked * 1.01
    assert break_weight(success) == pytest.approx(math.sqrt(worked * failed))
    assert len(success) <= 6


def test_a_failure_below_a_success_counts_first():
    # noisy trainings: 4 fails, 8 works; the break lies below the first failure
    assert break_weight({1.0: 1.0, 2.0: 0.9, 4.0: 0.0, 8.0: 0.6}) == pytest.approx(math.sqrt(8))


def test_no_break_without_both_sides():
    with pytest.raises(ValueError, match="train more weights"):
        break_weight({1.0: 1.0, 2.0: 1.0})
    with pytest.raises(ValueError, match="no break found"):
        search(works_below=1e-6, start=1.0)


def test_calibration_moves_the_break_weight_to_the_paper_s():
    measured = {"dc": 4.0, "ctc": PAPER_BREAK_WEIGHT["ctc"] / 10}
    calibrated = calibrate(AUTHORS_EFFORT, measured)
    assert calibrated.dc_u == pytest.approx(AUTHORS_EFFORT.dc_u * 4.0 / PAPER_BREAK_WEIGHT["dc"])
    for name in COEFFICIENTS["ctc"]:  # every c_i of the model, by one factor
        assert getattr(calibrated, name) == pytest.approx(getattr(AUTHORS_EFFORT, name) / 10)
    assert calibrated.jac_qacc == AUTHORS_EFFORT.jac_qacc  # not measured: unchanged


@pytest.mark.parametrize("effort", ["dc", "jac", "ctc", "ejk"])
def test_scaling_the_coefficients_equals_scaling_the_weight(effort):
    """The premise of the procedure: the effort term is weight x coefficients, so k c at w / k
    rewards exactly as c at w."""
    k = 4.0
    scaled = calibrate(ARM_EFFORT, {effort: k * PAPER_BREAK_WEIGHT[effort]})
    rewards = []
    for coefficients, weight in ((ARM_EFFORT, 2.0), (scaled, 2.0 / k)):
        arm = envs.models.BUILTIN["arm"]()
        arm.effort = coefficients
        env = envs.make(
            "pointing", model=arm, reward={"effort_model": effort, "effort_weight": weight}
        )
        env.reset(seed=3)
        rng = np.random.default_rng(0)
        rewards.append(
            [env.step(rng.uniform(0, 1, 10))[4]["reward_terms"]["effort"] for _ in range(20)]
        )
    assert np.allclose(rewards[0], rewards[1], rtol=1e-9)
    assert np.abs(rewards[0]).max() > 0


def test_envs_apply_their_model_s_coefficients():
    env = envs.make("pointing", reward={"effort_model": "dc", "effort_weight": 1.0})
    assert env.unwrapped.sim.effort.coefficients == ARM_EFFORT
    assert dataclasses.asdict(ARM_EFFORT).keys() == dataclasses.asdict(AUTHORS_EFFORT).keys()


@pytest.mark.parametrize("model", ["arm", "mobl26", "mobl26_reference"])
def test_built_in_models_carry_their_committed_calibration(model, request):
    """The c_i in the code are those a committed calibration run derived from the coefficients
    before them (calibrate_effort.py writes them; a re-calibration that is not copied into the
    model fails here; a check, which starts from the c_i in the code, derives none)."""
    if model != "arm":
        request.getfixturevalue("mobl26_available")
    calibrated = model.removesuffix("_reference")
    lines = (RESULTS / "calibrate_effort.json").read_text().splitlines()
    in_code = envs.models.BUILTIN[model]().effort.to_dict()
    derived = [
        d["coefficients"]
        for d in map(json.loads, lines)
        if d["model"] == calibrated and d["coefficients_used"] != in_code
    ]
    assert in_code in derived


def test_a_free_worker_trains_the_weight_after_one_in_flight():
    failing = {0.9: 0.0, 0.45: 0.0}
    assert next_weight(speculate(failing, [0.225]), 0.9) == pytest.approx(0.1125)
    assert next_weight(speculate({1.0: 1.0}, [2.0]), 1.0) == 4.0
    assert speculate(failing, []) == failing  # nothing in flight: the search as it is
    assert speculate({1.0: 1.0, 4.0: 0.0}, [2.0]) is None  # bisecting: wait
    assert speculate({}, [3.0]) is None  # no trend yet


def test_speculation_finds_the_same_break_in_fewer_rounds():
    """Two workers, results arriving a round at a time: the bracket of the one-worker search."""

    def rounds(workers: int, works_below: float = 0.1, start: float = 1.0):
        success: dict[float, float] = {}
        n = 0
        while True:
            batch: list[float] = []
            while len(batch) < workers and (assumed := speculate(success, batch)) is not None:
                weight = next_weight(assumed, start)
                if weight is None or weight in batch:
                    break
                batch.append(weight)
            if not batch:
                return n, break_weight(success)
            success.update({w: 1.0 if w < works_below else 0.0 for w in batch})
            n += 1

    one, two = rounds(1), rounds(2)
    assert two[1] == pytest.approx(one[1])
    assert two[0] < one[0]
