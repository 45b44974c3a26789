"""Cost of the sweeper around a training: Ray dispatch + Optuna store, and parallel speed-up.

    python benchmarks/orchestration_overhead.py [--json]

overhead_s_per_trial: (sweep wall time after Ray started) / trials - the same trial's wall time
when `run_trial` is called directly, with trainings of --short-steps steps, one at a time.
speedup_2_vs_1: wall time of 2 trainings of >= 30 s run one at a time over the same 2 run two
at a time (local Ray, one CPU per trial); hardware_speedup_2_vs_1: the same two trainings
without the sweeper, in two plain processes, the machine's own ceiling.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import ray

from sweeper import driver
from sweeper.expand import expand
from sweeper.spec import parse_spec
from sweeper.trial import run_trial


def spec_for(root: Path, study: str, steps: int, configs: int) -> dict:
    return {
        "study": study,
        "task": "pointing",
        "reward": {"bonus_weight": [8.0 + i for i in range(configs)]},
        "train": {"total_timesteps": steps, "eval_every": steps, "checkpoint_every": steps},
        "evaluation": {"episodes": 1},
        "storage": f"sqlite:///{root / 'bench.db'}",
        "artifacts": str(root / "runs"),
    }


def sweep_wall(spec_dict: dict, parallel: int) -> float:
    """Wall seconds of a sweep, after Ray started and its workers imported the trainer (the
    one-time start-up of a sweep), from the first dispatch to the last result."""
    spec = parse_spec(spec_dict)
    driver.start_ray(None, spec)
    driver.warm_workers(parallel, 1.0)
    start = time.perf_counter()
    final = driver.submit(spec, max_parallel=parallel)
    wall = time.perf_counter() - start
    ray.shutdown()
    assert final["complete"] == len(expand(spec)), final
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--short-steps", type=int, default=20_000)
    parser.add_argument("--trials", type=int, default=6)
    parser.add_argument("--long-steps", type=int, default=150_000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        short = parse_spec(spec_for(root, "direct", args.short_steps, 1))
        (trial,) = expand(short)
        run_trial(short, trial.reward, 0, root / "warmup")  # imports and caches warm
        start = time.perf_counter()
        for i in range(args.trials):
            run_trial(short, trial.reward, i, root / f"direct{i}")
        direct = (time.perf_counter() - start) / args.trials
        swept = sweep_wall(spec_for(root, "overhead", args.short_steps, args.trials), 1)
        overhead = swept / args.trials - direct
        one = sweep_wall(spec_for(root, "serial", args.long_steps, 2), 1)
        two = sweep_wall(spec_for(root, "parallel", args.long_steps, 2), 2)
        long = parse_spec(spec_for(root, "raw", args.long_steps, 2))

        def jobs(tag: str) -> list[tuple]:
            return [(long, t.reward, 0, root / f"{tag}{i}") for i, t in enumerate(expand(long))]

        with ProcessPoolExecutor(2) as pool:
            start = time.perf_counter()
            for job in jobs("raw_serial"):
                pool.submit(run_trial, *job).result()
            raw_one = time.perf_counter() - start
            start = time.perf_counter()
            list(pool.map(run_trial, *zip(*jobs("raw_parallel"))))
            raw_two = time.perf_counter() - start
    result = {
        "overhead_s_per_trial": round(overhead, 3),
        "overhead_fraction": round(overhead / direct, 4),
        "speedup_2_vs_1": round(one / two, 3),
        "hardware_speedup_2_vs_1": round(raw_one / raw_two, 3),
        "direct_trial_s": round(direct, 2),
        "long_trial_s": round(one / 2, 1),
    }
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            print(f"{k:22} {v}")


if __name__ == "__main__":
    main()
