import numpy as np
import pytest

import envs
from envs.rewards import RewardConfig
from envs.vector import BatchedVecEnv

TYPING_PRACTICE = {"keys_per_episode": 5, "stop_at_mistake": False, "rest_between_keys": 1.0}


@pytest.mark.parametrize(
    "task, kwargs",
    [
        ("pointing", {}),
        ("tracking", {}),
        ("choice_reaction", {}),
        ("typing", {}),
        ("typing", TYPING_PRACTICE),
        ("remote_control", {}),
    ],
)
def test_batched_matches_single_env_step_for_step(task, kwargs):
    """The VecEnv's `step` and the single env's `step_one` are separate code paths over the
    same task hooks: rewards, terms, observations and metrics agree exactly."""
    n, steps, seed = 3, 900, 11  # long enough for pointing/choice trials to end and reset
    cfg = RewardConfig(effort_model="ejk", effort_weight=0.3)
    vec = BatchedVecEnv(task, n, reward=cfg, seed=seed, **kwargs)
    singles = [envs.make(task, reward=cfg, **kwargs) for _ in range(n)]
    rng = np.random.default_rng(0)
    actions = rng.uniform(0, 0.5, (steps, n, vec.action_space.shape[0]))
    obs_v = vec.reset()
    obs_s = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_array_equal(obs_v, np.array(obs_s))
    dones = 0
    for t in range(steps):
        obs_v, rew_v, done_v, info_v = vec.step(actions[t])
        for i, env in enumerate(singles):
            obs, rew, term, trunc, info = env.step(actions[t, i])
            assert rew_v[i] == np.float32(rew)
            assert info_v[i]["reward_terms"] == info["reward_terms"]
            assert info_v[i]["reward_raw"] == info["reward_raw"]
            assert info_v[i]["reward_weights"] == info["reward_weights"]
            assert done_v[i] == (term or trunc)
            if term or trunc:
                dones += 1
                np.testing.assert_array_equal(info_v[i]["terminal_observation"], obs)
                assert info_v[i]["episode_metrics"] == info["episode_metrics"]
                assert info_v[i]["episode_diagnostics"] == info["episode_diagnostics"]
                obs, _ = env.reset()
            np.testing.assert_array_equal(obs_v[i], obs)
    assert dones >= n  # episodes ended and were reset on both sides
    if task == "tracking":
        assert dones == n * (steps // 200)
