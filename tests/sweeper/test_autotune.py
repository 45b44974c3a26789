"""The guideline tuner's bookkeeping in a real SQLite study (no training)."""

from sweeper.autotune import GuidelineTuner, trace
from sweeper.expand import trial_for
from sweeper.guideline import start_config
from sweeper.search import policy_for
from sweeper.spec import parse_spec
from sweeper.study.store import create_study, enqueue, fail_waiting, open_storage


def test_a_training_run_again_after_an_interruption_spends_the_budget_once(tmp_path):
    spec = parse_spec({"study": "g", "search": "guideline", "budget": 2, "seeds": [0, 1]}, "test")
    url = f"sqlite:///{tmp_path / 's.db'}"
    study = create_study(spec, open_storage(url), policy_for(spec).sampler())
    tuner = GuidelineTuner(study, spec)
    assert tuner.advance()  # the start round: both seeds enqueued
    fail_waiting(study, "interrupted by the user; re-enqueued")
    reward = start_config("pointing", tuner.params)
    enqueue(study, [trial_for(spec, reward, seed) for seed in spec.seeds], round=0)
    assert len(study.get_trials()) == 4 and tuner.trained(1) == 2
    assert "[start]" in (trace(study, spec) or "")
