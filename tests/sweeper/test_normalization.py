import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO

from sweeper.expand import expand
from sweeper.normalization import CLIP, ObservationNormalizer, normalizers
from sweeper.spec import load_spec
from sweeper.trial import run_trial
from tests.conftest import write_spec


def test_running_statistics_are_those_of_all_observations_seen():
    normalizer = ObservationNormalizer(gym.spaces.Box(-np.inf, np.inf, (3,), np.float32))
    x = torch.tensor([[1.0, -2.0, 3.0]])
    assert torch.equal(normalizer(x), x)  # the identity before any update
    rng = np.random.default_rng(0)
    batches = [rng.normal([1, -5, 100], [0.1, 2, 30], (n, 3)) for n in (7, 300, 50)]
    for batch in batches:
        normalizer.update(batch.reshape(-1, 1, 3))  # any leading shape (steps, envs, dim)
    seen = np.concatenate(batches)
    np.testing.assert_allclose(normalizer.mean.numpy(), seen.mean(0), rtol=1e-5)
    np.testing.assert_allclose(normalizer.var.numpy(), seen.var(0), rtol=1e-4)
    assert normalizer.count.item() == len(seen)
    standardised = normalizer(torch.as_tensor(seen, dtype=torch.float32)).numpy()
    np.testing.assert_allclose(standardised.mean(0), 0, atol=1e-4)
    np.testing.assert_allclose(standardised.std(0), 1, atol=1e-3)
    far = torch.tensor([[1e6, 0.0, 0.0]])
    assert normalizer(far)[0, 0].item() == CLIP


def test_task_only_normalisation_passes_the_proprioception_unchanged():
    normalizer = ObservationNormalizer(gym.spaces.Box(-np.inf, np.inf, (5,), np.float32), last=2)
    rng = np.random.default_rng(0)
    seen = rng.normal([0.1, 0.0, -0.2, 5.0, -3.0], [0.01, 0.02, 0.03, 2.0, 0.5], (500, 5))
    normalizer.update(seen)
    out = normalizer(torch.as_tensor(seen, dtype=torch.float32)).numpy()
    np.testing.assert_array_equal(out[:, :3], seen[:, :3].astype(np.float32))
    np.testing.assert_allclose(out[:, 3:].mean(0), 0, atol=1e-4)
    np.testing.assert_allclose(out[:, 3:].std(0), 1, atol=1e-3)


def test_task_only_normalisation_of_an_env_without_a_task_part_is_refused_with_the_fix():
    from envs.errors import EnvConfigError
    from sweeper.trial import with_normalizer

    with pytest.raises(
        EnvConfigError, match="CartPole-v1' declares no observation.*true or false"
    ):
        with_normalizer({}, "task", "CartPole-v1")


@pytest.mark.slow
def test_a_trial_learns_the_statistics_and_its_saved_policy_keeps_them(tmp_path):
    spec = load_spec(write_spec(tmp_path, steps=2048, extra=""))
    # with the other training options of the reliability candidates: all in one training
    options = {
        "normalize_observations": True,
        "normalize_returns": True,
        "learning_rate_schedule": "linear",
    }
    train = spec.train.model_copy(update=options)
    spec = spec.model_copy(update={"train": train})
    (config, *_) = expand(spec)
    result = run_trial(spec, config.reward, 0, tmp_path / "trial")
    assert result.steps == 2048 and 0.0 <= result.metrics["success_rate"] <= 1.0
    model = PPO.load(tmp_path / "trial" / "final_model.zip", device="cpu")
    assert model.lr_schedule(1.0) == 3e-4 and model.lr_schedule(0.5) == 1.5e-4  # saved with it
    policy = model.policy
    (normalizer,) = normalizers(policy)  # one, shared by actor and critic
    # rollouts of 4 envs x 128 steps, each folded in once its update is done: all of them
    assert normalizer.count.item() == 2048
    assert normalizer.mean.abs().sum() > 0 and not torch.allclose(normalizer.var, torch.ones(1))


def test_a_model_declared_to_normalise_gets_the_normaliser_unless_the_sweep_says_no(
    tmp_path, monkeypatch
):
    import dataclasses

    from envs.model_declarations import MODELS
    from envs.rewards import RewardConfig
    from envs.vector import BatchedVecEnv
    from sweeper.trial import algorithm_kwargs, default_ppo, learn

    def extractor(spec):
        return algorithm_kwargs(spec).get("policy_kwargs", {}).get("features_extractor_class")

    spec = load_spec(write_spec(tmp_path))  # the compact arm, normalisation unset
    assert spec.model == "arm" and extractor(spec) is None
    declared = dataclasses.replace(MODELS["arm"], normalize_observations=True)
    monkeypatch.setitem(MODELS, "arm", declared)
    assert extractor(spec) is ObservationNormalizer
    from sweeper.cli.run import training_settings  # what `sweeper validate` shows

    assert training_settings(spec).endswith("; observations normalised")
    off = spec.model_copy(
        update={"train": spec.train.model_copy(update={"normalize_observations": False})}
    )
    assert extractor(off) is None
    task_only = spec.model_copy(
        update={"train": spec.train.model_copy(update={"normalize_observations": "task"})}
    )
    policy = algorithm_kwargs(task_only)["policy_kwargs"]
    assert policy["features_extractor_kwargs"] == {"last": 6}  # pointing: offset, radius, 2 times
    assert training_settings(task_only).endswith("; task observations normalised")
    # the benchmarks' path: the model's PPO with the normaliser, updated by `learn`
    venv = BatchedVecEnv("pointing", 2, model="arm", reward=RewardConfig(), seed=0)
    model = default_ppo("arm", venv, seed=0)
    learn(model, 1024)
    (normalizer,) = normalizers(model.policy)
    assert model.num_timesteps == 1024 and normalizer.count.item() == 1024
    task_only_model = dataclasses.replace(declared, normalize_observations="task")
    monkeypatch.setitem(MODELS, "arm", task_only_model)
    (normalizer,) = normalizers(default_ppo("arm", venv, seed=0).policy)
    assert normalizer.raw == venv.observation_space.shape[0] - 6  # the proprioception
