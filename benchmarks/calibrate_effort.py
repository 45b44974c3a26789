"""Calibrate a model's effort coefficients to the paper's break weights (`envs/calibration.py`).

    python benchmarks/calibrate_effort.py [--model arm] [--efforts dc,jac,ctc,ejk]
        [--steps N] [--start dc=W,...] [--seed 0] [--workers 2] [--json]

For each effort model: PPO trainings on pointing (bonus 8 + exponential distance 1 + the effort
term under the model's coefficients now; `--steps` defaults to the model's sensitivity budget,
`effort_sensitivity.STEPS`) at weights that `envs.calibration.next_weight` picks, starting at
the paper's break weight (or `--start`'s weight: a guess from a similar model saves trainings,
the result does not depend on it), until a working and a failing weight lie a factor 2 apart.
One training per effort model at a time; a worker left free trains the weight after one in
flight, assuming the search's trend goes on (`envs.calibration.speculate`).
Finished trainings are kept in `benchmarks/results/calibrate_effort_runs.json` and reused when
the script is started again under the same coefficients and PPO defaults. Prints, and merges
into `benchmarks/results/calibrate_effort.json`, one line per model, PPO defaults and
coefficients it started from: the success per weight, the break weights, and the coefficients
to give the model (`ArmModel.effort`) so that its break weights become the paper's. Run again
on a calibrated model (after its PPO defaults changed, say), it checks the calibration: break
weights within a factor 2 of the paper's keep it; the line's coefficients otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

os.environ.setdefault("OMP_NUM_THREADS", "1")

from effort_sensitivity import (  # noqa: E402
    RESULTS,
    coefficients_in_use,
    default_steps,
    run_one,
    store,
    stored_runs,
)

from envs.calibration import (  # noqa: E402
    PAPER_BREAK_WEIGHT,
    break_weight,
    calibrate,
    next_weight,
    speculate,
)

TASK = "pointing"
RUNS = RESULTS / "calibrate_effort_runs.json"


def successes(
    runs: list[dict], model: str, effort: str, seed: int, steps: int, coefficients: dict
) -> dict[float, float]:
    """weight -> success of the kept trainings of this search (under the model's PPO defaults
    now)."""
    from sweeper.trial import model_defaults

    search = (model, effort, seed, steps, coefficients, model_defaults(model))
    fields = ("model", "effort", "seed", "steps", "coefficients", "defaults")
    return {
        float(r["weight"]): r["success"] for r in runs if tuple(r[f] for f in fields) == search
    }


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="arm")
    parser.add_argument("--efforts", default="dc,jac,ctc,ejk")
    parser.add_argument("--steps", type=int, help="steps per training (default: per model, STEPS)")
    parser.add_argument(
        "--start", default="", help="first weight per effort model, e.g. dc=0.5,jac=0.25"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    args.steps = args.steps or default_steps(args.model)
    try:
        args.start = {k: float(v) for k, v in (x.split("=") for x in args.start.split(",") if x)}
    except ValueError:
        parser.error(f"--start {args.start!r}: write effort=weight pairs, e.g. dc=0.5,jac=0.25")
    unknown = sorted(set(args.start) - set(args.efforts.split(",")))
    if unknown or any(w <= 0 for w in args.start.values()):
        parser.error(
            f"--start: {unknown or args.start} — name effort models of --efforts, each "
            "with a weight > 0"
        )
    return args


def main() -> None:
    args = parse_args()
    from envs.models import BUILTIN
    from envs.rewards import AUTHORS_EFFORT
    from sweeper.trial import model_defaults

    efforts = args.efforts.split(",")
    in_use = coefficients_in_use(args.model, efforts)
    table = {
        e: successes(stored_runs(RUNS), args.model, e, args.seed, args.steps, in_use[e])
        for e in efforts
    }
    start = {e: args.start.get(e, PAPER_BREAK_WEIGHT[e]) for e in efforts}
    running: dict = {}  # future -> (effort model, weight)

    def plan(effort: str) -> float | None:
        """The next weight to train for `effort`, past those in flight (speculate), or None."""
        pending = [w for e, w in running.values() if e == effort]
        assumed = speculate(table[effort], pending)
        if assumed is None:
            return None
        try:
            weight = next_weight(assumed, start[effort])
        except ValueError as error:
            if pending:  # a speculation past the search's range: wait for the results
                return None
            raise SystemExit(f"calibrate_effort: {effort}: {error} (more --steps?)") from error
        return None if weight is None or round(weight, 4) in pending else round(weight, 4)

    with ProcessPoolExecutor(args.workers) as pool:
        while True:
            while len(running) < args.workers:  # fewest in flight first, then speculate
                in_flight = [e for e, _ in running.values()]
                plans = ((e, plan(e)) for e in sorted(efforts, key=in_flight.count))
                effort, weight = next(((e, w) for e, w in plans if w is not None), (None, None))
                if weight is None:
                    break
                job = (args.model, TASK, effort, weight, args.seed, args.steps)
                running[pool.submit(run_one, *job)] = (effort, weight)
            if not running:
                break
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                run = future.result()
                store(run, RUNS)
                del running[future]
                table[run["effort"]][float(run["weight"])] = run["success"]
                print(
                    f"# {run['effort']} weight {run['weight']:g}: success {run['success']:.2f}",
                    flush=True,
                )
    breaks = {e: break_weight(table[e]) for e in efforts}
    base = BUILTIN[args.model]().effort or AUTHORS_EFFORT
    calibrated = calibrate(base, breaks).to_dict()
    line = {
        "model": args.model,
        "task": TASK,
        "steps": args.steps,
        "seed": args.seed,
        "defaults": model_defaults(args.model),
        "success": {e: {f"{w:g}": s for w, s in sorted(table[e].items())} for e in efforts},
        "break_weight": {e: round(b, 3) for e, b in breaks.items()},
        "paper_break_weight": {e: round(PAPER_BREAK_WEIGHT[e], 3) for e in efforts},
        "coefficients_used": base.to_dict(),
        "coefficients": {k: float(f"{v:.4g}") for k, v in calibrated.items()},
    }
    path = RESULTS / "calibrate_effort.json"
    lines = path.read_text().splitlines() if path.exists() else []
    same = ("model", "defaults", "coefficients_used")  # a check under other defaults: a line
    lines = [x for x in lines if [json.loads(x)[k] for k in same] != [line[k] for k in same]]
    lines.append(json.dumps(line))
    path.write_text("\n".join(lines) + "\n")
    if args.json:
        print(json.dumps(line))
        return
    for effort in efforts:
        paper = PAPER_BREAK_WEIGHT[effort]
        print(f"{effort}: break weight {breaks[effort]:.3g} (paper {paper:.3g})")
    for name, value in line["coefficients"].items():
        print(f"  {name:12} {value:.4g}")


if __name__ == "__main__":
    main()
