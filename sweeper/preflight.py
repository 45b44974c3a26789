"""Every value a sweep's trials will use, checked before anything is written.

`SweepSpec` checks names and types when a file is read; `check_values` goes on to what only
building the trial's parts can tell: the model loads (file, end effector, midline), the task
accepts its option values (the env's own range checks), and the algorithm accepts its
hyperparameters (their documented ranges, then SB3 building the algorithm on the task's spaces
with the spec's number of envs). `validate`, `submit`, `resume` and `autotune` call it, so a
bad value is one line and exit 2 instead of a failed trial in every worker.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from envs.errors import EnvConfigError
from envs.rewards import RewardConfig
from sweeper.errors import SpecError
from sweeper.spec import SweepSpec, line_of

if TYPE_CHECKING:
    import gymnasium as gym


class _Ranges(BaseModel):
    """Documented ranges of SB3's numeric hyperparameters (others are left to SB3 itself)."""

    model_config = ConfigDict(extra="allow")
    learning_rate: float | None = Field(None, gt=0)
    gamma: float | None = Field(None, gt=0, le=1)
    ent_coef: float | str | None = None
    max_grad_norm: float | None = Field(None, gt=0)
    batch_size: int | None = Field(None, ge=2)


class PPORanges(_Ranges):
    n_steps: int | None = Field(None, ge=1)
    n_epochs: int | None = Field(None, ge=1)
    gae_lambda: float | None = Field(None, ge=0, le=1)
    clip_range: float | None = Field(None, gt=0)
    vf_coef: float | None = Field(None, ge=0)
    target_kl: float | None = Field(None, gt=0)


class SACRanges(_Ranges):
    buffer_size: int | None = Field(None, ge=1)
    learning_starts: int | None = Field(None, ge=0)
    tau: float | None = Field(None, gt=0, le=1)
    train_freq: int | None = Field(None, ge=1)


RANGES = {"PPO": PPORanges, "SAC": SACRanges}


def spaces_only(env: gym.Env, n: int) -> Any:
    """A VecEnv with the spaces and env count of a training VecEnv, for building (not
    training) an algorithm: SB3 checks its hyperparameters against them in its constructor."""
    from stable_baselines3.common.vec_env import VecEnv

    class SpacesOnly(VecEnv):
        def reset(self) -> Any:
            raise NotImplementedError("built to be checked, never trained")

        step_async = step_wait = reset

        def close(self) -> None:
            pass

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            return [None] * self.num_envs

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            pass

        def env_method(self, name: str, *args: Any, indices: Any = None, **kw: Any) -> list:
            return [None] * self.num_envs

        def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
            return [False] * self.num_envs

    return SpacesOnly(n, env.observation_space, env.action_space)


class Located:
    """Turns a field path and a message into 'file:line: field: message'."""

    def __init__(self, path: str, text: str) -> None:
        self.path, self.text = path, text

    def error(self, field: str, message: str) -> SpecError:
        line = line_of(self.text, tuple(field.split("."))) if self.text else None
        return SpecError(f"{self.path}:{line}: {message}" if line else f"{self.path}: {message}")


def check_values(spec: SweepSpec, source: str = "<spec>") -> None:
    """Raise `SpecError` (file, line, field, value, fix) for the first value a trial of `spec`
    would fail on; `source`: the sweep file (or what else the spec came from). Builds nothing
    that is written anywhere."""
    file = Path(source)
    where = Located(source, file.read_text() if file.is_file() else "")
    _check_model(spec, where)
    env = _built_env(spec, where, evaluation=False)
    if spec.evaluation.task_kwargs:
        _built_env(spec, where, evaluation=True).close()
    try:
        _check_hyperparameters(spec, env, where)
    finally:
        env.close()


def _check_model(spec: SweepSpec, where: Located) -> None:
    from envs.models import load_model

    if isinstance(spec.model, str):  # a built-in model: loaded with the env next
        return
    try:
        load_model(spec.model)
    except EnvConfigError as exc:
        raise where.error("model", f"model: {exc}") from None


def first_reward(spec: SweepSpec) -> RewardConfig:
    """The reward of the grid's first configuration (a searched space: the defaults), so the
    env is built as the first trial builds it."""
    from sweeper.expand import expand

    if spec.search != "grid":
        return RewardConfig()
    return RewardConfig.from_dict(expand(spec)[0].reward)


def _built_env(spec: SweepSpec, where: Located, evaluation: bool) -> gym.Env:
    """One env of the task with the spec's options and its first configuration's reward."""
    from sweeper.trial import make_env

    field = "evaluation.task_kwargs" if evaluation else "task_kwargs"
    try:
        return make_env(spec, first_reward(spec), evaluation=evaluation)
    except (EnvConfigError, ValueError, TypeError) as exc:
        given = {**spec.task_kwargs, **(spec.evaluation.task_kwargs if evaluation else {})}
        raise where.error(
            field, f"{field}: the task refuses {given} on model {spec.model!r}: {exc}"
        ) from None


def _check_hyperparameters(spec: SweepSpec, env: gym.Env, where: Located) -> None:
    from sweeper.trial import ALGORITHMS, algorithm_kwargs

    train = spec.train
    given = train.hyperparameters
    try:
        RANGES[train.algorithm].model_validate(given)
    except ValidationError as exc:
        e = exc.errors()[0]
        key = str(e["loc"][0])
        raise where.error(
            f"train.hyperparameters.{key}",
            f"train.hyperparameters.{key}: {given.get(key)!r} is not valid "
            f"({e['msg'].lower()}); fix the value or remove it to use the default",
        ) from None
    try:
        venv = spaces_only(env, train.n_envs)
        ALGORITHMS[train.algorithm]("MlpPolicy", venv, device="cpu", **algorithm_kwargs(spec))
    except Exception as exc:  # SB3's and torch's own checks: assertions, ValueError, TypeError
        raise where.error(
            "train.hyperparameters",
            f"train.hyperparameters: {train.algorithm} refuses {given} with n_envs "
            f"{train.n_envs}: {exc or type(exc).__name__}",
        ) from None
