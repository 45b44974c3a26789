"""Sweep files: YAML loaded with a safe loader into validated pydantic models.

In `reward`, a list is a grid axis, a scalar is fixed, and `{loguniform: [a, b]}`,
`{uniform: [a, b]}` or `{choice: [...]}` are search distributions for random/TPE search.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any, Literal, Union

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from envs.errors import nearest
from envs.rewards import DISTANCE_KINDS, EFFORT_MODELS
from sweeper.errors import SpecError

BUILTIN_TASKS = ("pointing", "tracking", "choice_reaction", "typing", "remote_control")
BUILTIN_MODELS = ("arm", "mobl26", "mobl26_reference")
MAIN_METRIC = {
    "pointing": "success_rate",
    "tracking": "time_inside",
    "choice_reaction": "success_rate",
    "typing": "success_rate",  # keys typed correctly; the report also shows the CER
    "remote_control": "success_rate",  # car parked in the target at the end
}
WEIGHT_FIELDS = ("bonus_weight", "distance_weight", "effort_weight")
NAME_FIELDS = {"distance_kind": DISTANCE_KINDS, "effort_model": EFFORT_MODELS}


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class LogUniform(Strict):
    loguniform: tuple[float, float]


class Uniform(Strict):
    uniform: tuple[float, float]


class Choice(Strict):
    choice: list[Any]


Distribution = Union[LogUniform, Uniform, Choice]
Axis = Union[float, str, list[float | str], Distribution]


class RewardSpace(Strict):
    """Each field a fixed value, a grid axis (list) or a distribution."""

    bonus_weight: Axis = 8.0
    distance_kind: Axis = "exponential"
    distance_weight: Axis = 1.0
    effort_model: Axis = "zero"
    effort_weight: Axis = 0.0

    @model_validator(mode="after")
    def _check_values(self) -> RewardSpace:
        for field in WEIGHT_FIELDS:
            for value in axis_values(getattr(self, field)):
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ValueError(f"reward.{field}: {value!r} is not a number")
                if value < 0:
                    raise ValueError(
                        f"reward.{field}: {value!r} is negative; weights are >= 0 (eq. 1 of "
                        "the paper subtracts distance and effort)"
                    )
        for field, valid in NAME_FIELDS.items():
            for value in axis_values(getattr(self, field)):
                if value not in valid:
                    raise ValueError(
                        f"reward.{field}: {value!r} is not one of {', '.join(valid)}"
                        f"{nearest(value, valid)}"
                    )
        return self


class TrainSpec(Strict):
    algorithm: Literal["PPO", "SAC"] = "PPO"
    total_timesteps: int = Field(500_000, gt=0)
    n_envs: int = Field(16, gt=0)
    hyperparameters: dict[str, Any] = Field(default_factory=dict)
    eval_every: int = Field(100_000, gt=0)
    checkpoint_every: int = Field(100_000, gt=0)
    device: str = "cpu"


class EvaluationSpec(Strict):
    episodes: int = Field(5, gt=0)
    seed: int = 12345
    deterministic: bool = True
    task_kwargs: dict[str, Any] = {}  # override the env's for evaluation (typing: phrase: true)


class ResourcesSpec(Strict):
    cpus: float = Field(1.0, gt=0)
    gpus: float = Field(0.0, ge=0)


class GuidelineSpec(Strict):
    """`search: guideline` settings: a start reward (default: the guidelines' own) and
    overrides of `sweeper.guideline.GuidelineParams`."""

    start: dict[str, Any] | None = None
    params: dict[str, float] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _check(self) -> GuidelineSpec:
        from sweeper.guideline import GuidelineParams

        valid = GuidelineParams.__dataclass_fields__
        for key in self.params:
            if key not in valid:
                raise ValueError(f"guideline.params: unknown {key!r}{nearest(key, valid)}")
        if self.start is not None:
            from envs.rewards import RewardConfig

            RewardConfig.from_dict(self.start)
        return self


class SweepSpec(Strict):
    """A whole sweep: what to train, over which rewards and seeds, and where to record it."""

    study: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.\-]+$")
    task: str = "pointing"
    model: str | dict[str, Any] = "arm"
    task_kwargs: dict[str, Any] = Field(default_factory=dict)
    reward: RewardSpace = Field(default_factory=RewardSpace)
    seeds: list[int] | int = Field(default_factory=lambda: [0])
    train: TrainSpec = Field(default_factory=TrainSpec)
    evaluation: EvaluationSpec = Field(default_factory=EvaluationSpec)
    objective: str | None = None
    search: Literal["grid", "random", "tpe", "guideline"] = "grid"
    guideline: GuidelineSpec = Field(default_factory=GuidelineSpec)
    budget: int | None = Field(None, gt=0)
    pruner: Literal["none", "median", "hyperband"] = "none"
    resources: ResourcesSpec = Field(default_factory=ResourcesSpec)
    storage: str = "sqlite:///sweeps.db"
    artifacts: str = "runs/"

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: list[int] | int) -> list[int]:
        seeds = list(range(v)) if isinstance(v, int) else v
        if not seeds or len(set(seeds)) != len(seeds):
            raise ValueError("seeds: give a count > 0 or a list of distinct integers")
        return seeds

    @field_validator("task")
    @classmethod
    def _task(cls, v: str) -> str:
        if v in BUILTIN_TASKS:
            return v
        if ":" in v:
            module, _, name = v.partition(":")
            try:
                getattr(importlib.import_module(module), name)
            except (ImportError, AttributeError) as exc:
                raise ValueError(f"task: entry point {v!r} cannot be imported ({exc})") from exc
            return v
        import gymnasium as gym

        import envs  # noqa: F401  (registers the hci/ ids)

        if v in gym.registry:
            return v
        raise ValueError(
            f"task: {v!r} is not a built-in task ({', '.join(BUILTIN_TASKS)}), a registered "
            f"gymnasium id or a 'package.module:EnvClass' entry point{nearest(v, BUILTIN_TASKS)}"
        )

    @field_validator("model")
    @classmethod
    def _model(cls, v: str | dict) -> str | dict:
        if isinstance(v, str) and v not in BUILTIN_MODELS:
            raise ValueError(
                f"model: {v!r} is not one of {', '.join(BUILTIN_MODELS)}"
                f"{nearest(v, BUILTIN_MODELS)}"
                " (or give {xml: path, end_effector: site})"
            )
        if isinstance(v, dict) and not {"xml", "end_effector"} <= set(v):
            raise ValueError("model: a user model needs the keys xml and end_effector")
        return v

    @model_validator(mode="after")
    def _search(self) -> SweepSpec:
        distributions = [
            f for f in RewardSpace.model_fields if is_distribution(getattr(self.reward, f))
        ]
        if self.search == "grid" and distributions:
            raise ValueError(
                f"reward.{distributions[0]}: a distribution needs search: random or tpe "
                "(grid search takes lists)"
            )
        if self.search in ("random", "tpe") and self.budget is None:
            raise ValueError(f"budget: search {self.search!r} needs a number of trials")
        return self

    @property
    def objective_metric(self) -> str:
        return self.objective or MAIN_METRIC.get(self.task, "success_rate")


def axis_values(axis: Any) -> list[Any]:
    """The concrete values of an axis (a distribution's bounds or choices)."""
    if isinstance(axis, list):
        return axis
    if isinstance(axis, Choice):
        return axis.choice
    if isinstance(axis, (LogUniform, Uniform)):
        return list(axis.loguniform if isinstance(axis, LogUniform) else axis.uniform)
    return [axis]


def is_distribution(axis: Any) -> bool:
    return isinstance(axis, (LogUniform, Uniform, Choice))


def _line_of(text: str, loc: tuple) -> int | None:
    """The 1-based line of the YAML key at `loc`, found in the composed node tree."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return None
    line = None
    for key in loc:
        if not isinstance(node, yaml.MappingNode):
            break
        for k, v in node.value:
            if k.value == str(key):
                line, node = k.start_mark.line + 1, v
                break
        else:
            break
    return line


def _field_path(error: dict) -> tuple[str, ...]:
    """The error's field path without pydantic's union-member labels."""
    return tuple(str(p) for p in error["loc"] if not str(p)[0].isupper() and "[" not in str(p))


def _format(path: str, text: str, error: dict) -> str:
    loc = _field_path(error)
    field = ".".join(loc) or "<top>"
    line = _line_of(text, tuple(p for p in loc if not p.isdigit()))
    where = f"{path}:{line}" if line else path
    message = error["msg"].removeprefix("Value error, ")
    if error["type"] == "extra_forbidden":
        parent = SweepSpec
        for part in loc[:-1]:
            field_info = parent.model_fields.get(part)
            ann = getattr(field_info, "annotation", None)
            parent = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
            if parent is None:
                break
        valid = list(parent.model_fields) if parent else []
        return (
            f"{where}: unknown field {field!r}; valid: {', '.join(valid)}{nearest(loc[-1], valid)}"
        )
    value = error.get("input")
    if message.startswith(("reward.", "task:", "model:", "seeds:", "budget:")):
        return f"{where}: {message}"
    return f"{where}: {field}: {message} (got {value!r})"


def parse_spec(data: Any, path: str = "<spec>", text: str = "") -> SweepSpec:
    """Validate a mapping into a `SweepSpec`, raising `SpecError` with file, line and field."""
    if not isinstance(data, dict):
        raise SpecError(f"{path}: a sweep file is a mapping of fields (study, task, reward, ...)")
    try:
        return SweepSpec.model_validate(data)
    except ValidationError as exc:
        # one error at a time, the most specific first, so the message stays readable
        # pydantic reports a bad value once per union member: keep one message per field
        lines: dict[str, str] = {}
        for error in exc.errors():
            lines.setdefault(".".join(_field_path(error)[:2]), _format(path, text, error))
        raise SpecError("; ".join(list(lines.values())[:3])) from None


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep YAML file."""
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"{path}: no such sweep file")
    text = path.read_text()
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark else str(path)
        raise SpecError(f"{where}: not valid YAML ({getattr(exc, 'problem', exc)})") from None
    return parse_spec(data, str(path), text)
