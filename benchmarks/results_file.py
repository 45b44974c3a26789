"""The benchmarks' results files: changed under a lock (invocations side by side merge) and
replaced in one step (a crash never leaves half a file)."""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Callable, Hashable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


@contextmanager
def locked(path: Path) -> Iterator[None]:
    """Hold `path`'s lock (a `.lock` file beside it) while the block reads and writes it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield


def write_whole(path: Path, text: str) -> None:
    """Replace `path` by `text` in one step."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def read_lines(path: Path) -> list[dict[str, Any]]:
    """The lines of a JSON-lines results file ([] when there is none yet)."""
    return [json.loads(s) for s in path.read_text().splitlines() if s] if path.exists() else []


def replace_lines(
    path: Path,
    lines: list[dict[str, Any]],
    key: Callable[[dict[str, Any]], Hashable],
    order: Callable[[dict[str, Any]], Any] | None = None,
) -> None:
    """Store `lines` in a JSON-lines file in place of its lines of the same `key`, keeping the
    others (sorted by `order` when given)."""
    with locked(path):
        new = {key(line) for line in lines}
        kept = [line for line in read_lines(path) if key(line) not in new] + lines
        if order is not None:
            kept.sort(key=order)
        write_whole(path, "".join(json.dumps(line) + "\n" for line in kept))


def merge_runs(
    path: Path,
    entry: str,
    runs: list[dict[str, Any]],
    summarize: Callable[[str, list[dict[str, Any]]], dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """Add runs (one per seed) to `entry` of a JSON results file, a seed run again replacing
    its earlier run, with `summarize(entry, runs)`'s fields beside them; the whole file after."""
    with locked(path):
        out = json.loads(path.read_text()) if path.exists() else {}
        by_seed = {r["seed"]: r for r in out.get(entry, {}).get("runs", [])}
        by_seed.update({r["seed"]: r for r in runs})
        merged = [by_seed[s] for s in sorted(by_seed)]
        out[entry] = {"runs": merged, **(summarize(entry, merged) if summarize else {})}
        write_whole(path, json.dumps(out) + "\n")
    return out
