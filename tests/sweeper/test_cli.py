"""The CLI's bad-input paths: exit code 2, a message naming the file, field or value, nothing
written. (Sweep-file errors: test_spec.py; report and video of a missing study or trial:
test_report.py; storage errors: study/test_store.py.)"""

import pytest

from sweeper.study.store import load_study, open_storage
from tests.conftest import ROOT, invoke_cli, run_cli
from tests.helpers.made_study import made_study

SPEC = {"study": "made", "task": "pointing", "reward": {"bonus_weight": [0, 8]}, "seeds": 1}


def outcome(reward, seed):
    if reward["bonus_weight"] == 0:
        return {"state": "fail"}
    return {"metrics": {"success_rate": 0.5}}


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    url = made_study(folder, SPEC, outcome)
    study, _ = load_study("made", open_storage(url))
    numbers = {t.state.name: t.number for t in study.get_trials()}
    (folder / "grid.yaml").write_text("study: grid\ntask: pointing\n")
    for name, text in BAD_VALUES.items():
        (folder / f"{name}.yaml").write_text(f"study: {name}\n{text}")
    return {"folder": folder, "url": url, "failed": numbers["FAIL"], "done": numbers["COMPLETE"]}


# values of the right type that no trial could run with (preflight.check_values)
BAD_VALUES = {
    "lr": "train:\n  hyperparameters: {learning_rate: -1, n_steps: 0}\n",
    "steps": "train:\n  hyperparameters:\n    n_steps: 0\n",
    "batch": "train:\n  n_envs: 1\n  hyperparameters: {n_steps: 1, batch_size: 2}\n",
    "hands": "task: typing\ntask_kwargs: {hands: 3}\n",
    "dwell": "task: pointing\ntask_kwargs:\n  dwell_seconds: -1\n",
    "eval_hands": "task: typing\nevaluation:\n  task_kwargs: {hands: 3}\n",
    "gamepad": "task: remote_control\ntask_kwargs: {gamepad_offset: [0.1]}\n",
    "xml": "model: {xml: /nonexistent/arm.xml, end_effector: tip}\n",
    "site": "model: {xml: ENVS/models/arm.xml, end_effector: tip}\n".replace(
        "ENVS", str(ROOT / "envs")
    ),
}
BAD = {
    "validate a negative learning rate": (
        ["validate", "{folder}/lr.yaml"],
        ["lr.yaml:3: train.hyperparameters.learning_rate: -1 is not valid", "fix the value"],
    ),
    "submit n_steps 0": (
        ["submit", "{folder}/steps.yaml", "--storage", "sqlite:///{folder}/new.db"],
        ["steps.yaml:4: train.hyperparameters.n_steps: 0 is not valid", "greater than"],
    ),
    "submit what PPO refuses": (
        ["submit", "{folder}/batch.yaml", "--storage", "sqlite:///{folder}/new.db"],
        ["batch.yaml:4: train.hyperparameters: PPO refuses", "`n_steps * n_envs` must be"],
    ),
    "validate too many hands": (
        ["validate", "{folder}/hands.yaml"],
        ["hands.yaml:3: task_kwargs: the task refuses {{'hands': 3}}", "must be 1 or 2"],
    ),
    "submit a negative dwell": (
        ["submit", "{folder}/dwell.yaml", "--storage", "sqlite:///{folder}/new.db"],
        ["dwell.yaml:3: task_kwargs:", "dwell_seconds -1 must be > 0"],
    ),
    "validate evaluation options": (
        ["validate", "{folder}/eval_hands.yaml"],
        ["eval_hands.yaml:4: evaluation.task_kwargs: the task refuses", "must be 1 or 2"],
    ),
    "validate a message with brackets": (  # printed as text, not taken for rich markup
        ["validate", "{folder}/gamepad.yaml"],
        [
            "gamepad.yaml:3: task_kwargs.gamepad_offset: [0.1] is not a tuple[float, float,",
            "moved [forward, left, up] from",
        ],
    ),
    "submit a model file that does not exist": (
        ["submit", "{folder}/xml.yaml", "--storage", "sqlite:///{folder}/new.db"],
        ["xml.yaml:2: model: model xml '/nonexistent/arm.xml' does not exist", "give a path"],
    ),
    "validate an unknown end effector": (
        ["validate", "{folder}/site.yaml"],
        ["site.yaml:2: model:", "'tip' is not known; valid: fingertip"],
    ),
    "submit to an address where nothing listens": (
        ["submit", "{folder}/grid.yaml", "--address", "127.0.0.1:1", "--storage", "{url}"],
        ["--address 127.0.0.1:1: no Ray cluster answers there", "ray start --head"],
    ),
    "resume at an address where nothing listens": (
        ["resume", "made", "--address", "127.0.0.1:1", "--storage", "{url}"],
        ["--address 127.0.0.1:1: no Ray cluster answers there"],
    ),
    "results format": (
        ["results", "made", "--format", "xml", "--storage", "{url}"],
        ["--format 'xml': use table, csv or json"],
    ),
    "results where": (
        ["results", "made", "--where", "__import__('os')", "--storage", "{url}"],
        ["--where \"__import__('os')\": Call is not allowed"],
    ),
    "results unknown study": (
        ["results", "mdae", "--storage", "{url}"],
        ["no study 'mdae' in this storage; studies: made", "did you mean 'made'"],
    ),
    "resume unknown study": (
        ["resume", "mdae", "--storage", "{url}"],
        ["no study 'mdae'", "did you mean 'made'"],
    ),
    "explain a grid study": (
        ["explain", "made", "--storage", "{url}"],
        ["study 'made' has no guideline decisions (search: grid)"],
    ),
    "video of a failed trial": (
        ["video", "made", "{failed}", "--out", "{folder}/v.mp4", "--storage", "{url}"],
        ["trial {failed} is FAIL; only completed trials have a trained policy"],
    ),
    "video without the model file": (
        ["video", "made", "{done}", "--out", "{folder}/v.mp4", "--storage", "{url}"],
        ["trial {done}: trained model", "is missing"],
    ),
    "video too small": (
        ["video", "made", "{done}", "--out", "{folder}/v.mp4", "--width", "8"],
        ["Invalid value for '--width'", "16"],
    ),
    "submit both drivers": (
        ["submit", "{folder}/grid.yaml", "--cluster", "http://127.0.0.1:1", "--address", "a:1"],
        ["give --address (driver here) or --cluster (driver on the cluster)"],
    ),
    "autotune unknown task": (
        ["autotune", "--task", "pointng", "--storage", "sqlite:///{folder}/a.db"],
        ["sweeper autotune", "task: 'pointng'", "did you mean 'pointing'"],
    ),
    "validate a missing file": (
        ["validate", "{folder}/nope.yaml"],
        ["nope.yaml: no such sweep file"],
    ),
}


def files_in(folder):
    """The folder's files, without SQLite's -wal and -shm files (which come and go with the
    connections to an existing database, in this process)."""
    return sorted(p.name for p in folder.rglob("*") if not p.name.endswith(("-wal", "-shm")))


@pytest.mark.parametrize("case", BAD)
def test_bad_input_exits_2_names_the_problem_and_writes_nothing(store, case):
    args, expected = BAD[case]
    folder = store["folder"]
    before = files_in(folder)
    proc = invoke_cli(*(a.format(**store) for a in args), cwd=folder)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    message = " ".join(proc.stderr.split())
    for text in expected:
        assert text.format(**store) in message, message
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert files_in(folder) == before  # no file made (v.mp4, a.db...)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """One real trial (1024 steps) of a user model whose MJCF file lies beside the study."""
    folder = tmp_path_factory.mktemp("trained")
    xml = folder / "lab" / "arm.xml"
    xml.parent.mkdir()
    xml.write_text((ROOT / "envs" / "models" / "arm.xml").read_text())
    (folder / "lab.yaml").write_text(
        f"study: lab\ntask: pointing\nmodel: {{xml: {xml}, end_effector: fingertip}}\n"
        "train: {total_timesteps: 1024, n_envs: 4, eval_every: 1024, checkpoint_every: 1024,\n"
        "  hyperparameters: {n_steps: 128, batch_size: 128, n_epochs: 1}}\n"
        f"evaluation: {{episodes: 1}}\nartifacts: {folder / 'runs'}\n"
    )
    url = f"sqlite:///{folder / 'lab.db'}"
    run_cli("submit", folder / "lab.yaml", "--storage", url, cwd=folder, check=True)
    (model,) = folder.glob("runs/lab/*/final_model.zip")
    return {"folder": folder, "url": url, "xml": xml, "model": model}


def refused(proc, *expected):
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for text in expected:
        assert text in " ".join(proc.stderr.split()), proc.stderr


@pytest.mark.slow
def test_a_moved_model_file_or_a_damaged_policy_is_one_line_and_exit_2(trained):
    folder, url = trained["folder"], trained["url"]
    video = ("video", "lab", "0", "--out", folder / "v.mp4", "--storage", url)
    moved = trained["xml"].with_name("moved.xml")
    trained["xml"].rename(moved)
    try:
        refused(run_cli(*video), "trial 0: its env cannot be built", "does not exist")
        refused(
            run_cli("resume", "lab", "--storage", url),
            "the stored spec of study 'lab'",
            "model: model xml",
        )
        page = run_cli("report", "lab", "--out", folder / "r", "--storage", url)
        assert (
            page.returncode == 0 and "no frames: trial 0: its env cannot be built" in page.stderr
        )
    finally:
        moved.rename(trained["xml"])
    saved = trained["model"].read_bytes()
    trained["model"].write_bytes(saved[: len(saved) // 2])  # a copy cut short
    try:
        refused(run_cli(*video), f"trained model '{trained['model']}' is damaged")
    finally:
        trained["model"].write_bytes(saved)
    refused(
        run_cli("video", "lab", "0", "--out", folder / "none" / "v.mp4", "--storage", url),
        "no folder",
    )
    refused(run_cli("report", "lab", "--out", "/proc/report", "--storage", url), "cannot write")
    assert not (folder / "v.mp4").exists()


def test_an_artifacts_folder_that_cannot_be_made_stops_submit_before_the_store(tmp_path):
    (tmp_path / "afile").write_text("")
    (tmp_path / "w.yaml").write_text(f"study: w\nartifacts: {tmp_path / 'afile' / 'runs'}\n")
    proc = run_cli("submit", tmp_path / "w.yaml", "--storage", f"sqlite:///{tmp_path / 'w.db'}")
    refused(proc, "artifacts", "cannot write there", "give a folder this user can create")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "w.yaml"]
