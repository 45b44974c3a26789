"""One of several processes sharing a study: enqueue a slice of a 400-config grid, wait until
every slice is in, then complete `--complete` trials through the driver's ask/tell path."""

import argparse
import os
import time

from sweeper.expand import expand
from sweeper.search import policy_for
from sweeper.spec import parse_spec
from sweeper.study.store import create_study, enqueue, load_study, open_storage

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
    dists = policy_for(spec).distributions()
    for _ in range(len(configs)):
        trial = study.ask(fixed_distributions=dists)
        if "config_id" not in trial.user_attrs:
            raise SystemExit(f"trial {trial.number} did not come from the queue")
        trial.set_user_attr("completed_by", os.getpid())
        study.tell(trial, value_of(trial.params))


if __name__ == "__main__":
    main()
