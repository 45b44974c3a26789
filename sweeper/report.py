"""`sweeper report`: the paper's figures, the config table and the decision trace of a study.

The page is one self-contained HTML file (figures embedded as data URIs) beside PNG and SVG
copies of every figure and `figures.json`, a manifest that says what each figure shows and how
many points and error bars it draws (read off the drawn figure, not its input).
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import optuna  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.container import BarContainer, ErrorbarContainer  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402
from optuna.trial import TrialState  # noqa: E402

from envs.rewards import WEIGHT_FIELDS  # noqa: E402
from sweeper import results  # noqa: E402
from sweeper.guideline import story  # noqa: E402
from sweeper.spec import SweepSpec  # noqa: E402

EFFORT_COLOURS = {
    "zero": "#7f7f7f",
    "dc": "#1f77b4",
    "ctc": "#ff7f0e",
    "jac": "#2ca02c",
    "ejk": "#d62728",
}
MARKERS = {(True, True): "o", (True, False): "s", (False, True): "^", (False, False): "x"}
MARKER_NAMES = {"o": "bonus + distance", "s": "bonus only", "^": "distance only", "x": "neither"}
Progress = Callable[[str], None]


def metrics_of(spec: SweepSpec, configs: list[dict[str, Any]]) -> list[str]:
    """The metrics to plot: the task's paper metrics, or the objective and what else exists."""
    present = [m for m in configs[0]["metrics"]] if configs else []
    decl = spec.declaration
    wanted = decl.report_metrics if decl else (spec.objective_metric, *present)
    return [m for m in dict.fromkeys(wanted) if m in present]


def model_name(model: str | dict[str, Any]) -> str:
    """A built-in model's name, or a user model's file (`{xml: ...}`)."""
    return model if isinstance(model, str) else str(model.get("xml", model))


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


def _ordered(configs: list[dict[str, Any]]) -> list[dict[str, Any]]:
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
    rows = _ordered([c for c in configs if metric in c["metrics"]])
    fig, ax = plt.subplots(figsize=(max(5.0, 0.55 * len(rows) + 2), 4.2))
    for x, c in enumerate(rows):
        colour, marker = _style(c["params"])
        m = c["metrics"][metric]
        ax.errorbar([x], [m["mean"]], yerr=[m["sem"]], fmt=marker, color=colour, ms=8, capsize=4)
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
            yerr=[c["metrics"][metric]["sem"] for c in rows],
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


def curves_figure(study: optuna.Study, configs: list[dict[str, Any]], metric: str) -> Figure:
    """The objective during training, per configuration (mean over its seeds)."""
    by_config: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        for step, value in t.intermediate_values.items():
            if not math.isnan(value):
                by_config[t.user_attrs.get("config_id")][step].append(value)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for c in _ordered(configs):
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


def importance_figure(study: optuna.Study, params: list[str], metric: str) -> Figure | None:
    """Which swept reward fields matter for a metric (Optuna's fANOVA importances)."""
    done = [
        t
        for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        if metric in t.user_attrs.get("metrics", {}) and all(p in t.params for p in params)
    ]
    if len(done) < 3:
        return None
    try:
        scores = optuna.importance.get_param_importances(
            study,
            evaluator=optuna.importance.FanovaImportanceEvaluator(seed=0),
            params=params,
            target=lambda t: t.user_attrs["metrics"][metric],
        )
    except (ValueError, RuntimeError):  # e.g. every trial has the same value
        return None
    fig, ax = plt.subplots(figsize=(5.5, 0.5 * len(scores) + 1.5))
    names = list(scores)[::-1]
    ax.barh(names, [scores[n] for n in names], color="#1f77b4")
    ax.set_xlabel("importance (fANOVA)")
    ax.set_title(f"what matters for {metric.replace('_', ' ')}")
    fig.tight_layout()
    return fig


def _save(fig: Figure, out: Path, name: str) -> str:
    """PNG and SVG files of a figure; returns the PNG as a data URI for the page."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    (out / f"{name}.png").write_bytes(buf.getvalue())
    fig.savefig(out / f"{name}.svg")
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def _image_uri(pixels: Any) -> str:
    import imageio.v3 as iio

    data = iio.imwrite("<bytes>", pixels, extension=".png")
    return "data:image/png;base64," + base64.b64encode(data).decode()


def build(
    study: optuna.Study,
    spec: SweepSpec,
    out: Path,
    frames: bool = True,
    progress: Progress | None = None,
) -> Path:
    """Write the report of a study into `out`; returns the HTML page's path."""
    say = progress or (lambda _msg: None)
    records = results.trials(study)
    configs = results.by_config(records)
    out.mkdir(parents=True, exist_ok=True)
    figures_dir = out / "figures"
    figures_dir.mkdir(exist_ok=True)
    metrics = metrics_of(spec, configs)
    swept = varied(configs)
    plans: list[tuple[str, dict[str, Any], Callable[[], Figure | None]]] = []
    for m in metrics:
        plans.append(
            (
                f"config_{m}",
                {"kind": "per_config", "metric": m},
                lambda m=m: config_figure(configs, m),
            )
        )
    for w in (w for w in WEIGHT_FIELDS if w in swept):
        if len({c["params"][w] for c in configs if c["params"][w] > 0}) < 2:
            continue
        for m in metrics:
            plans.append(
                (
                    f"sensitivity_{w}_{m}",
                    {"kind": "sensitivity", "metric": m, "weight": w},
                    lambda w=w, m=m: sensitivity_figure(configs, w, m),
                )
            )
    if configs:
        plans.append(
            (
                "learning_curves",
                {"kind": "learning_curves", "metric": spec.objective_metric},
                lambda: curves_figure(study, configs, spec.objective_metric),
            )
        )
    if len(swept) >= 2:
        for m in metrics:
            plans.append(
                (
                    f"importance_{m}",
                    {"kind": "importance", "metric": m, "params": swept},
                    lambda m=m: importance_figure(study, swept, m),
                )
            )
    manifest, sections = [], []
    for k, (name, info, make) in enumerate(plans, 1):
        say(f"figure {k}/{len(plans)}: {name}")
        fig = make()
        if fig is None:
            continue
        points, bars = drawn(fig.axes[0])
        uri = _save(fig, figures_dir, name)
        manifest.append(
            {
                "name": name,
                **info,
                "points": points,
                "error_bars": bars,
                "png": f"figures/{name}.png",
                "svg": f"figures/{name}.svg",
            }
        )
        sections.append(f'<figure><img src="{uri}" alt="{html.escape(name)}"></figure>')
    (out / "figures.json").write_text(json.dumps(manifest, indent=1))
    pictures = _key_frames(study, spec, configs, say) if frames else {}
    page = _page(study, spec, configs, metrics, sections, pictures, records)
    path = out / "index.html"
    path.write_text(page)
    say(f"report written to {path}")
    return path


def _key_frames(
    study: optuna.Study, spec: SweepSpec, configs: list[dict[str, Any]], say: Progress
) -> dict[str, list[str]]:
    """Start, middle and end of the first evaluation episode of one seed per configuration."""
    from sweeper.errors import SweeperError
    from sweeper.video import Policy, key_frames

    first: dict[str, Any] = {}
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        first.setdefault(t.user_attrs.get("config_id"), t)
    pictures = {}
    for k, c in enumerate(configs, 1):
        say(f"frames {k}/{len(configs)}: {label(c['params'])}")
        try:
            policy = Policy(spec, first[c["config_id"]])
        except SweeperError as exc:
            say(f"  no frames: {exc}")
            continue
        pictures[c["config_id"]] = [_image_uri(f) for f in key_frames(policy)]
    return pictures


def _page(
    study: optuna.Study,
    spec: SweepSpec,
    configs: list[dict[str, Any]],
    metrics: list[str],
    sections: list[str],
    pictures: dict[str, list[str]],
    records: list[dict[str, Any]],
) -> str:
    esc = html.escape
    states = defaultdict(int)
    for r in records:
        states[r["state"].lower()] += 1
    head = ", ".join(f"{k} {v}" for k, v in sorted(states.items()))
    rows = []
    for c in _ordered(configs):
        cells = "".join(
            f"<td>{c['metrics'][m]['mean']:.3f} ± {c['metrics'][m]['sem']:.3f}</td>"
            if m in c["metrics"]
            else "<td></td>"
            for m in metrics
        )
        imgs = "".join(
            f'<img class="frame" src="{u}" alt="frame">' for u in pictures.get(c["config_id"], [])
        )
        rows.append(
            f"<tr><td>{esc(label(c['params']))}</td><td>{c['n_seeds']}</td>{cells}"
            + (f"<td>{imgs}</td>" if pictures else "")
            + "</tr>"
        )
    header = "".join(f"<th>{esc(m.replace('_', ' '))}</th>" for m in metrics)
    frames_th = "<th>start · middle · end</th>" if pictures else ""
    decisions = study.user_attrs.get("decisions")
    trace = (
        f"<h2>Guideline decisions</h2><pre>{esc(story(decisions, spec.objective_metric))}</pre>"
        if decisions
        else ""
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{esc(study.study_name)} · reward-sweeper report</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #ccc; padding: 4px 8px; text-align: left; font-size: 14px; }}
figure {{ display: inline-block; margin: 0.5em; }}
img {{ max-width: 100%; }}
img.frame {{ width: 160px; margin-right: 2px; }}
pre {{ background: #f6f6f6; padding: 1em; }}
</style></head><body>
<h1>{esc(study.study_name)}</h1>
<p>task <b>{esc(spec.task)}</b> on model <b>{esc(model_name(spec.model))}</b>,
search {esc(spec.search)}, objective {esc(spec.objective_metric)}; trials: {esc(head)}.</p>
<h2>Figures</h2>
{"".join(sections) or "<p>no completed trials yet</p>"}
<h2>Configurations (mean ± SEM over seeds)</h2>
<table><tr><th>reward</th><th>seeds</th>{header}{frames_th}</tr>
{"".join(rows)}
</table>
{trace}
</body></html>
"""
