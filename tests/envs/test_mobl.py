"""The fast MoBL-26 (`mobl26`) against myo-sim's settings (`mobl26_reference`)."""

import concurrent.futures
import multiprocessing
import warnings

import mujoco
import numpy as np
import pytest
import torch

import envs
from envs.evaluation import evaluate
from envs.model_declarations import declared_n_envs
from envs.models import load_model
from envs.rewards import RewardConfig
from envs.vector import BatchedVecEnv
from sweeper.trial import default_ppo, learn

pytestmark = pytest.mark.usefixtures("mobl26_available")


def compiled(name: str) -> mujoco.MjModel:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_model(name).spec.compile()


def fingertip_path(model: mujoco.MjModel, excitations: np.ndarray) -> np.ndarray:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    substeps = int(round(0.05 / model.opt.timestep))
    path = []
    for u in excitations:
        data.ctrl[:] = u
        mujoco.mj_step(model, data, nstep=substeps)
        path.append(data.site("IFtip_r").xpos.copy())
    return np.array(path)


def test_fast_model_has_the_options_it_claims():
    fast, reference = compiled("mobl26"), compiled("mobl26_reference")
    assert (fast.nq, fast.nv, fast.nu, fast.ntendon, fast.nwrap, fast.neq) == (
        reference.nq,
        reference.nv,
        reference.nu,
        reference.ntendon,
        reference.nwrap,
        reference.neq,
    )
    assert fast.nsite < reference.nsite / 5  # only the sites tendons pass, and the fingertip
    assert fast.nbody < reference.nbody / 2  # jointless bodies fused
    assert not fast.geom_contype.any() and not fast.geom_conaffinity.any()
    assert fast.npair == reference.npair > 0  # the arm-thorax contacts stay
    assert (fast.opt.iterations, reference.opt.iterations) == (5, 100)
    assert fast.opt.timestep == reference.opt.timestep
    for body in ("clavicle_r", "humerus_r", "radius_r"):  # the moving arm weighs the same
        np.testing.assert_allclose(fast.body(body).subtreemass, reference.body(body).subtreemass)


def test_fast_model_stays_as_close_to_the_converged_motion_as_the_reference():
    excitations = np.random.default_rng(3).random((20, 26))  # 1 s
    reference_model = compiled("mobl26_reference")
    fast = fingertip_path(compiled("mobl26"), excitations)
    reference = fingertip_path(reference_model, excitations)
    reference_model.opt.timestep = 0.25e-3
    converged = fingertip_path(reference_model, excitations)

    def rms(path):
        return float(np.sqrt(np.mean(np.sum((path - converged) ** 2, axis=1))))

    assert rms(reference) < 0.05  # the converged path is a path of the same arm
    assert rms(fast) <= 1.1 * rms(reference) + 1e-3


@pytest.mark.parametrize("task", ["pointing", "typing"])
def test_reference_model_runs_tasks(task):
    kwargs = {"hands": 2} if task == "typing" else {}
    env = envs.make(task, model="mobl26_reference", **kwargs)
    env.reset(seed=0)
    for _ in range(5):
        _, reward, *_ = env.step(env.action_space.sample())
    assert np.isfinite(reward)


# Results differ between CPUs, not only between seeds: MuJoCo's and torch's vectorised kernels
# round sums differently on different instruction sets (AVX-512 or AVX2, FMA or not), and PPO
# amplifies last-bit differences over thousands of updates, so one seed on another CPU is
# another sample of the seed distribution. Mean distance after/before, seeds 0-3, measured on an
# AMD EPYC VM under mobl26's defaults (32 envs x 128 steps, task-only normalisation): 0.76,
# 0.95, 0.24, 0.27 at 106k steps and 0.47, 0.24, 0.15, 0.11 at 213k (under the 16 x 256
# defaults before: 0.72, 0.85, 0.46, 0.39 and 0.31, 0.55, 0.32, 0.23; seed 0 passed 0.7 on the
# Intel Xeon VM); the bound leaves 0.33 over the worst of them at the end. So the test
# asks most seeds, not one, to improve: each trains until its first check (every 50k steps)
# that meets the bound, and the test ends once enough seeds have. (Whether seeds reach 90%
# success, ~1M steps each, is measured by benchmarks/learn_reliability.py.)
IMPROVE_SEEDS = (0, 1, 2)
IMPROVE_NEEDED = 2
IMPROVE_STEPS = 200_000
IMPROVE_CHECK_EVERY = 50_000
IMPROVE_BOUND = 0.8


def improves_pointing_on_mobl26(seed: int) -> tuple[bool, str]:
    """Whether PPO with mobl26's defaults brings the fingertip IMPROVE_BOUND closer to the
    targets within IMPROVE_STEPS, and what it measured."""
    torch.set_num_threads(1)
    reward = RewardConfig(bonus_weight=8, distance_weight=1)
    venv = BatchedVecEnv(
        "pointing", declared_n_envs("mobl26"), model="mobl26", reward=reward, seed=seed
    )
    model = default_ppo("mobl26", venv, seed)

    def mean_distance():
        env = envs.make("pointing", model="mobl26", reward=reward)
        return evaluate(model, env, episodes=2, seed=12345)["metrics"]["mean_distance"]

    before = mean_distance()
    for _ in range(IMPROVE_STEPS // IMPROVE_CHECK_EVERY):
        learn(model, IMPROVE_CHECK_EVERY)
        after = mean_distance()
        if after < IMPROVE_BOUND * before:
            break
    measured = f"seed {seed}: {before:.3f} m -> {after:.3f} m in {model.num_timesteps} steps"
    return after < IMPROVE_BOUND * before, measured


@pytest.mark.slow
def test_ppo_improves_pointing_on_mobl26_in_most_seeds():
    # two seeds at once on the machine's two cores, the third only when one of them fails
    context = multiprocessing.get_context("spawn")  # a fresh interpreter: no forked torch state
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=context) as pool:
        first = list(pool.map(improves_pointing_on_mobl26, IMPROVE_SEEDS[:IMPROVE_NEEDED]))
        results = first
        if sum(ok for ok, _ in first) < IMPROVE_NEEDED:
            results = first + [
                pool.submit(improves_pointing_on_mobl26, IMPROVE_SEEDS[-1]).result()
            ]
    passed = sum(ok for ok, _ in results)
    assert passed >= IMPROVE_NEEDED, "mean distance to targets: " + "; ".join(
        m for _, m in results
    )
