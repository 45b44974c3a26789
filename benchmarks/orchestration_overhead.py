"""Cost of the sweeper around a training: Ray dispatch + Optuna store, and parallel speed-up.

    python benchmarks/orchestration_overhead.py [--json]

overhead_s_per_trial: (sweep wall time) / trials - the same trial's wall time when `run_trial`
is called directly, with trainings of --short-steps steps, one at a time. Both paths are first
warmed up by one short training (in the benchmark process; in each Ray worker, through a
warm-up sweep); that one-time start-up of a sweep, with Ray's start, is sweep_start_up_s. The
direct trainings run before and after the sweep (their mean is the reference).
dispatch_store_s_per_trial: the part of the overhead outside the trainer: sweep wall time minus
the trainer's own wall time inside the workers, per trial (Ray dispatch, store, result).
speedup_2_vs_1: wall time of 2 trainings of >= 30 s run one at a time over the same 2 run two
at a time (local Ray, one CPU per trial); hardware_speedup_2_vs_1: the same two trainings
without the sweeper, in two plain processes, the machine's own ceiling; speedup_efficiency:
the first over the second within each of --rounds rounds (the plain and the swept runs
interleaved in the round), the median round's reported and each round's listed in
speedup_efficiency_rounds; the two speed-ups are their medians over the rounds.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import ray

from sweeper import driver
from sweeper.expand import expand
from sweeper.spec import parse_spec
from sweeper.study.store import load_study, open_storage
from sweeper.trial import run_trial

WARM_UP_STEPS = 2048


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


def warm_up_spec(spec_dict: dict, trials: int) -> dict:
    """A short sweep of `trials` trainings that touches every code path once (imports, model
    compilation, torch's first steps): the warm-up both the direct and the swept path get."""
    steps = WARM_UP_STEPS
    return {
        **spec_dict,
        "study": f"{spec_dict['study']}_warmup",
        "reward": {"bonus_weight": [1.0 + i for i in range(trials)]},
        "train": {"total_timesteps": steps, "eval_every": steps, "checkpoint_every": steps},
    }


def sweep_wall(spec_dict: dict, parallel: int) -> tuple[float, float]:
    """Wall seconds of a sweep from the first dispatch to the last result, after the one-time
    start-up of a sweep (Ray started, each worker warmed up by one short training), and the
    seconds that start-up took."""
    spec = parse_spec(spec_dict)
    start = time.perf_counter()
    driver.start_ray(None, spec)
    driver.submit(parse_spec(warm_up_spec(spec_dict, parallel)), max_parallel=parallel)
    start_up = time.perf_counter() - start
    start = time.perf_counter()
    final = driver.submit(spec, max_parallel=parallel)
    wall = time.perf_counter() - start
    ray.shutdown()
    assert final["complete"] == len(expand(spec)), final
    return wall, start_up


def trainer_seconds(spec_dict: dict) -> float:
    """The trainer's own wall seconds inside the workers (`wall_s` of run_trial), summed."""
    study, _ = load_study(spec_dict["study"], open_storage(spec_dict["storage"]))
    return sum(t.user_attrs["wall_s"] for t in study.get_trials() if t.state.name == "COMPLETE")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--short-steps", type=int, default=20_000)
    parser.add_argument("--trials", type=int, default=6)
    parser.add_argument("--long-steps", type=int, default=150_000)
    parser.add_argument("--rounds", type=int, default=3, help="interleaved 1-vs-2 rounds")
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error("--rounds is at least 1")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        short = parse_spec(spec_for(root, "direct", args.short_steps, 1))
        (trial,) = expand(short)
        warm = parse_spec(warm_up_spec(spec_for(root, "direct", args.short_steps, 1), 1))
        run_trial(warm, trial.reward, 0, root / "warmup")  # the same warm-up as a worker's

        def direct_trials(tag: str) -> float:
            start = time.perf_counter()
            for i in range(args.trials):
                run_trial(short, trial.reward, i, root / f"{tag}{i}")
            return (time.perf_counter() - start) / args.trials

        before = direct_trials("direct_before")
        overhead_spec = spec_for(root, "overhead", args.short_steps, args.trials)
        swept, start_up = sweep_wall(overhead_spec, 1)
        # the direct trainings before and after the sweep: drift of the machine averages out
        direct = (before + direct_trials("direct_after")) / 2
        overhead = swept / args.trials - direct
        dispatch_store = (swept - trainer_seconds(overhead_spec)) / args.trials
        long = parse_spec(spec_for(root, "raw", args.long_steps, 2))

        def jobs(tag: str) -> list[tuple]:
            return [(long, t.reward, 0, root / f"{tag}{i}") for i, t in enumerate(expand(long))]

        # sweep and plain processes interleaved, 1 at a time then 2, in each round: drift hits
        # both alike; the median round is reported (this VM's speed varies from run to run)
        rounds = []
        with ProcessPoolExecutor(2) as pool:
            for r in range(args.rounds):
                start = time.perf_counter()
                for job in jobs(f"raw_serial{r}_"):
                    pool.submit(run_trial, *job).result()
                raw_one = time.perf_counter() - start
                one, _ = sweep_wall(spec_for(root, f"serial{r}", args.long_steps, 2), 1)
                start = time.perf_counter()
                list(pool.map(run_trial, *zip(*jobs(f"raw_parallel{r}_"))))
                raw_two = time.perf_counter() - start
                two, _ = sweep_wall(spec_for(root, f"parallel{r}", args.long_steps, 2), 2)
                rounds.append((one / two, raw_one / raw_two, one / 2))
    speedup, hardware, long_trial = (statistics.median(x) for x in zip(*rounds))
    efficiencies = [s / h for s, h, _ in rounds]
    result = {
        "overhead_s_per_trial": round(overhead, 3),
        "overhead_fraction": round(overhead / direct, 4),
        "dispatch_store_s_per_trial": round(dispatch_store, 3),
        "speedup_2_vs_1": round(speedup, 3),
        "hardware_speedup_2_vs_1": round(hardware, 3),
        "speedup_efficiency": round(statistics.median(efficiencies), 3),
        "speedup_efficiency_rounds": [round(e, 3) for e in efficiencies],
        "direct_trial_s": round(direct, 2),
        "sweep_start_up_s": round(start_up, 1),
        "long_trial_s": round(long_trial, 1),
    }
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            print(f"{k:22} {v}")


if __name__ == "__main__":
    main()
