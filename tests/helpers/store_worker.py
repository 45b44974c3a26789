"""One of several processes sharing a study: enqueue a slice of a 400-config grid, wait until
every slice is in, then claim and complete trials through the driver's own path (a lease's
claim, `record_result`) until none is waiting."""

import argparse
import os
import time

from sweeper.driver import record_result
from sweeper.expand import expand
from sweeper.search import policy_for
from sweeper.spec import parse_spec
from sweeper.study.lease import Lease
from sweeper.study.store import create_study, enqueue, load_study, open_storage
from tests.helpers.made_study import made_result

N_CONFIGS = 400


def spec_for(study: str) -> dict:
    return {
        "study": study,
        "task": "pointing",
        "reward": {"bonus_weight": [float(i) for i in range(N_CONFIGS)]},
        "seeds": [0],
    }


def value_of(params: dict) -> float:
    return params["bonus_weight"] * 2.0 + 1.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("study")
    ap.add_argument("--index", type=int, required=True)
    ap.add_argument("--of", type=int, required=True)
    args = ap.parse_args()
    spec = parse_spec(spec_for(args.study))
    storage = open_storage(args.url)
    if args.index == 0:
        create_study(spec, storage, policy_for(spec).sampler())
    while True:
        try:
            study, _ = load_study(args.study, storage)
            break
        except Exception:
            time.sleep(0.1)
    configs = expand(spec)[args.index :: args.of]
    enqueue(study, configs)
    while len(study.get_trials(deepcopy=False)) < N_CONFIGS:
        time.sleep(0.2)
    lease = Lease(study)
    while (claimed := lease.claim()) is not None:
        if "config_id" not in claimed.attrs:
            raise SystemExit(f"trial {claimed.number} did not come from the queue")
        result = made_result({"success_rate": value_of(claimed.attrs["reward"])}, "success_rate")
        sent = {"state": "complete", "result": result}
        if not record_result(study, spec, claimed, sent, f"{os.getpid()}"):
            raise SystemExit(f"trial {claimed.number} was finished by another process")
        lease.release(claimed.trial_id)


if __name__ == "__main__":
    main()
