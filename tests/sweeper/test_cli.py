"""The CLI's bad-input paths: exit code 2, a message naming the file, field or value, nothing
written. (Sweep-file errors: test_spec.py; report and video of a missing study or trial:
test_report.py; storage errors: study/test_store.py.)"""

import pytest

from sweeper.study.store import load_study, open_storage
from tests.conftest import run_cli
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
    return {"folder": folder, "url": url, "failed": numbers["FAIL"], "done": numbers["COMPLETE"]}


BAD = {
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
