"""The trial folder is written by one run at a time, and its files are replaced whole."""

import subprocess
import sys
import time

import pytest

from sweeper.trial import TrialFailed, exclusive, write_atomic


def test_a_second_run_of_a_trial_waits_for_the_first_and_gives_up_with_a_reason(tmp_path):
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; from sweeper.trial import exclusive\n"
            f"with exclusive(Path({str(tmp_path)!r})):\n"
            "    print('held', flush=True); time.sleep(3)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(TrialFailed, match="another process still runs this trial"):
        with exclusive(tmp_path, wait_s=0.5):
            pass
    t0 = time.monotonic()
    with exclusive(tmp_path, wait_s=30):  # the holder lets go after its 3 s
        waited = time.monotonic() - t0
    holder.wait(timeout=30)
    assert 1.0 < waited < 10.0


def test_the_lock_is_let_go_when_its_holder_is_killed(tmp_path):
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import time; from pathlib import Path; from sweeper.trial import exclusive\n"
            f"with exclusive(Path({str(tmp_path)!r})):\n"
            "    print('held', flush=True); time.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout.readline().strip() == "held"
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
