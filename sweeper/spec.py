"""Sweep files: YAML loaded with a safe loader into validated pydantic models.

In `reward`, a list is a grid axis, a scalar is fixed, and `{loguniform: [a, b]}`,
`{uniform: [a, b]}`, `{zero_or_loguniform: [a, b]}` (a weight: 0 or log-uniform) or
`{choice: [...]}` are search distributions for random/TPE search; those axes and their
checks are in `sweeper.axes` (re-exported here).
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import (
    BaseModel,
    Field,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from envs.errors import EnvConfigError, nearest
from envs.model_declarations import MODELS, declared_n_envs
from envs.rewards import NAME_FIELDS, REWARD_FIELDS, canonical_name
from envs.tasks.declaration import Option, TaskDeclaration
from envs.tasks.declarations import BUILTIN, declaration, env_class
from sweeper.axes import (  # noqa: F401 (re-exported: `from sweeper.spec import Choice`)
    KINDS,
    NUMERIC,
    Axis,
    Choice,
    Distribution,
    LogUniform,
    RewardSpace,
    Strict,
    Uniform,
    ZeroOrLogUniform,
    axis_values,
    is_distribution,
    written,
)
from sweeper.errors import SpecError

BUILTIN_MODELS = tuple(MODELS)
DEFAULT_STORAGE = "sqlite:///sweeps.db"
SET_BY_TRIAL = ("policy", "env", "seed", "device", "tensorboard_log", "verbose")


class TrainSpec(Strict):
    algorithm: Literal["PPO", "SAC"] = "PPO"
    total_timesteps: int = Field(500_000, gt=0)
    n_envs: int | None = Field(None, gt=0)  # unset: the model's default (SweepSpec fills it)
    hyperparameters: dict[str, Any] = Field(default_factory=dict)
    eval_every: int = Field(100_000, gt=0)
    checkpoint_every: int = Field(100_000, gt=0)
    # end training early once an evaluation's objective reaches this value (steps to a target)
    stop_at: float | None = None
    # standardise observations by running statistics kept in the policy (PPO only; "task": only
    # the task's part, not the arm's proprioception; unset: the model's default,
    # `sweeper.trial.declared_normalization`)
    normalize_observations: bool | Literal["task"] | None = None
    # scale training rewards by the running std of discounted returns (unset: off)
    normalize_returns: bool | None = None
    # linear: the learning rate falls from its value to 0 over total_timesteps (unset: constant)
    learning_rate_schedule: Literal["constant", "linear"] | None = None
    device: str = "cpu"

    @field_validator("normalize_observations", mode="before")
    @classmethod
    def _normalization_kind(cls, value: Any) -> Any:
        if value is None or isinstance(value, bool) or value == "task":
            return value
        raise ValueError(
            "use true (all of the observation), \"task\" (only the task's part, not the arm's "
            "proprioception), false, or leave it unset (the model's default)"
        )

    @model_validator(mode="after")
    def _normalization(self) -> TrainSpec:
        if self.normalize_observations and self.algorithm != "PPO":
            raise ValueError(
                f"normalize_observations is for PPO only (algorithm {self.algorithm}); "
                "remove it or use algorithm: PPO"
            )
        return self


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
    # grid configurations left out: one partial reward per entry; a configuration that matches
    # every field of an entry is not trained ({bonus_weight: 0, distance_weight: 0}: "neither")
    exclude: list[dict[str, float | str]] = Field(default_factory=list)
    seeds: list[int] | int = Field(default_factory=lambda: [0])
    train: TrainSpec = Field(default_factory=TrainSpec)
    evaluation: EvaluationSpec = Field(default_factory=EvaluationSpec)
    objective: str | None = None
    search: Literal["grid", "random", "tpe", "guideline"] = "grid"
    guideline: GuidelineSpec = Field(default_factory=GuidelineSpec)
    budget: int | None = Field(None, gt=0)
    pruner: Literal["none", "median", "hyperband"] = "none"
    resources: ResourcesSpec = Field(default_factory=ResourcesSpec)
    storage: str = DEFAULT_STORAGE
    artifacts: str = "runs/"  # a local folder or an fsspec URL (s3://bucket/prefix, gs://...)

    @field_validator("artifacts")
    @classmethod
    def _artifacts(cls, v: str) -> str:
        from sweeper.study.artifacts import check_location

        return check_location(v)

    @field_validator("exclude")
    @classmethod
    def _exclude(cls, v: list[dict[str, float | str]]) -> list[dict[str, float | str]]:
        """Each entry in the canonical form of a reward (floats, names in lower case)."""
        entries = []
        for entry in v:
            if not entry:
                raise ValueError("exclude: an entry names at least one reward field")
            for key in entry:
                if key not in REWARD_FIELDS:
                    raise ValueError(
                        f"exclude: {key!r} is not a reward field; valid: "
                        f"{', '.join(REWARD_FIELDS)}{nearest(key, REWARD_FIELDS)}"
                    )
            try:
                entries.append(
                    {
                        k: canonical_name(k, x) if k in NAME_FIELDS else float(x)
                        for k, x in entry.items()
                    }
                )
            except (EnvConfigError, ValueError) as exc:
                raise ValueError(f"exclude: {exc}") from None
        return entries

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
        if v in BUILTIN:
            return v
        try:
            env_class(v)
        except EnvConfigError as exc:
            if ":" in v:
                raise ValueError(f"task: {exc}") from None
            raise ValueError(
                f"task: {v!r} is not a built-in task ({', '.join(BUILTIN)}), a registered "
                f"gymnasium id or a 'package.module:EnvClass' entry point{nearest(v, BUILTIN)}"
            ) from None
        return v

    @field_validator("model")
    @classmethod
    def _model(cls, v: str | dict) -> str | dict:
        if isinstance(v, str) and v not in BUILTIN_MODELS:
            raise ValueError(
                f"model: {v!r} is not one of {', '.join(BUILTIN_MODELS)}"
                f"{nearest(v, BUILTIN_MODELS)}"
                " (or give {xml: path, end_effector: site})"
            )
        if isinstance(v, dict):
            from envs.models import user_model

            valid = list(inspect.signature(user_model).parameters)
            for key in v:
                if key not in valid:
                    raise ValueError(
                        f"model: unknown key {key!r} of a user model; valid: "
                        f"{', '.join(valid)}{nearest(key, valid)}"
                    )
            if not {"xml", "end_effector"} <= set(v):
                raise ValueError("model: a user model needs the keys xml and end_effector")
        return v

    @model_validator(mode="after")
    def _options(self, info: ValidationInfo) -> SweepSpec:
        """task_kwargs against the task's options, hyperparameters against the algorithm's
        (not again for a study's stored spec: that would import MuJoCo and SB3 for `status`)."""
        if (info.context or {}).get("stored"):
            return self
        env = env_class(self.task)
        sim_class = getattr(env, "task_class", None)
        if sim_class is not None and hasattr(sim_class, "options"):
            options = {o.name: o for o in sim_class.options()} | env_options(env)
            for field, kwargs in (
                ("task_kwargs", self.task_kwargs),
                ("evaluation.task_kwargs", self.evaluation.task_kwargs),
            ):
                for key, value in kwargs.items():
                    _check_option(field, key, value, options)
        _check_hyperparameters(self.train)
        if self.exclude and self.search != "grid":
            raise ValueError(f"exclude: leaves out grid points; search {self.search} has none")
        return self

    @model_validator(mode="after")
    def _n_envs(self) -> SweepSpec:
        """An unset `train.n_envs` takes the model's default (16 for a user's model)."""
        if self.train.n_envs is None:
            self.train.n_envs = declared_n_envs(self.model)
        return self

    @property
    def declaration(self) -> TaskDeclaration | None:
        """The task's declaration (None for an env that declares nothing)."""
        return declaration(self.task)

    @property
    def objective_metric(self) -> str:
        """The metric trials optimise: `objective`, else the task's main metric."""
        decl = self.declaration
        return self.objective or (decl.main_metric if decl else "success_rate")


def _check_option(field: str, key: str, value: Any, options: dict[str, Any]) -> None:
    """One task keyword argument: a declared option with a value of its type."""
    if key not in options:
        valid = list(options) or ["<the task has no options>"]
        raise ValueError(
            f"{field}: unknown option {key!r} of the task; valid: {', '.join(valid)}"
            f"{nearest(key, valid)}"
        )
    option = options[key]
    try:
        TypeAdapter(option.type).validate_python(value)
    except ValidationError:
        raise ValueError(
            f"{field}.{key}: {value!r} is not a {type_name(option.type)} ({option.doc}; "
            f"default {option.default!r})"
        ) from None


def type_name(annotation: Any) -> str:
    """'int', 'tuple[float, float]', 'float | None': an annotation as it is written."""
    return annotation.__name__ if isinstance(annotation, type) else str(annotation)


def env_options(env: type) -> dict[str, Option]:
    """Keyword parameters an env class of a user's adds to its task's options (beyond reward
    and model, which the sweeper passes)."""
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return {
        name: Option(name, Any, p.default, f"an option of {env.__name__}")
        for name, p in inspect.signature(env.__init__).parameters.items()
        if p.kind in kinds and name not in ("self", "reward", "model")
    }


def _check_hyperparameters(train: TrainSpec) -> None:
    """`train.hyperparameters` against the SB3 algorithm's constructor (imports SB3 only when
    some are given)."""
    if not train.hyperparameters:
        return
    import stable_baselines3

    algorithm = getattr(stable_baselines3, train.algorithm)
    valid = [p for p in inspect.signature(algorithm).parameters if p not in SET_BY_TRIAL]
    for key in train.hyperparameters:
        if key in SET_BY_TRIAL:
            raise ValueError(
                f"train.hyperparameters: {key!r} is set by the sweeper (train.device, seeds, "
                "the trial's folder); remove it"
            )
        if key not in valid:
            raise ValueError(
                f"train.hyperparameters: {key!r} is not a parameter of {train.algorithm}; "
                f"valid: {', '.join(valid)}{nearest(key, valid)}"
            )


def line_of(text: str, loc: tuple) -> int | None:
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


PREFIXED = (
    "reward.",
    "task:",
    "model:",
    "seeds:",
    "budget:",
    "task_kwargs",
    "evaluation.task_kwargs",
    "train.hyperparameters",
    "artifacts:",
)


def _format(path: str, text: str, error: dict) -> str:
    loc = _field_path(error)
    field = ".".join(loc) or "<top>"
    message = error["msg"].removeprefix("Value error, ")
    if not loc and message.startswith(PREFIXED):  # a check of the whole spec names its field
        loc = tuple(message.partition(":")[0].split("."))
    line = line_of(text, tuple(p for p in loc if not p.isdigit()))
    where = f"{path}:{line}" if line else path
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
    if message.startswith(PREFIXED):
        return f"{where}: {message}"
    return f"{where}: {field}: {message} (got {value!r})"


def parse_spec(data: Any, path: str = "<spec>", text: str = "", stored: bool = False) -> SweepSpec:
    """Validate a mapping into a `SweepSpec`, raising `SpecError` with file, line and field;
    `stored`: a study's spec, checked in full when it was submitted."""
    if not isinstance(data, dict):
        raise SpecError(f"{path}: a sweep file is a mapping of fields (study, task, reward, ...)")
    try:
        return SweepSpec.model_validate(data, context={"stored": stored})
    except ValidationError as exc:
        # one error at a time, the most specific first, so the message stays readable
        # pydantic reports a bad value once per union member: keep one message per field
        lines: dict[str, str] = {}
        for error in exc.errors():
            lines.setdefault(".".join(_field_path(error)[:2]), _format(path, text, error))
        raise SpecError("; ".join(list(lines.values())[:3])) from None


def check_same_spec(old: SweepSpec, new: SweepSpec, extend: bool) -> None:
    """Refuse a different spec under an existing study name, unless --extend only adds to it."""
    a, b = old.model_dump(mode="json"), new.model_dump(mode="json")
    # where the study is stored is not part of the experiment
    differ = sorted(k for k in a if a[k] != b[k] and k != "storage")
    if not differ:
        return
    growable = {"reward", "seeds"}
    if extend and set(differ) <= growable:
        return
    shown = "; ".join(f"{k}: stored {a[k]!r}, file {b[k]!r}" for k in differ)
    hint = (
        "use --extend to add grid points or seeds"
        if set(differ) <= growable
        else "use a new study name (only reward axes and seeds can be extended)"
    )
    raise SpecError(f"study {new.study!r} exists with a different spec ({shown}); {hint}")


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
