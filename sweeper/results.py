"""Queries on a stored study: trials, per-config means ± SEM over seeds, filters."""

from __future__ import annotations

import ast
import math
from collections import defaultdict
from collections.abc import Iterable
from typing import Any

from sweeper.errors import SweeperError
from sweeper.study.records import records as all_records
from sweeper.study.store import Study

ALLOWED = (
    ast.Expression,
    ast.BoolOp,
    ast.And,
    ast.Or,
    ast.UnaryOp,
    ast.Not,
    ast.USub,
    ast.Compare,
    ast.Eq,
    ast.NotEq,
    ast.Lt,
    ast.LtE,
    ast.Gt,
    ast.GtE,
    ast.In,
    ast.NotIn,
    ast.Name,
    ast.Load,
    ast.Constant,
    ast.BinOp,
    ast.Add,
    ast.Sub,
    ast.Mult,
    ast.Div,
    ast.List,
    ast.Tuple,
)


def compile_where(expr: str) -> Any:
    """A filter like "effort_model == 'dc' and success_rate > 0.5" (names: params, metrics,
    diagnostics, seed, state); anything but comparisons and arithmetic is refused."""
    try:
        tree = ast.parse(expr, mode="eval")
    except SyntaxError as exc:
        raise SweeperError(f"--where {expr!r}: not an expression ({exc.msg})") from None
    for node in ast.walk(tree):
        if not isinstance(node, ALLOWED):
            raise SweeperError(f"--where {expr!r}: {type(node).__name__} is not allowed")
    return compile(tree, "<where>", "eval")


def names_of(record: dict[str, Any]) -> dict[str, Any]:
    """The names a --where expression sees for one trial."""
    return {
        **record.get("diagnostics", {}),
        **record.get("metrics", {}),
        **record["params"],
        "seed": record.get("seed"),
        "state": record.get("state"),
    }


def matches(code: Any, expr: str, record: dict[str, Any], known: Iterable[str] = ()) -> bool:
    """Whether a trial passes a compiled filter. A name that other trials have (`known`) but
    this one lacks, such as a metric of a failed or running trial, does not match; a name no
    trial has is an error."""
    names = names_of(record)
    try:
        return bool(eval(code, {"__builtins__": {}}, names))
    except NameError as exc:
        if exc.name in known:
            return False
        everything = ", ".join(sorted({*names, *known}))
        raise SweeperError(f"--where {expr!r}: {exc}; names: {everything}") from None
    except TypeError:
        return False


def trials(study: Study, where: str | None = None) -> list[dict[str, Any]]:
    """The study's trials as records, those that pass `where` when it is given."""
    records = all_records(study)
    if where:
        code = compile_where(where)
        known = {name for r in records for name in names_of(r)}
        records = [r for r in records if matches(code, where, r, known)]
    return records


def mean_sem(values: list[float]) -> dict[str, float | None]:
    """Mean and standard error of the mean (sample standard deviation / sqrt(n); None for one
    value, where it is undefined)."""
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return {"mean": mean, "sem": None}
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    return {"mean": mean, "sem": math.sqrt(var / n)}


def by_config(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Completed trials grouped by config: mean ± SEM over seeds, as the paper's error bars."""
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        if r["state"] == "COMPLETE":
            groups[r["config_id"]].append(r)
    configs = []
    for cid, rows in groups.items():
        names = [k for k in rows[0]["metrics"] if all(k in r["metrics"] for r in rows)]
        configs.append(
            {
                "config_id": cid,
                "params": rows[0]["params"],
                "n_seeds": len(rows),
                "metrics": {k: mean_sem([r["metrics"][k] for r in rows]) for k in names},
            }
        )
    return configs
