"""The paper's reward tables on each model, run as a user runs them and collected in one file.

    python benchmarks/paper_tables.py [--run] [--models arm mobl26] [--tasks T ...]
        [--storage URL] [--json]
    python benchmarks/paper_tables.py --findings

Each table is a ready study, `studies/paper_<model>_<task>.yaml` (2 seeds, one budget and the
model's PPO defaults for all its configurations). `--run` submits the selected tables one after
the other with `sweeper submit` (two trials at a time); the same command again continues each
study where a crash or the end of a session left it (finished trials never run again). Then,
with or without `--run`, every table whose study exists is collected: per configuration, the
mean and standard error over its completed seeds of the table's metric (success rate; time
inside the target for tracking; the CER of two-hand phrase typing) at the study's budget, one
JSON object per line of `benchmarks/results/paper_tables.json`:
{"model", "task", "reward": {the five reward fields}, "seeds", "steps", "metric", "mean", "sem"}.
`--findings` prints the README's table of the paper's findings per model from that file.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

from results_file import read_lines, replace_lines  # beside this script

ROOT = Path(__file__).resolve().parent
REPO = ROOT.parent
STUDIES = REPO / "studies"
RESULTS = ROOT / "results" / "paper_tables.json"
# the tables' studies, committed beside their results: every trial stays queryable with
# `sweeper results`, and a table a session did not finish continues in the next one
STORAGE = f"sqlite:///{ROOT / 'results' / 'paper_tables.db'}"
MODELS = ("arm", "mobl26")
TASKS = ("pointing", "choice_reaction", "tracking", "remote_control", "typing")
METRIC = {"tracking": "time_inside", "typing": "cer"}  # success_rate elsewhere


def study_file(model: str, task: str) -> Path:
    return STUDIES / f"paper_{model}_{task}.yaml"


def submit(path: Path, storage: str) -> None:
    """`sweeper submit` of one table (a rerun continues the stored study)."""
    command = [sys.executable, "-m", "sweeper.cli", "submit", str(path), "--storage", storage]
    subprocess.run([*command, "--max-parallel", "2"], check=True, cwd=REPO)


def table_lines(path: Path, storage: Any) -> list[dict[str, Any]]:
    """One line per configuration of the table's study in the opened `storage` with a
    completed seed ([] when the study does not exist yet)."""
    from sweeper.results import mean_sem
    from sweeper.spec import load_spec
    from sweeper.study.records import records
    from sweeper.study.store import load_study, study_exists

    spec = load_spec(path)
    if not study_exists(storage, spec.study):
        return []
    study, _ = load_study(spec.study, storage)
    metric = METRIC.get(spec.task, "success_rate")
    done: dict[str, list[dict[str, Any]]] = {}
    for r in records(study):
        if r["state"] == "COMPLETE" and metric in r["metrics"]:
            done.setdefault(r["config_id"], []).append(r)
    lines = []
    for rows in done.values():
        rows.sort(key=lambda r: r["seed"])
        stats = mean_sem([r["metrics"][metric] for r in rows])
        lines.append(
            {
                "model": spec.model,
                "task": spec.task,
                "reward": rows[0]["params"],
                "seeds": [r["seed"] for r in rows],
                "steps": spec.train.total_timesteps,
                "metric": metric,
                **stats,
            }
        )
    return lines


# the paper's findings without effort (its Section 5): (task, finding, the paper's number, the
# reward fields selecting the configurations that show it, the fields naming each of them)
DISTANCE_ONLY, BONUS_ONLY, KIND = {"bonus_weight": 0}, {"distance_weight": 0}, ("distance_kind",)


def both(bonus: float) -> dict[str, float]:
    """Distance (weight 1, any kind) + the bonus `bonus`."""
    return {"bonus_weight": bonus, "distance_weight": 1}


FINDINGS: list[tuple[str, str, str, dict[str, float], tuple[str, ...]]] = [
    ("pointing", "distance + bonus 8 succeeds", ">= 0.9", both(8), KIND),
    ("pointing", "distance alone hovers at the target", "< 0.25", DISTANCE_ONLY, KIND),
    ("pointing", "bonus 8 alone reaches near targets only", "< 0.25", BONUS_ONLY, ()),
    ("choice_reaction", "distance + bonus 8 succeeds", "near 1", both(8), KIND),
    ("choice_reaction", "distance alone touches from the side", "< 0.25", DISTANCE_ONLY, KIND),
    ("choice_reaction", "bonus 8 alone presses one button", "< 0.25", BONUS_ONLY, ()),
    ("tracking", "bonus 8 tracks worse than 0 or 0.5", "8 < 0, 0.5", {}, ("bonus_weight",)),
    ("remote_control", "distance + bonus 1 succeeds", "1.0", both(1), ()),
    ("remote_control", "distance alone fails to steer", "0.4", DISTANCE_ONLY, ()),
    ("remote_control", "bonus 1 alone does not move", "0.0", BONUS_ONLY, ()),
    ("typing", "distance + bonus 30 types (CER)", "<= 0.10", both(30), ()),
    ("typing", "distance alone presses from below (CER)", "> 0.75", DISTANCE_ONLY, ()),
    ("typing", "bonus 30 alone moves at random (CER)", "> 0.75", BONUS_ONLY, ()),
]
SHORT = {"absolute": "abs", "squared": "sq", "exponential": "exp"}


def label(field: str, value: Any) -> str:
    """A reward field's value as a table cell names it: "exp", "bonus 0.5"."""
    return SHORT[value] if field == "distance_kind" else f"{field.split('_')[0]} {value:g}"


def finding_cell(
    lines: list[dict[str, Any]], model: str, task: str, select: dict, names: tuple[str, ...]
) -> str:
    """The selected configurations' means ± standard errors on one model, each named by its
    `names` fields, with the seeds ("not run yet" without a line)."""
    chosen = [
        line
        for line in lines
        if (line["model"], line["task"]) == (model, task)
        and all(line["reward"][k] == v for k, v in select.items())
    ]
    if not chosen:
        return "not run yet"
    values = []
    for line in chosen:
        name = " ".join(label(k, line["reward"][k]) for k in names)
        sem = "" if line["sem"] is None else f" ± {line['sem']:.2f}"
        values.append(f"{name} {line['mean']:.2f}{sem}".strip())
    seeds = sorted({len(line["seeds"]) for line in chosen})
    noun = "seed" if seeds == [1] else "seeds"
    return f"{', '.join(values)} ({'-'.join(map(str, seeds))} {noun})"


def findings_table(lines: list[dict[str, Any]]) -> str:
    """Markdown: finding | the paper | one column per model."""
    rows = [
        "| finding | the paper | " + " | ".join(f"`{m}`" for m in MODELS) + " |",
        "| --- | --- | " + " | ".join("---" for _ in MODELS) + " |",
    ]
    for task, finding, paper, select, names in FINDINGS:
        cells = [finding_cell(lines, m, task, select, names) for m in MODELS]
        rows.append(
            f"| {task.replace('_', ' ')}: {finding} | {paper} | " + " | ".join(cells) + " |"
        )
    return "\n".join(rows)


def key(line: dict[str, Any]) -> tuple[str, str, str]:
    return (line["model"], line["task"], json.dumps(line["reward"], sort_keys=True))


def merge(path: Path, lines: list[dict[str, Any]]) -> None:
    """Replace the lines of the same (model, task, reward), keep the others (tables collected
    from another storage), in the order of the models and tasks."""

    def order(x: dict[str, Any]) -> tuple:
        return (MODELS.index(x["model"]), TASKS.index(x["task"]), key(x)[2])

    replace_lines(path, lines, key, order)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="submit (or continue) each table")
    parser.add_argument("--models", nargs="+", choices=MODELS, default=list(MODELS))
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS))
    parser.add_argument("--storage", default=STORAGE, help="where the tables' studies are")
    parser.add_argument("--json", action="store_true", help="print the lines")
    parser.add_argument(
        "--findings", action="store_true", help="print the findings table from the results"
    )
    args = parser.parse_args()
    if args.findings:
        print(findings_table(read_lines(RESULTS)))
        return
    tables = [(m, t) for m in args.models for t in args.tasks]
    if args.run:
        for model, task in tables:
            submit(study_file(model, task), args.storage)
    from sweeper.study.storage import open_storage

    storage = open_storage(args.storage)  # opened once for all tables
    # every table of the storage: the selection only chooses what runs
    lines = [
        line for m in MODELS for t in TASKS for line in table_lines(study_file(m, t), storage)
    ]
    merge(RESULTS, lines)
    for line in lines:
        if args.json:
            print(json.dumps(line))
        else:
            sem = "—" if line["sem"] is None else f"{line['sem']:.3f}"
            reward = ", ".join(f"{k}={v}" for k, v in line["reward"].items())
            print(
                f"{line['model']:7} {line['task']:15} {reward}: {line['metric']} "
                f"{line['mean']:.3f} ± {sem} (seeds {line['seeds']})"
            )


if __name__ == "__main__":
    main()
