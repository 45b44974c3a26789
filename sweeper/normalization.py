"""Observation normalisation kept inside the policy (`train.normalize_observations`: all of
the observation, or only the task's part), and return normalisation of the training env
(`train.normalize_returns`).

`ObservationNormalizer`, the policy's features extractor, standardises each observation by the
running mean and variance of the observations the policy was trained on. They are buffers of
the policy, so they are saved and loaded with it (checkpoints, the final model, evaluations,
videos) and no wrapper has to travel with a model. `NormalizerUpdate`, a training callback,
changes them only between rollouts: it keeps a rollout's observations when the rollout ends and
folds them in when the next one starts (or the training ends), so that PPO's update of a
rollout uses the normalisation its actions were sampled under.

Return normalisation divides each training reward by the running standard deviation of the
discounted return (SB3's `VecNormalize`, rewards only). It changes what the policy learns from,
not what it sees, so nothing has to be saved with the model (a resumed trial starts the
statistics again); evaluations use the task's own metrics.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

CLIP = 10.0  # standardised values beyond +-CLIP are clipped
EPS = 1e-8


class ObservationNormalizer(BaseFeaturesExtractor):
    """(observation - mean) / std per dimension, clipped to +-CLIP; the identity until the
    first update. With `last` set, only the last `last` dimensions (the task's observation,
    which follows the arm's proprioception) are standardised and the others pass unchanged."""

    def __init__(self, observation_space: gym.spaces.Box, last: int | None = None) -> None:
        super().__init__(observation_space, features_dim=int(np.prod(observation_space.shape)))
        self.register_buffer("mean", torch.zeros(self.features_dim))
        self.register_buffer("var", torch.ones(self.features_dim))
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.raw = self.features_dim - last if last is not None else 0  # dims passed unchanged

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        flat = observations.flatten(1)
        standardised = torch.clamp((flat - self.mean) / torch.sqrt(self.var + EPS), -CLIP, CLIP)
        if self.raw:
            return torch.cat([flat[:, : self.raw], standardised[:, self.raw :]], dim=1)
        return standardised

    @torch.no_grad()
    def update(self, observations: np.ndarray) -> None:
        """Fold a batch of observations (any leading shape) into the running statistics."""
        batch = torch.as_tensor(observations, dtype=torch.float64).reshape(-1, self.features_dim)
        n = batch.shape[0]
        old_mean, old_var, count = self.mean.double(), self.var.double(), self.count
        total = count + n
        delta = batch.mean(0) - old_mean
        squares = old_var * count + batch.var(0, unbiased=False) * n
        squares += delta**2 * count * n / total
        self.mean.copy_(old_mean + delta * n / total)
        self.var.copy_(squares / total)
        self.count.copy_(total)


def normalizers(policy: torch.nn.Module) -> list[ObservationNormalizer]:
    """The policy's normalisers (one when actor and critic share their features extractor)."""
    return [m for m in policy.modules() if isinstance(m, ObservationNormalizer)]


class NormalizerUpdate(BaseCallback):
    """Updates the policy's normalisers from each rollout, before the next one is collected."""

    def _on_training_start(self) -> None:
        self.pending: np.ndarray | None = None

    def _fold_pending(self) -> None:
        if self.pending is not None:
            for normalizer in normalizers(self.model.policy):
                normalizer.update(self.pending)
            self.pending = None

    def _on_rollout_start(self) -> None:
        self._fold_pending()

    def _on_rollout_end(self) -> None:
        self.pending = self.model.rollout_buffer.observations.copy()

    def _on_training_end(self) -> None:  # the last rollout's update is done: fold it in too
        self._fold_pending()

    def _on_step(self) -> bool:
        return True


def with_normalized_returns(venv: VecEnv, gamma: float) -> VecNormalize:
    """The training env with its rewards scaled by the running std of discounted returns."""
    return VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=gamma)
