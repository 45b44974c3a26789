"""The report's figures: one point per reward configuration (mean ± SEM over seeds), weight
sensitivity on a log axis, learning curves and fANOVA importances, styled as the paper's
(colour by effort model, marker by which of bonus and distance is present)."""

from __future__ import annotations

import base64
import io
import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.container import BarContainer, ErrorbarContainer  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from envs.rewards import WEIGHT_FIELDS  # noqa: E402
from sweeper.study.store import Study, param_importances, trials  # noqa: E402

EFFORT_COLOURS = {
    "zero": "#7f7f7f",
    "dc": "#1f77b4",
    "ctc": "#ff7f0e",
    "jac": "#2ca02c",
    "ejk": "#d62728",
}
MARKERS = {(True, True): "o", (True, False): "s", (False, True): "^", (False, False): "x"}
MARKER_NAMES = {"o": "bonus + distance", "s": "bonus only", "^": "distance only", "x": "neither"}


def varied(configs: list[dict[str, Any]]) -> list[str]:
    """Reward fields that take more than one value across the study's configs."""
    if not configs:
        return []
    names = configs[0]["params"].keys()
    return [n for n in names if len({repr(c["params"][n]) for c in configs}) > 1]


def label(params: dict[str, Any]) -> str:
    """A short name of a reward configuration, e.g. 'bonus 8 · exp 1 · dc 0.2'."""
    parts = []
    if params.get("bonus_weight", 0) > 0:
        parts.append(f"bonus {params['bonus_weight']:g}")
    if params.get("distance_weight", 0) > 0:
        parts.append(f"{params['distance_kind'][:3]} {params['distance_weight']:g}")
    if params.get("effort_model", "zero") != "zero":
        parts.append(f"{params['effort_model']} {params['effort_weight']:g}")
    return " · ".join(parts) or "no reward"


def _style(params: dict[str, Any]) -> tuple[str, str]:
    colour = EFFORT_COLOURS.get(params.get("effort_model", "zero"), "#9467bd")
    has = (params.get("bonus_weight", 0) > 0, params.get("distance_weight", 0) > 0)
    return colour, MARKERS[has]


def drawn(ax: Axes) -> tuple[int, int]:
    """(points, error bars) actually drawn on an axes: errorbar points, line points, bars."""
    points = bars = 0
    own_lines = set()
    for c in ax.containers:
        if isinstance(c, ErrorbarContainer):
            points += len(c.lines[0].get_xdata())
            own_lines.update([c.lines[0], *c.lines[1]])
            if c.has_yerr:
                bars += sum(len(coll.get_segments()) for coll in c.lines[2])
        elif isinstance(c, BarContainer):
            points += len(c.patches)
    points += sum(len(line.get_xdata()) for line in ax.lines if line not in own_lines)
    return points, bars


def ordered(configs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Configs grouped by effort model (zero first), then by weights."""
    order = list(EFFORT_COLOURS)

    def key(c: dict[str, Any]) -> tuple:
        p = c["params"]
        model = p.get("effort_model", "zero")
        rank = order.index(model) if model in order else len(order)
        return (rank, model, *(p.get(w, 0) for w in WEIGHT_FIELDS), p.get("distance_kind", ""))

    return sorted(configs, key=key)


def config_figure(configs: list[dict[str, Any]], metric: str) -> Figure:
    """One point per configuration (mean ± SEM over seeds), coloured by effort model, marker by
    whether bonus and distance are present, as the paper's per-configuration figures."""
    rows = ordered([c for c in configs if metric in c["metrics"]])
    fig, ax = plt.subplots(figsize=(max(5.0, 0.55 * len(rows) + 2), 4.2))
    for x, c in enumerate(rows):
        colour, marker = _style(c["params"])
        m = c["metrics"][metric]
        ax.errorbar(
            [x], [m["mean"]], yerr=[m["sem"] or 0.0], fmt=marker, color=colour, ms=8, capsize=4
        )
    ax.set_xticks(range(len(rows)), [label(c["params"]) for c in rows], rotation=40, ha="right")
    ax.set_ylabel(metric.replace("_", " "))
    ax.set_title(f"{metric.replace('_', ' ')} per reward configuration\n(mean ± SEM over seeds)")
    _legend(ax, {c["params"].get("effort_model", "zero") for c in rows}, rows)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


def _legend(ax: Axes, models: set[str], rows: list[dict[str, Any]]) -> None:
    from matplotlib.lines import Line2D

    handles = [
        Line2D(
            [], [], color=EFFORT_COLOURS.get(m, "#9467bd"), marker="o", ls="", label=f"effort {m}"
        )
        for m in EFFORT_COLOURS
        if m in models
    ]
    for marker in dict.fromkeys(_style(c["params"])[1] for c in rows):
        handles.append(
            Line2D([], [], color="black", marker=marker, ls="", label=MARKER_NAMES[marker])
        )
    ax.legend(handles=handles, fontsize=8, loc="best")


def sensitivity_figure(configs: list[dict[str, Any]], weight: str, metric: str) -> Figure:
    """A metric against one swept weight on a log axis, one line per effort model (and per value
    of the other swept fields). Configs where the weight is 0 cannot sit on a log axis."""
    others = [n for n in varied(configs) if n not in (weight, "effort_model")]
    lines: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for c in configs:
        p = c["params"]
        if p.get(weight, 0) > 0 and metric in c["metrics"]:
            lines[(p.get("effort_model", "zero"), *(p[o] for o in others))].append(c)
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    for key, rows in sorted(lines.items(), key=lambda kv: repr(kv[0])):
        rows.sort(key=lambda c: c["params"][weight])
        colour = EFFORT_COLOURS.get(key[0], "#9467bd")
        name = f"effort {key[0]}" + "".join(f", {o} {v}" for o, v in zip(others, key[1:]))
        ax.errorbar(
            [c["params"][weight] for c in rows],
            [c["metrics"][metric]["mean"] for c in rows],
            yerr=[c["metrics"][metric]["sem"] or 0.0 for c in rows],
            fmt="-o",
            color=colour,
            capsize=4,
            label=name,
        )
    ax.set_xscale("log")
    values = sorted({c["params"][weight] for rows in lines.values() for c in rows})
    ax.set_xticks(values, [f"{v:g}" for v in values])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(weight.replace("_", " ") + " (log)")
    ax.set_ylabel(metric.replace("_", " "))
    ax.set_title(f"{metric.replace('_', ' ')} against {weight.replace('_', ' ')}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def curves_figure(study: Study, configs: list[dict[str, Any]], metric: str) -> Figure:
    """The objective during training, per configuration (mean over its seeds)."""
    by_config: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
    for t in trials(study, ("COMPLETE",)):
        for step, value in t.intermediate_values.items():
            if not math.isnan(value):
                by_config[t.user_attrs.get("config_id")][step].append(value)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for c in ordered(configs):
        points = by_config.get(c["config_id"])
        if not points:
            continue
        steps = sorted(points)
        colour, marker = _style(c["params"])
        ax.plot(
            steps,
            [sum(points[s]) / len(points[s]) for s in steps],
            marker=marker,
            color=colour,
            label=label(c["params"]),
        )
    ax.set_xlabel("training steps")
    ax.set_ylabel(metric.replace("_", " "))
    ax.set_title("learning curves (evaluation during training)")
    ax.grid(alpha=0.3)
    if ax.lines:
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def importance_figure(study: Study, params: list[str], metric: str) -> Figure | None:
    """Which swept reward fields matter for a metric (Optuna's fANOVA importances)."""
    done = [
        t
        for t in trials(study, ("COMPLETE",))
        if metric in t.user_attrs.get("metrics", {}) and all(p in t.params for p in params)
    ]
    if len(done) < 3:
        return None
    try:
        scores = param_importances(study, params, lambda t: t.user_attrs["metrics"][metric])
    except (ValueError, RuntimeError):  # e.g. every trial has the same value
        return None
    fig, ax = plt.subplots(figsize=(5.5, 0.5 * len(scores) + 1.5))
    names = list(scores)[::-1]
    ax.barh(names, [scores[n] for n in names], color="#1f77b4")
    ax.set_xlabel("importance (fANOVA)")
    ax.set_title(f"what matters for {metric.replace('_', ' ')}")
    fig.tight_layout()
    return fig


def save(fig: Figure, out: Path, name: str) -> str:
    """PNG and SVG files of a figure; returns the PNG as a data URI for the page."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    (out / f"{name}.png").write_bytes(buf.getvalue())
    fig.savefig(out / f"{name}.svg")
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()
