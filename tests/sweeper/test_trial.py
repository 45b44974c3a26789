"""The trial folder is written by one run at a time, its files are replaced whole, and an
unreadable checkpoint does not fail the trial on every run."""

import subprocess
import sys
import time

import pytest

from sweeper.expand import expand
from sweeper.spec import load_spec
from sweeper.trial import TrialFailed, exclusive, run_trial, write_atomic
from tests.conftest import write_spec


def hold_lock(directory, seconds):
    """Another process holding the trial folder's lock for `seconds`, once it holds it."""
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import time; from pathlib import Path; from sweeper.trial import exclusive\n"
            f"with exclusive(Path({str(directory)!r})):\n"
            f"    print('held', flush=True); time.sleep({seconds})",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout.readline().strip() == "held"
    return holder


def test_a_second_run_of_a_trial_waits_for_the_first_and_gives_up_with_a_reason(tmp_path):
    holder = hold_lock(tmp_path, 3)
    with pytest.raises(TrialFailed, match="another process still runs this trial"):
        with exclusive(tmp_path, wait_s=0.5):
            pass
    t0 = time.monotonic()
    with exclusive(tmp_path, wait_s=30):  # the holder lets go after its 3 s
        waited = time.monotonic() - t0
    holder.wait(timeout=30)
    assert 1.0 < waited < 10.0


def test_the_lock_is_let_go_when_its_holder_is_killed(tmp_path):
    holder = hold_lock(tmp_path, 60)
    holder.kill()
    holder.wait(timeout=30)
    with exclusive(tmp_path, wait_s=5):
        pass


def test_write_atomic_replaces_the_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "attempts.json"
    write_atomic(path, "[[0, 512]]")
    write_atomic(path, "[[0, 1024]]")
    assert path.read_text() == "[[0, 1024]]"
    assert [p.name for p in tmp_path.iterdir()] == ["attempts.json"]


@pytest.mark.slow
def test_an_unreadable_checkpoint_is_set_aside_and_the_trial_trains_from_the_start(tmp_path):
    spec = load_spec(write_spec(tmp_path, steps=1024))
    (config, *_) = expand(spec)
    trial_dir = tmp_path / "trial"
    trial_dir.mkdir()
    (trial_dir / "checkpoint.zip").write_bytes(b"not a zip: a disk that failed mid-write")
    result = run_trial(spec, config.reward, 0, trial_dir)
    assert result.steps == 1024 and result.resumed_from == 0
    assert (trial_dir / "checkpoint.unreadable.zip").read_bytes().startswith(b"not a zip")
    assert (trial_dir / "checkpoint.zip").stat().st_size > 1000  # a real one now


@pytest.mark.slow
def test_without_log_files_trains_without_leaving_an_sb3_folder(tmp_path, monkeypatch):
    import tempfile

    from stable_baselines3 import PPO

    from envs.vector import BatchedVecEnv
    from sweeper.trial import without_log_files

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3 puts its folders
    venv = BatchedVecEnv("pointing", 2, seed=0)
    quiet = without_log_files(PPO("MlpPolicy", venv, n_steps=64, batch_size=64, seed=0))
    quiet.learn(128)
    assert list(tmp_path.glob("SB3-*")) == []
    PPO("MlpPolicy", venv, n_steps=64, batch_size=64, seed=0).learn(128)  # SB3 by itself
    assert len(list(tmp_path.glob("SB3-*"))) == 1
    venv.close()


@pytest.mark.slow
def test_stop_at_ends_training_at_the_first_evaluation_that_reaches_it(tmp_path):
    spec = load_spec(write_spec(tmp_path, steps=8192, extra=""))
    spec = spec.model_copy(update={"train": spec.train.model_copy(update={"stop_at": 0.0})})
    (config, *_) = expand(spec)
    result = run_trial(spec, config.reward, 0, tmp_path / "trial")
    assert result.steps == 1024  # any success rate reaches 0: stopped at the first evaluation
    assert [step for step, _ in result.curve] == [1024]


# train options added after studies were stored, with a value that sets each
NEW_TRAIN_OPTIONS = {
    "stop_at": 0.9,
    "normalize_observations": True,
    "normalize_returns": True,
    "learning_rate_schedule": "linear",
}


def test_a_linear_schedule_starts_at_the_learning_rate_and_ends_at_0(tmp_path):
    from sweeper.trial import algorithm_kwargs

    spec = load_spec(write_spec(tmp_path))
    for given, start in (({}, 3e-4), ({"learning_rate": 1e-3}, 1e-3)):
        train = spec.train.model_copy(
            update={"learning_rate_schedule": "linear", "hyperparameters": given}
        )
        schedule = algorithm_kwargs(spec.model_copy(update={"train": train}))["learning_rate"]
        assert (schedule(1.0), schedule(0.25), schedule(0.0)) == (start, start / 4, 0.0)


def test_unset_new_train_options_leave_the_ids_of_existing_studies_as_they_were(tmp_path):
    import hashlib
    import json

    from sweeper.expand import canonical_reward, config_id

    spec = load_spec(write_spec(tmp_path))
    reward = canonical_reward(expand(spec)[0].reward)
    before = {  # the id as studies written before these options existed have it
        "task": spec.task,
        "model": spec.model,
        "task_kwargs": spec.task_kwargs,
        "reward": reward,
        "train": spec.train.model_dump(exclude=set(NEW_TRAIN_OPTIONS)),
        "evaluation": spec.evaluation.model_dump(),
    }
    digest = hashlib.sha256(json.dumps(before, sort_keys=True, default=str).encode())
    assert config_id(spec, reward) == digest.hexdigest()[:12]
    for option, value in NEW_TRAIN_OPTIONS.items():
        train = spec.train.model_copy(update={option: value})
        assert config_id(spec.model_copy(update={"train": train}), reward) != config_id(
            spec, reward
        )
