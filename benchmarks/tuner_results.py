"""The tuner benchmark's results file (`benchmarks/results/tuner_efficiency.json`): reading it,
its summary (the pooled medians the issue compares) and the README table made from it."""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any

from results_file import locked, write_whole  # beside this script

METHODS = ("guideline", "random", "tpe")
STARTS = ("no_bonus", "no_distance", "effort_dominates", "bonus_mismatched", "weak_distance")


def shown(v: int | None) -> str:
    """A count of trainings, '—' for not within the budget."""
    return "—" if v is None else str(v)


def read_results(path: Path, budget: int | None) -> dict[str, Any]:
    """The stored results (empty for a new file); refuses a file of another format, or of
    another budget than `budget` (None: any)."""
    if not path.exists():
        if budget is None:
            raise SystemExit(f"{path}: no results yet (run with --json)")
        return {"budget": budget, "tasks": {}}
    out = json.loads(path.read_text())
    if "tasks" not in out or "budget" not in out:
        raise SystemExit(f"{path}: not results of this benchmark's format; give another --out")
    if budget is not None and out["budget"] != budget:
        raise SystemExit(
            f"{path} holds results with budget {out['budget']}, this run has --budget {budget}; "
            "give the same budget or another --out"
        )
    return out


def task_entry(out: dict[str, Any], task: str, settings: dict[str, Any]) -> dict[str, Any]:
    """A task's results, made with its `settings` (steps, target, metric, episodes); refuses
    results of other steps."""
    entry = out["tasks"].setdefault(task, dict(settings))
    if entry["steps"] != settings["steps"]:
        raise SystemExit(
            f"results for {task} were measured with {entry['steps']} steps per training, this "
            f"run trains {settings['steps']}; give the same --steps or another --out"
        )
    return entry


def stored(out: dict[str, Any], unit: Any) -> bool:
    """Whether the results hold `unit` (a guideline start, or a repetition of random/TPE)."""
    entry = out["tasks"].get(unit.task, {}).get(unit.method, {})
    if unit.method == "guideline":
        return unit.key in entry.get("starts", {})
    return int(unit.key) in entry.get("seeds", [])


def record(out: dict[str, Any], unit: Any, result: dict[str, Any], settings: dict) -> None:
    """Put a finished unit into the results `out` and update the summary."""
    entry = task_entry(out, unit.task, settings)
    if unit.method == "guideline":
        g = entry.setdefault("guideline", {"starts": {}, "traces": {}, "rewards": {}})
        g["starts"][unit.key] = result["trainings"]
        g["traces"][unit.key] = result["trace"]
        g["rewards"][unit.key] = result["reward"]
    else:
        m = entry.setdefault(unit.method, {"trainings": [], "seeds": []})
        by_seed = dict(zip(m["seeds"], m["trainings"]))
        by_seed[int(unit.key)] = result["trainings"]
        m["seeds"] = sorted(by_seed)
        m["trainings"] = [by_seed[s] for s in m["seeds"]]
    out["summary"] = summary(out)


def merge(path: Path, budget: int, unit: Any, result: dict[str, Any], settings: dict) -> None:
    """Add a finished unit to the results file: under its lock, replaced in one step."""
    with locked(path):
        out = read_results(path, budget)
        record(out, unit, result, settings)
        write_whole(path, json.dumps(out, indent=1) + "\n")


def sample_success(entry: dict[str, Any], miss: int) -> float | None:
    """The share of random search's trainings (samples of the paper's whole space) that reach
    the target: its successes over every training it ran (a miss ran budget = miss - 1), the
    estimate of a geometric distribution's p. None before any random run."""
    counts = entry.get("random", {}).get("trainings", [])
    if not counts:
        return None
    trained = sum(miss - 1 if v is None else v for v in counts)
    return round(sum(v is not None for v in counts) / trained, 3)


def summary(out: dict[str, Any]) -> dict[str, Any]:
    """Pooled medians over every (task, start) and (task, repetition), a miss counting as
    budget + 1, the guideline's share of starts that succeeded, and the issue's two checks."""
    miss = out["budget"] + 1
    pooled: dict[str, list[int | None]] = {m: [] for m in METHODS}
    for entry in out["tasks"].values():
        pooled["guideline"] += list(entry.get("guideline", {}).get("starts", {}).values())
        for m in ("random", "tpe"):
            pooled[m] += entry.get(m, {}).get("trainings", [])
    s: dict[str, Any] = {"miss_counts_as": miss}
    for m, values in pooled.items():
        if values:
            s[m] = {
                "median": statistics.median(miss if v is None else v for v in values),
                "runs": len(values),
                "succeeded": sum(v is not None for v in values),
            }
    s["random_success_per_training"] = {
        task: p
        for task, entry in out["tasks"].items()
        if (p := sample_success(entry, miss)) is not None
    }
    g = s.get("guideline")
    if g:
        g["success_share"] = round(g["succeeded"] / g["runs"], 3)
        s["guideline_succeeds_from_90_percent"] = g["success_share"] >= 0.9
        for m in ("random", "tpe"):
            if m in s:
                s[f"guideline_at_most_half_of_{m}"] = g["median"] <= s[m]["median"] / 2
    return s


def table(out: dict[str, Any]) -> str:
    """The README table: a row per start of the guideline tuner (then random and TPE search),
    a column per task; the pooled medians below it."""
    b, tasks = out["budget"], out["tasks"]

    def listed(counts: list[int | None]) -> str:
        if not counts:
            return ""
        med = statistics.median(b + 1 if v is None else v for v in counts)
        return f"{', '.join(shown(v) for v in counts)} (median {med:g})"

    def head(task: str, e: dict[str, Any]) -> str:
        target = f"{e['metric'].replace('_', ' ')} >= {e['target']:g}"
        n = e["steps"]
        steps = f"{n / 1e6:g}M" if n >= 1_000_000 else f"{n / 1000:g}k"
        return f"{task.replace('_', ' ')} ({target}, {steps} steps)"

    rows = [
        "| guideline tuner from | " + " | ".join(head(t, e) for t, e in tasks.items()) + " |",
        "| --- |" + " --- |" * len(tasks),
    ]
    for start in STARTS:
        cells = [e.get("guideline", {}).get("starts", {}) for e in tasks.values()]
        if any(start in c for c in cells):
            rows.append(
                f"| {start} | "
                + " | ".join(shown(c[start]) if start in c else "" for c in cells)
                + " |"
            )
    for m, label in (("random", "random search"), ("tpe", "TPE")):
        cells = [e.get(m, {}).get("trainings", []) for e in tasks.values()]
        if any(cells):
            rows.append(f"| {label} | " + " | ".join(listed(c) for c in cells) + " |")
    s = summary(out)
    notes = [f"Trainings to the target; — = not within the budget of {b} (counted as {b + 1})."]
    if "guideline" in s:
        g = s["guideline"]
        line = (
            f"Pooled medians: guideline {g['median']:g} over {g['runs']} starts "
            f"({g['succeeded']} of {g['runs']} within the budget)"
        )
        for m in ("random", "tpe"):
            if m in s:
                line += f", {m} {s[m]['median']:g} over {s[m]['runs']} runs"
        notes.append(line + ".")
    shares = s.get("random_success_per_training", {})
    if shares:
        listed_shares = ", ".join(f"{t.replace('_', ' ')} {p:g}" for t, p in shares.items())
        notes.append(
            f"Share of random search's trainings that reached the target: {listed_shares}."
        )
    return "\n".join([*rows, "", *notes])
