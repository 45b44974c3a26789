"""Typed errors raised for bad environment configurations."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class EnvConfigError(ValueError):
    """A reward, model or task configuration that cannot be used; the message says the fix."""


def nearest(value: object, valid: Iterable[str]) -> str:
    """A ' (did you mean ...?)' hint for `value` among `valid`, or '' when nothing is close."""
    match = difflib.get_close_matches(str(value), list(valid), n=1, cutoff=0.5)
    return f" (did you mean {match[0]!r}?)" if match else ""


def unknown_name(field: str, value: object, valid: Iterable[str]) -> EnvConfigError:
    """The error for a name that is not one of `valid`."""
    valid = sorted(valid)
    return EnvConfigError(
        f"{field}={value!r} is not known; valid: {', '.join(valid)}{nearest(value, valid)}"
    )


class PhysicsError(RuntimeError):
    """A simulation diverged during an episode; the message says where."""


def require_positive(task: str, **values: float) -> None:
    """Refuse an option value that is not > 0, naming the task and the option."""
    for name, value in values.items():
        if not value > 0:
            raise EnvConfigError(f"{task}: {name} {value!r} must be > 0")


def require_interval(task: str, name: str, pair: tuple[float, float], low: float = 0.0) -> None:
    """Refuse a [lo, hi] option unless low <= lo <= hi (two numbers)."""
    if len(pair) != 2 or not low <= pair[0] <= pair[1]:
        raise EnvConfigError(
            f"{task}: {name} {list(pair)!r} must be [lo, hi] with {low:g} <= lo <= hi"
        )
