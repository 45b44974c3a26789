"""Bit-identical stored metrics across versions of the code: one fixed 2-trial sweep, run
through the CLI of each version given, and the metrics of each trial compared exactly.

    python benchmarks/same_metrics.py                        # this checkout: print the JSON
    python benchmarks/same_metrics.py OLD_CHECKOUT [NEW ...] # each, compared with the first

The sweep: pointing on the compact arm, distance weight 0.5 and 1 (bonus weight 8), seed 0,
8,192 PPO steps with 16 envs (evaluated every 4,096 steps), 5 evaluation episodes; a local
SQLite study and artifacts in a temporary folder. (Bonus weights alone would not tell the
trials apart: in so few steps no training episode succeeds, so both would train alike.)
Each version runs `python -m sweeper.cli submit` and `results --format json` with PYTHONPATH
set to its folder and a temporary working directory (the Ray workers get the same path), so
that neither this checkout nor an installed package stands in for it; the spec uses only
fields that every version since the CLI's `results --format json` accepts.

Output: per version, one JSON object: the folder, its commit, where `sweeper` was imported
from, and each trial's params, seed, metrics and diagnostics (floats as JSON writes them,
which round-trip exactly). With two versions or more, each later one is compared with the
first: metrics and diagnostics equal bit for bit, else the differing values (with float.hex)
and exit code 1.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import uuid
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SPEC = """\
study: same_metrics
task: pointing
model: arm
reward:
  bonus_weight: 8
  distance_kind: exponential
  distance_weight: [0.5, 1]
seeds: [0]
train: {{total_timesteps: 8192, n_envs: 16, eval_every: 4096, checkpoint_every: 8192}}
evaluation: {{episodes: 5}}
storage: sqlite:///{folder}/sweeps.db
artifacts: {folder}/runs
"""
COMPARED = ("metrics", "diagnostics")


def sweep(code: Path) -> dict[str, Any]:
    """Run the sweep with the code in `code`; its trials as the CLI's results JSON gives them."""
    env = {**os.environ, "PYTHONPATH": str(code)}
    env.setdefault("RAY_AUTH_TOKEN", uuid.uuid4().hex)  # never ~/.ray/auth_token
    with tempfile.TemporaryDirectory(prefix="same_metrics_") as tmp:
        (Path(tmp) / "sweep.yaml").write_text(SPEC.format(folder=tmp))

        def run(*args: str) -> str:
            proc = subprocess.run(
                [sys.executable, *args], cwd=tmp, env=env, capture_output=True, text=True
            )
            if proc.returncode:
                raise SystemExit(f"{code}: {' '.join(args)} failed:\n{proc.stderr[-3000:]}")
            return proc.stdout

        where = run("-c", "import sweeper; print(sweeper.__file__)").strip()
        run("-m", "sweeper.cli", "submit", "sweep.yaml", "--storage", f"sqlite:///{tmp}/sweeps.db")
        out = run(
            "-m", "sweeper.cli", "results", "same_metrics", "--format", "json",
            "--storage", f"sqlite:///{tmp}/sweeps.db",
        )  # fmt: skip
    commit = subprocess.run(
        ["git", "-C", str(code), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    trials = [
        {k: t[k] for k in ("state", "params", "seed", "config_id", *COMPARED)}
        for t in json.loads(out)["trials"]
    ]
    return {"code": str(code), "commit": commit, "sweeper": where, "trials": trials}


def differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """Every value of COMPARED that differs between two runs' trials (matched by params and
    seed), as lines; empty when they are bit-identical."""

    def by_config(run: dict[str, Any]) -> dict[str, dict[str, Any]]:
        return {json.dumps([t["params"], t["seed"]], sort_keys=True): t for t in run["trials"]}

    a, b = by_config(old), by_config(new)
    lines = [f"trial {k} only in {old['code']}" for k in a.keys() - b.keys()]
    lines += [f"trial {k} only in {new['code']}" for k in b.keys() - a.keys()]
    for key in sorted(a.keys() & b.keys()):
        for part in ("state", *COMPARED):
            x, y = a[key].get(part), b[key].get(part)
            if part == "state" or not isinstance(x, dict) or not isinstance(y, dict):
                if x != y:
                    lines.append(f"{key} {part}: {x!r} != {y!r}")
                continue
            for name in sorted(x.keys() | y.keys()):
                u, v = x.get(name), y.get(name)
                if json.dumps(u) != json.dumps(v):  # bitwise for floats (repr round-trips)
                    hexes = [float(w).hex() if isinstance(w, float) else "" for w in (u, v)]
                    lines.append(f"{key} {part}.{name}: {u!r} != {v!r} {' '.join(hexes)}")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("code", nargs="*", type=Path, help="checkouts (default: this one)")
    args = parser.parse_args()
    runs = []
    for code in args.code or [ROOT]:
        runs.append(sweep(code.resolve()))
        print(json.dumps(runs[-1], indent=1), flush=True)
    failed = False
    for run in runs[1:]:
        lines = differences(runs[0], run)
        head = f"{run['code']} ({run['commit']}) vs {runs[0]['code']} ({runs[0]['commit']})"
        print(f"{head}: {'bit-identical' if not lines else 'DIFFERENT'}")
        for line in lines:
            print(f"  {line}")
        failed |= bool(lines)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
