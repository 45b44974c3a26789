"""`sweeper report`: the paper's figures, the config table and the decision trace of a study.

The page is one self-contained HTML file (figures embedded as data URIs), rendered from the
Jinja2 template templates/report.html.j2, beside PNG and SVG copies of every figure and
`figures.json`, a manifest that says what each figure shows and how many points and error bars
it draws (read off the drawn figure, not its input).
"""

from __future__ import annotations

import base64
import json
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

from jinja2 import Environment, PackageLoader, StrictUndefined
from matplotlib.figure import Figure

from envs.rewards import WEIGHT_FIELDS
from sweeper import results
from sweeper.figures import (
    config_figure,
    curves_figure,
    drawn,
    importance_figure,
    label,
    ordered,
    save,
    sensitivity_figure,
    varied,
)
from sweeper.guideline import GuidelineParams, story
from sweeper.spec import SweepSpec
from sweeper.study.store import Study, trials

Progress = Callable[[str], None]
TEMPLATES = Environment(
    loader=PackageLoader("sweeper", "templates"),
    autoescape=True,
    undefined=StrictUndefined,
    keep_trailing_newline=True,
)


def metrics_of(spec: SweepSpec, configs: list[dict[str, Any]]) -> list[str]:
    """The metrics to plot: the task's paper metrics, or the objective and what else exists."""
    present = [m for m in configs[0]["metrics"]] if configs else []
    decl = spec.declaration
    wanted = decl.report_metrics if decl else (spec.objective_metric, *present)
    return [m for m in dict.fromkeys(wanted) if m in present]


def model_name(model: str | dict[str, Any]) -> str:
    """A built-in model's name, or a user model's file (`{xml: ...}`)."""
    return model if isinstance(model, str) else str(model.get("xml", model))


def _image_uri(pixels: Any) -> str:
    import imageio.v3 as iio

    data = iio.imwrite("<bytes>", pixels, extension=".png")
    return "data:image/png;base64," + base64.b64encode(data).decode()


Plan = tuple[str, dict[str, Any], Callable[[], "Figure | None"]]
"""A figure to draw: its name, what figures.json says of it, and how to draw it."""


def _plans(study: Study, spec: SweepSpec, configs: list[dict[str, Any]]) -> list[Plan]:
    """The figures a study calls for, from what it varies."""
    metrics, swept = metrics_of(spec, configs), varied(configs)
    plans: list[Plan] = [
        (f"config_{m}", {"kind": "per_config", "metric": m}, lambda m=m: config_figure(configs, m))
        for m in metrics
    ]
    for w in (w for w in WEIGHT_FIELDS if w in swept):
        if len({c["params"][w] for c in configs if c["params"][w] > 0}) < 2:
            continue
        plans += [
            (
                f"sensitivity_{w}_{m}",
                {"kind": "sensitivity", "metric": m, "weight": w},
                lambda w=w, m=m: sensitivity_figure(configs, w, m),
            )
            for m in metrics
        ]
    if configs:
        objective = spec.objective_metric
        plans.append(
            (
                "learning_curves",
                {"kind": "learning_curves", "metric": objective},
                lambda: curves_figure(study, configs, objective),
            )
        )
    if len(swept) >= 2:
        plans += [
            (
                f"importance_{m}",
                {"kind": "importance", "metric": m, "params": swept},
                lambda m=m: importance_figure(study, swept, m),
            )
            for m in metrics
        ]
    return plans


def _draw(plans: list[Plan], out: Path, say: Progress) -> list[dict[str, str]]:
    """Draw and save each planned figure, write figures.json; the page's (name, uri) list."""
    manifest, figures = [], []
    for k, (name, info, make) in enumerate(plans, 1):
        say(f"figure {k}/{len(plans)}: {name}")
        fig = make()
        if fig is None:
            continue
        points, bars = drawn(fig.axes[0])
        uri = save(fig, out / "figures", name)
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
        figures.append({"name": name, "uri": uri})
    (out / "figures.json").write_text(json.dumps(manifest, indent=1))
    return figures


def build(
    study: Study,
    spec: SweepSpec,
    out: Path,
    frames: bool = True,
    progress: Progress | None = None,
) -> Path:
    """Write the report of a study into `out`; returns the HTML page's path."""
    say = progress or (lambda _msg: None)
    records = results.trials(study)
    configs = results.by_config(records)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    figures = _draw(_plans(study, spec, configs), out, say)
    pictures = _key_frames(study, spec, configs, say) if frames else {}
    page = _page(study, spec, configs, figures, pictures, records)
    path = out / "index.html"
    path.write_text(page)
    say(f"report written to {path}")
    return path


def _key_frames(
    study: Study, spec: SweepSpec, configs: list[dict[str, Any]], say: Progress
) -> dict[str, list[str]]:
    """Start, middle and end of the first evaluation episode of one seed per configuration."""
    from sweeper.errors import SweeperError
    from sweeper.video import Policy, key_frames

    first: dict[str, Any] = {}
    for t in trials(study, ("COMPLETE",)):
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
    study: Study,
    spec: SweepSpec,
    configs: list[dict[str, Any]],
    figures: list[dict[str, str]],
    pictures: dict[str, list[str]],
    records: list[dict[str, Any]],
) -> str:
    """The page from templates/report.html.j2 (every value escaped by the template)."""
    metrics = metrics_of(spec, configs)
    states: dict[str, int] = defaultdict(int)
    for r in records:
        states[r["state"].lower()] += 1
    rows = [
        {
            "label": label(c["params"]),
            "seeds": c["n_seeds"],
            "cells": [c["metrics"].get(m) for m in metrics],
            "frames": pictures.get(c["config_id"], []),
        }
        for c in ordered(configs)
    ]
    decisions = study.user_attrs.get("decisions")
    params = GuidelineParams(**spec.guideline.params)
    return TEMPLATES.get_template("report.html.j2").render(
        study=study.study_name,
        task=spec.task,
        model=model_name(spec.model),
        search=spec.search,
        objective=spec.objective_metric,
        states=sorted(states.items()),
        figures=figures,
        metrics=metrics,
        rows=rows,
        frames=bool(pictures),
        trace=story(decisions, spec.objective_metric, params) if decisions else None,
    )
