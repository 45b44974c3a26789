"""Report, video and dashboard of a small real study (tracking, effort sweep, 2 seeds)."""

import json
import os
import subprocess
import time
import urllib.request
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

from sweeper.guideline import RULES
from sweeper.study.store import load_study, open_storage
from tests.conftest import ROOT, SWEEPER, free_port, invoke_cli, run_cli
from tests.helpers.made_study import made_study

STUDY = """\
study: eff
task: tracking
reward:
  bonus_weight: 0.5
  distance_weight: 1
  effort_model: [zero, dc]
  effort_weight: [0.1, 1]
seeds: 2
train:
  total_timesteps: 2048
  n_envs: 4
  eval_every: 1024
  checkpoint_every: 1024
  hyperparameters: {{n_steps: 128, batch_size: 128, n_epochs: 2}}
evaluation:
  episodes: 1
artifacts: {artifacts}
"""
CHROMIUM = Path("/usr/bin/chromium")


@pytest.fixture(scope="module")
def study(tmp_path_factory, ray_cluster):
    """3 reward configs (no effort, DC 0.1, DC 1) x 2 seeds, trained for real on Ray."""
    folder = tmp_path_factory.mktemp("report")
    spec = folder / "eff.yaml"
    spec.write_text(STUDY.format(artifacts=folder / "runs"))
    storage = f"sqlite:///{folder / 's.db'}"
    run_cli("submit", spec, "--storage", storage, "--address", ray_cluster, check=True)
    return {"folder": folder, "storage": storage, "artifacts": folder / "runs"}


@pytest.fixture(scope="module")
def report(study):
    out = study["folder"] / "report"
    proc = run_cli("report", "eff", "--out", out, "--storage", study["storage"], check=True)
    assert "figure" in proc.stderr and "frames 3/3" in proc.stderr  # progress while it works
    return out


@pytest.mark.slow
def test_one_figure_per_metric_with_a_point_and_error_bar_per_config(report):
    manifest = {f["name"]: f for f in json.loads((report / "figures.json").read_text())}
    for metric in ("mean_distance", "time_inside"):
        per_config = manifest[f"config_{metric}"]
        assert (per_config["points"], per_config["error_bars"]) == (3, 3)
        # the study varies the effort weight: DC at 0.1 and 1 on a log axis (zero has no place)
        sensitivity = manifest[f"sensitivity_effort_weight_{metric}"]
        assert (sensitivity["points"], sensitivity["error_bars"]) == (2, 2)
    # one curve per config, a point per evaluation (1024 and 2048 steps)
    assert manifest["learning_curves"]["points"] == 3 * 2
    for f in manifest.values():
        assert (report / f["png"]).stat().st_size > 5000
        assert (report / f["svg"]).read_text().lstrip().startswith("<?xml")


@pytest.mark.slow
def test_page_is_self_contained_and_lists_every_config(report):
    page = (report / "index.html").read_text()
    assert "http://" not in page and "https://" not in page.replace("http://www.w3.org", "")
    assert page.count("<tr>") == 1 + 3  # header + one row per config
    assert "bonus 0.5 · exp 1 · dc 0.1" in page and page.count('class="frame"') == 3 * 3


@pytest.mark.slow
def test_page_opens_in_headless_chromium_with_every_image_loaded(report, tmp_path):
    if not CHROMIUM.exists():
        if os.environ.get("REQUIRE_SYSTEM_DEPS"):
            pytest.fail("Chromium is missing: `make system-deps` installs it")
        pytest.skip("Chromium not installed (make system-deps)")
    from playwright.sync_api import sync_playwright

    errors = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto((report / "index.html").as_uri())
        page.wait_for_load_state("load")
        loaded = "Array.from(document.images).map(i => i.complete && i.naturalWidth)"
        images = page.evaluate(loaded)
        shot = tmp_path / "report.png"
        page.screenshot(path=str(shot), full_page=True)
        browser.close()
    assert errors == []
    assert len(images) >= 6 + 9 and all(w and w > 100 for w in images)
    assert shot.stat().st_size > 20000


@pytest.mark.slow
def test_video_has_a_frame_per_step_and_shows_movement(study, tmp_path):
    out = tmp_path / "trial0.mp4"
    args = ("--episodes", "2", "--out", out, "--width", "160", "--height", "128")
    proc = run_cli("video", "eff", "0", *args, "--storage", study["storage"], check=True)
    # a tracking episode is 10 s at 20 Hz: 200 steps + the start frame, twice
    assert "402 frames" in proc.stdout
    frames = np.stack([f for f in imageio.get_reader(out, "ffmpeg").iter_data()])
    assert frames.shape == (402, 128, 160, 3)
    assert frames.std() > 20  # not blank
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 0.5  # the arm moved


@pytest.mark.slow
def test_video_refuses_a_missing_trial_and_writes_nothing(study, tmp_path):
    out = tmp_path / "none.mp4"
    proc = run_cli("video", "eff", "99", "--out", out, "--storage", study["storage"])
    assert proc.returncode == 2 and "no trial 99" in proc.stderr and not out.exists()
    proc = run_cli("video", "eff", "0", "--out", tmp_path / "x.gif", "--storage", study["storage"])
    assert proc.returncode == 2 and "mp4" in proc.stderr


@pytest.mark.slow
def test_report_of_an_unknown_study_fails_clearly(study, tmp_path):
    proc = run_cli("report", "nope", "--out", tmp_path / "r", "--storage", study["storage"])
    assert proc.returncode == 2 and "nope" in proc.stderr and not (tmp_path / "r").exists()


@pytest.mark.slow
def test_dashboard_serves_the_study_and_its_artifacts_on_loopback(study):
    port = free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [*SWEEPER, "dashboard", "--storage", study["storage"], "--port", str(port)]
    server = subprocess.Popen(
        [*cmd, "--artifacts", str(study["artifacts"])],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    try:
        url = f"http://127.0.0.1:{port}/api/studies"
        deadline = time.time() + 60
        while True:
            try:
                summaries = json.load(urllib.request.urlopen(url, timeout=5))
                break
            except OSError:
                if time.time() > deadline or server.poll() is not None:
                    raise
                time.sleep(0.5)
        (summary,) = summaries["study_summaries"]
        assert summary["study_name"] == "eff"
        detail = json.load(urllib.request.urlopen(f"{url}/{summary['study_id']}", timeout=10))
        assert len(detail["trials"]) == 6
        names = {a["filename"] for t in detail["trials"] for a in t["artifacts"]}
        assert names == {"evaluation.json", "final_model.zip"}
    finally:
        server.terminate()
        server.wait(timeout=20)


def test_page_escapes_user_text_and_keeps_the_trace_and_the_table(tmp_path):
    """A made study (no training) of a user model whose path has HTML in it, with a decision
    whose rule text has '<': the page escapes both, and shows the configs and the trace."""
    spec = {
        "study": "esc",
        "task": "pointing",
        "model": {"xml": "<script>x</script>&arm.xml", "end_effector": "tip"},
        "reward": {"bonus_weight": [0, 8]},
        "seeds": 2,
    }
    url = made_study(
        tmp_path, spec, lambda r, s: {"metrics": {"success_rate": s / 10 + r["bonus_weight"] / 10}}
    )
    freezes = {"round": 1, "guideline": "G5", "action": "freezes: raise the distance weight to 2"}
    study, _ = load_study("esc", open_storage(url))
    study.set_user_attr("decisions", [{**freezes, "evidence": {}, "reward": None, "best": None}])
    invoke_cli(
        "report", "esc", "--out", tmp_path / "r", "--storage", url, "--no-frames", check=True
    )
    page = (tmp_path / "r" / "index.html").read_text()
    assert "<script>" not in page and "&lt;script&gt;x&lt;/script&gt;&amp;arm.xml" in page
    assert "rule 6: freezes: the fingertip moves &lt; 0.03 m/s" in page and RULES[5].why in page
    assert page.count("<tr>") == 1 + 2 and "<td>0.850 ± 0.050</td>" in page
    assert "trials: complete 4." in page and page.count("<figure>") == 2  # config + curves


def test_a_config_of_one_seed_shows_no_standard_error(tmp_path):
    spec = {"study": "one", "task": "pointing", "reward": {"bonus_weight": [0, 8]}, "seeds": 1}
    url = made_study(tmp_path, spec, lambda r, s: {"metrics": {"success_rate": 0.5}})
    invoke_cli(
        "report", "one", "--out", tmp_path / "r", "--storage", url, "--no-frames", check=True
    )
    page = (tmp_path / "r" / "index.html").read_text()
    assert page.count("<td>0.500 ± —</td>") == 2 and "± 0.000" not in page
