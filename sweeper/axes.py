"""Reward axes: a fixed value, a grid (a list) or a search distribution, and the `reward`
section of a sweep file that holds one axis per reward field.

`{loguniform: [a, b]}`, `{uniform: [a, b]}`, `{zero_or_loguniform: [a, b]}` (a weight: 0 or
log-uniform) and `{choice: [...]}` are the distributions random/TPE search samples from.
"""

from __future__ import annotations

from typing import Any, Union

from pydantic import BaseModel, ConfigDict, field_validator, model_validator

from envs.errors import EnvConfigError, nearest
from envs.rewards import NAME_FIELDS, WEIGHT_FIELDS, canonical_name


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class LogUniform(Strict):
    loguniform: tuple[float, float]


class Uniform(Strict):
    uniform: tuple[float, float]


class ZeroOrLogUniform(Strict):
    """A weight that is 0 (its term left out) or log-uniform in [a, b], each half of the time
    under random search: the paper's "{0} or [a, b] on a log scale"."""

    zero_or_loguniform: tuple[float, float]


class Choice(Strict):
    choice: list[Any]


Distribution = Union[LogUniform, Uniform, ZeroOrLogUniform, Choice]
NUMERIC = (LogUniform, Uniform, ZeroOrLogUniform)
KINDS = tuple(name for d in (*NUMERIC, Choice) for name in d.model_fields)
Axis = Union[float, str, list[float | str], Distribution]


class RewardSpace(Strict):
    """Each field a fixed value, a grid axis (list) or a distribution."""

    bonus_weight: Axis = 8.0
    distance_kind: Axis = "exponential"
    distance_weight: Axis = 1.0
    effort_model: Axis = "zero"
    effort_weight: Axis = 0.0

    @model_validator(mode="before")
    @classmethod
    def _known_distributions(cls, data: Any) -> Any:
        """A mapping is one distribution: its one key names it (the nearest for a typo)."""
        fields = data.items() if isinstance(data, dict) else ()
        for field, axis in fields:
            if isinstance(axis, dict) and (len(axis) != 1 or next(iter(axis)) not in KINDS):
                key = next(iter(axis), "")
                raise ValueError(
                    f"reward.{field}: {axis!r} is not a distribution; write one of "
                    f"{', '.join(f'{{{k}: [...]}}' for k in KINDS)}{nearest(str(key), KINDS)}"
                )
        return data

    @model_validator(mode="after")
    def _check_values(self) -> RewardSpace:
        for field in NAME_FIELDS:
            axis = getattr(self, field)
            if isinstance(axis, NUMERIC):
                raise ValueError(
                    f"reward.{field}: {written(axis)} samples numbers; give a name, a list "
                    f"or {{choice: [...]}} of {', '.join(NAME_FIELDS[field])}"
                )
        for field in WEIGHT_FIELDS:
            _check_bounds(field, getattr(self, field))
            for value in axis_values(getattr(self, field)):
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ValueError(f"reward.{field}: {value!r} is not a number")
                if value < 0:
                    raise ValueError(
                        f"reward.{field}: {value!r} is negative; weights are >= 0 (eq. 1 of "
                        "the paper subtracts distance and effort)"
                    )
        return self

    @field_validator(*NAME_FIELDS)
    @classmethod
    def _canonical_names(cls, axis: Any, info: Any) -> Any:
        """Names in lower case ('DC' is 'dc'); an unknown one names the nearest."""

        def canonical(value: Any) -> Any:
            try:
                return canonical_name(info.field_name, value)
            except EnvConfigError:
                valid = NAME_FIELDS[info.field_name]
                raise ValueError(
                    f"reward.{info.field_name}: {value!r} is not one of {', '.join(valid)}"
                    f"{nearest(value, valid)}"
                ) from None

        if isinstance(axis, list):
            return [canonical(v) for v in axis]
        if isinstance(axis, Choice):
            return Choice(choice=[canonical(v) for v in axis.choice])
        return canonical(axis) if isinstance(axis, str) else axis


def written(axis: LogUniform | Uniform | ZeroOrLogUniform) -> str:
    """A numeric distribution as the YAML writes it: '{loguniform: [0.1, 50]}'."""
    kind, (low, high) = next(iter(axis.model_dump().items()))
    return f"{{{kind}: [{low:g}, {high:g}]}}"


def _check_bounds(field: str, axis: Any) -> None:
    """A distribution's bounds: low <= high, and low > 0 on a log scale (0 itself is what
    zero_or_loguniform adds)."""
    if not isinstance(axis, NUMERIC):
        return
    kind, (low, high) = next(iter(axis.model_dump().items()))
    if low > high:
        raise ValueError(
            f"reward.{field}: {written(axis)} has low > high; write "
            f"{{{kind}: [{high:g}, {low:g}]}}"
        )
    if kind != "uniform" and low <= 0:
        fix = (
            "it already includes 0: give the log-uniform part a low bound > 0, e.g. "
            f"{{zero_or_loguniform: [{high / 1000:g}, {high:g}]}}"
            if kind == "zero_or_loguniform"
            else f"a log scale needs low > 0: use {{zero_or_loguniform: [a, {high:g}]}} with "
            "a > 0 to include 0"
        )
        raise ValueError(f"reward.{field}: {written(axis)}: {fix}")


def axis_values(axis: Any) -> list[Any]:
    """The concrete values of an axis (a distribution's bounds or choices)."""
    if isinstance(axis, list):
        return axis
    if isinstance(axis, Choice):
        return axis.choice
    if isinstance(axis, NUMERIC):
        return list(next(iter(axis.model_dump().values())))
    return [axis]


def is_distribution(axis: Any) -> bool:
    return isinstance(axis, (*NUMERIC, Choice))
