"""The study store: one Optuna study per sweep on RDB storage (SQLite file or PostgreSQL).

With `sql` (the queries), `lease` (claims and heartbeats) and `records` (trial records) of this
package this is the only code that touches Optuna's studies and trials: trial identity
(config_id, seed), states, enqueue, artifacts. The spec is saved with the study, so everything
later (resume, status, results) needs only the study name and the storage URL.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import optuna
from optuna.distributions import (
    BaseDistribution,
    CategoricalDistribution,
    FloatDistribution,
    IntDistribution,
)
from optuna.trial import FrozenTrial, TrialState

from envs.rewards import NAME_FIELDS, WEIGHT_FIELDS
from sweeper.errors import StoreError
from sweeper.expand import TrialConfig
from sweeper.spec import SweepSpec, parse_spec
from sweeper.study import sql
from sweeper.study.storage import RetryingStorage, open_storage, redact, transient_retry

optuna.logging.set_verbosity(optuna.logging.WARNING)

Study = optuna.Study  # what other modules annotate a study with
StoredTrial = FrozenTrial  # a trial as read from the store
Sampler = optuna.samplers.BaseSampler
Distributions = dict[str, BaseDistribution]  # a trial's params and their distributions
WIDE = FloatDistribution(0.0, 1e9)
# the params of an enqueued (grid or guideline) trial
QUEUED: Distributions = {
    **{f: WIDE for f in WEIGHT_FIELDS},
    **{f: CategoricalDistribution(names) for f, names in NAME_FIELDS.items()},
    "seed": IntDistribution(-(2**31), 2**31),
}
Reporter = Callable[[int, float], bool]  # (step, value) -> whether to prune
SPEC_WAIT_S = 10.0  # how long a loader waits for the spec of a study created a moment ago


@dataclass
class _Opened:
    """What the store knows of a study it opened: its storage (Optuna has no public accessor)
    and, once looked up, its id."""

    storage: RetryingStorage
    study_id: int | None = None


_OPENED: weakref.WeakKeyDictionary[optuna.Study, _Opened] = weakref.WeakKeyDictionary()


def _opened(study: optuna.Study, storage: RetryingStorage) -> optuna.Study:
    _OPENED[study] = _Opened(storage)
    return study


def pruner_for(spec: SweepSpec) -> optuna.pruners.BasePruner:
    if spec.pruner == "median":
        return optuna.pruners.MedianPruner(n_startup_trials=2)
    if spec.pruner == "hyperband":
        return optuna.pruners.HyperbandPruner(
            min_resource=spec.train.eval_every, max_resource=spec.train.total_timesteps
        )
    return optuna.pruners.NopPruner()


def study_exists(storage: optuna.storages.BaseStorage, name: str) -> bool:
    return name in study_names(storage)


def study_names(storage: optuna.storages.BaseStorage) -> list[str]:
    return [s.study_name for s in storage.get_all_studies()]


def study_sizes(storage: optuna.storages.BaseStorage) -> list[tuple[str, int]]:
    """(name, number of trials) of every study in a storage."""
    found = optuna.get_all_study_summaries(storage, include_best_trial=False)
    return [(s.study_name, s.n_trials) for s in found]


def create_study(
    spec: SweepSpec, storage: RetryingStorage, sampler: Sampler | None = None
) -> optuna.Study:
    """A new study of `spec` that asks `sampler` (a search policy's) for new trials; raises
    `optuna.exceptions.DuplicatedStudyError` when one of its name exists (see
    `create_or_load`)."""
    study = optuna.create_study(
        study_name=spec.study,
        storage=storage,
        direction="maximize",
        sampler=sampler,
        pruner=pruner_for(spec),
    )
    save_spec(study, spec)
    return _opened(study, storage)


def create_or_load(
    spec: SweepSpec, storage: RetryingStorage, sampler: Sampler
) -> tuple[optuna.Study, SweepSpec | None]:
    """The study of `spec`, asking `sampler` for new trials, and its stored spec: created
    (stored spec None), or loaded when it exists, also when another process created it a
    moment ago (several drivers started together on a fresh study)."""
    if not study_exists(storage, spec.study):
        try:
            return create_study(spec, storage, sampler), None
        except optuna.exceptions.DuplicatedStudyError:
            # another process created it since, or our own create committed before a dropped
            # connection lost its reply (the retry then found the name taken)
            study = _opened(optuna.load_study(study_name=spec.study, storage=storage), storage)
            empty = not sql.state_counts(storage_of(study), study_id(study))
            if empty and not _spec_comes(study):  # ours: save the spec its create did not
                save_spec(study, spec)
                study.pruner = pruner_for(spec)
                use_sampler(study, sampler)
                return study, None
    study, stored = load_study(spec.study, storage)
    use_sampler(study, sampler)
    return study, stored


def save_spec(study: optuna.Study, spec: SweepSpec) -> None:
    """Store the spec with the study (so resume needs only its name), password redacted."""
    data = spec.model_dump(mode="json")
    data["storage"] = redact(data["storage"])
    study.set_user_attr("spec", data)


def load_study(name: str, storage: RetryingStorage) -> tuple[optuna.Study, SweepSpec]:
    """A stored study with its spec and the pruner the spec asks for (see `use_sampler`)."""
    if not study_exists(storage, name):
        names = study_names(storage)
        from envs.errors import nearest

        raise StoreError(
            f"no study {name!r} in this storage; studies: {', '.join(names) or 'none'}"
            f"{nearest(name, names)}"
        )
    study = _opened(optuna.load_study(study_name=name, storage=storage), storage)
    spec = parse_spec(_stored_spec(study), f"study {name}", stored=True)
    study.pruner = pruner_for(spec)
    return study, spec


def _spec_comes(study: optuna.Study) -> bool:
    """Whether the study has a spec: a study another process has just created (it has no
    trial yet) gets it from that process's next transaction, so wait for it a little."""
    deadline = time.monotonic() + SPEC_WAIT_S
    while "spec" not in study.user_attrs and time.monotonic() < deadline:
        if sql.state_counts(storage_of(study), study_id(study)):
            break  # it has trials: no creator is about to save a spec
        time.sleep(0.1)
    return "spec" in study.user_attrs


def _stored_spec(study: optuna.Study) -> dict[str, Any]:
    """The spec saved with a study (waiting a little for a creator that is saving it)."""
    if not _spec_comes(study):
        raise StoreError(
            f"study {study.study_name!r} has no stored spec: it was not made by the sweeper, "
            "or its creator stopped before saving it; delete it or use another study name"
        )
    return study.user_attrs["spec"]


def random_sampler(seed: int) -> Sampler:
    """The sampler of a study whose trials are all enqueued (its seed: the sweep's first)."""
    return optuna.samplers.RandomSampler(seed=seed)


def use_sampler(study: optuna.Study, sampler: Sampler) -> None:
    """Let `sampler` (a search policy's) propose the study's new trials."""
    study.sampler = sampler


def _opened_as(study: optuna.Study) -> _Opened:
    try:
        return _OPENED[study]
    except KeyError:
        raise StoreError(
            f"study {study.study_name!r} was not opened through sweeper.study.store "
            "(create_study, load_study): its storage is unknown"
        ) from None


def storage_of(study: optuna.Study) -> RetryingStorage:
    """The storage of a study this module opened (Optuna has no public accessor for it)."""
    return _opened_as(study).storage


def study_id(study: optuna.Study) -> int:
    """The study's id in the storage (looked up once per study object)."""
    opened = _opened_as(study)
    if opened.study_id is None:
        opened.study_id = opened.storage.get_study_id_from_name(study.study_name)
    return opened.study_id


def enqueue(study: optuna.Study, trials: list[TrialConfig], **attrs: Any) -> int:
    """Enqueue trials not yet in the study; returns how many were added.

    A trial that only ever FAILed (a worker that died more often than Ray retries, a driver
    killed while re-enqueueing it) counts as not yet in the study, so `resume` runs it again;
    one that is complete, pruned, running or waiting is never enqueued twice, also when several
    drivers enqueue at once (the check and the inserts are one transaction under the study's
    lock). `attrs` are extra user attributes of the new trials (the guideline tuner's round)."""
    rows = [
        (t.params, {"config_id": t.config_id, "seed": t.seed, "reward": t.reward, **attrs})
        for t in trials
    ]
    return len(enqueue_rows(study, rows, QUEUED))


def enqueue_rows(
    study: optuna.Study,
    rows: list[tuple[dict[str, Any], dict[str, Any]]],
    dists: dict[str, BaseDistribution],
) -> list[int]:
    """Enqueue (params, user attrs) rows in one transaction, skipping any whose (config_id,
    seed) a trial that is not FAIL already has (and repeats within `rows`). Returns the new
    trial ids."""
    sid = study_id(study)

    @transient_retry  # safe: a retry after a lost commit finds its keyed rows already there
    def enqueue_new(storage: RetryingStorage) -> list[int]:
        with sql.study_lock(storage, sid) as conn:
            known = sql.known_keys(conn, sid)
            new = []
            for params, attrs in rows:
                k = (attrs["config_id"], int(attrs["seed"])) if "config_id" in attrs else None
                if k is None or k not in known:
                    new.append((params, attrs))
                if k is not None:
                    known.add(k)
            return sql.insert_waiting(conn, sid, new, dists)

    return enqueue_new(storage_of(study))


def counts(study: optuna.Study) -> dict[str, int]:
    """Trials by state, lower-case state names (one GROUP BY, not a read of every trial)."""
    found = sql.state_counts(storage_of(study), study_id(study))
    return {s.name.lower(): found.get(s.name, 0) for s in TrialState}


def retried(study: optuna.Study, fail: int | None = None) -> int:
    """How many of the study's FAIL trials ran again under a later trial (interrupted, taken
    over or resumed); the others failed for good (`split_failures`). No query when `fail`, the
    study's FAIL count, is given as 0."""
    if fail == 0:
        return 0
    return sql.retried_failures(storage_of(study), study_id(study))


def split_failures(c: dict[str, int], again: int) -> dict[str, int]:
    """The study's counts `c` with its FAIL trials split: `retried` the `again` of them that
    ran again under a later trial, `fail` the others, which failed for good."""
    return c | {"fail": c["fail"] - again, "retried": again}


def best_value(study: optuna.Study) -> float | None:
    """The best objective so far (one indexed query, not a read of every trial)."""
    try:
        return float(study.best_value)
    except ValueError:  # no trial completed yet
        return None


def trials(study: optuna.Study, states: tuple[str, ...] | None = None) -> list[FrozenTrial]:
    """The study's trials (those in `states`, upper-case names, when given), not copied."""
    wanted = None if states is None else tuple(TrialState[s] for s in states)
    return study.get_trials(deepcopy=False, states=wanted)


def trial_id(study: optuna.Study, number: int) -> int:
    """The storage id of the study's trial `number` (KeyError when there is none)."""
    return storage_of(study).get_trial_id_from_study_id_trial_number(study_id(study), number)


def trial_by_number(study: optuna.Study, number: int) -> FrozenTrial | None:
    try:
        return storage_of(study).get_trial(trial_id(study, number))
    except KeyError:
        return None


def fail_waiting(study: optuna.Study, reason: str) -> None:
    """Fail every waiting trial with `reason` (they are not to be run)."""
    storage = storage_of(study)
    for t in trials(study, ("WAITING",)):
        tid = trial_id(study, t.number)
        storage.set_trial_user_attr(tid, "fail_reason", reason)
        storage.set_trial_state_values(tid, TrialState.FAIL)


@dataclass
class Claimed:
    """A trial a driver holds: its id, number and user attributes (and the live Optuna trial,
    once built)."""

    trial_id: int
    number: int
    attrs: dict[str, Any]
    live: optuna.trial.Trial | None = field(default=None, repr=False)


def _live(study: optuna.Study, claimed: Claimed) -> optuna.trial.Trial:
    """The Optuna trial of a claimed one (built when needed: it reads the whole trial back)."""
    if claimed.live is None:
        claimed.live = optuna.trial.Trial(study, claimed.trial_id)
    return claimed.live


def ask(study: optuna.Study, dists: dict[str, BaseDistribution]) -> Claimed:
    """A new RUNNING trial whose params the study's sampler proposes from `dists`."""
    trial = study.ask(fixed_distributions=dists)
    return Claimed(trial_id(study, trial.number), trial.number, dict(trial.user_attrs), trial)


IDENTITY = ("config_id", "seed", "reward")


def identify(
    study: optuna.Study,
    claimed: Claimed,
    dists: dict[str, BaseDistribution],
    identity_of: Callable[[dict[str, Any]], dict[str, Any]],
) -> None:
    """Give a claimed trial without an identity (asked, or enqueued by an older version) its
    missing params from `dists` and the identity `identity_of(params)` says (config_id, seed,
    reward), stored as user attributes. A no-op for a trial that has one."""
    if set(IDENTITY) <= set(claimed.attrs):
        return
    trial = _live(study, claimed)
    for name, dist in dists.items():
        if name not in trial.params:
            _suggest(trial, name, dist)
    ident = identity_of(dict(trial.params))
    claimed.attrs.update({k: ident[k] for k in IDENTITY})
    for k in IDENTITY:
        trial.set_user_attr(k, claimed.attrs[k])


def _suggest(trial: optuna.trial.Trial, name: str, dist: BaseDistribution) -> None:
    if isinstance(dist, FloatDistribution):
        trial.suggest_float(name, dist.low, dist.high, step=dist.step, log=dist.log)
    elif isinstance(dist, IntDistribution):
        trial.suggest_int(name, dist.low, dist.high, step=dist.step, log=dist.log)
    elif isinstance(dist, CategoricalDistribution):
        trial.suggest_categorical(name, dist.choices)
    else:
        raise TypeError(f"param {name!r}: unsupported distribution {dist!r}")


def finish(
    study: optuna.Study,
    trial_id: int,
    state: str,
    value: float | None = None,
    attrs: dict[str, Any] | None = None,
    curve: list[tuple[int, float]] | None = None,
) -> bool:
    """Write a RUNNING trial's result and move it to `state` (COMPLETE, PRUNED, FAIL) in one
    transaction; False, and nothing written, when it is no longer RUNNING."""
    return sql.finish(storage_of(study), trial_id, state, value, attrs or {}, curve or [])


def pruning_reporter(storage_url: str, spec: SweepSpec, trial_id: int) -> Reporter:
    """A running trial's `report(step, value) -> prune?` (a Ray worker's link to the pruner)."""
    storage = open_storage(storage_url)
    study = _opened(
        optuna.load_study(study_name=spec.study, storage=storage, pruner=pruner_for(spec)),
        storage,
    )
    live = optuna.trial.Trial(study, trial_id)

    def report(step: int, value: float) -> bool:
        live.report(value, step)
        return live.should_prune()

    return report


def param_importances(
    study: optuna.Study, params: list[str], target: Callable[[FrozenTrial], float]
) -> dict[str, float]:
    """fANOVA importances of `params` for `target` over the completed trials."""
    return optuna.importance.get_param_importances(
        study,
        evaluator=optuna.importance.FanovaImportanceEvaluator(seed=0),
        params=params,
        target=target,
    )


def attach_artifacts(
    study: optuna.Study, claimed: Claimed, files: list[str], artifacts_root: str
) -> None:
    """Copy a trial's result files into the Optuna artifact store, for optuna-dashboard."""
    from sweeper.study import artifacts

    artifacts.attach_artifacts(_live(study, claimed), files, artifacts_root)
