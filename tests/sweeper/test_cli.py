"""The CLI's bad-input paths: exit code 2, a message naming the file, field or value, nothing
written. (Sweep-file errors: test_spec.py; report and video of a missing study or trial:
test_report.py; storage errors: study/test_store.py.)"""

import pytest

from sweeper.study.store import load_study, open_storage
from tests.conftest import ROOT, run_cli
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
    "xml": "model: {xml: /nonexistent/arm.xml, end_effector: tip}\n",
    "site": "model: {xml: ENVS/models/arm.xml, end_effector: tip}\n".replace(
        "ENVS", str(ROOT / "envs")
    ),
}
BAD = {
    "validate a negative learning rate": (
        ["validate", "{folder}/lr.yaml"],
        ["lr.yaml:3: train.hyperparameters.learning_rate: -1 is out of range", "fix the value"],
    ),
    "submit n_steps 0": (
        ["submit", "{folder}/steps.yaml", "--storage", "sqlite:///{folder}/new.db"],
        ["steps.yaml:4: train.hyperparameters.n_steps: 0 is out of range", "greater than"],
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


@pytest.mark.parametrize("case", BAD)
def test_bad_input_exits_2_names_the_problem_and_writes_nothing(store, case):
    args, expected = BAD[case]
    folder = store["folder"]
    before = sorted(p.name for p in folder.rglob("*"))
    proc = run_cli(*(a.format(**store) for a in args), cwd=folder)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    message = " ".join(proc.stderr.split())
    for text in expected:
        assert text.format(**store) in message, message
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert sorted(p.name for p in folder.rglob("*")) == before  # no file made (v.mp4, a.db...)
