import dataclasses

import pytest
import yaml

from envs.rewards import RewardConfig
from sweeper.axes import RewardSpace
from sweeper.errors import SpecError
from sweeper.expand import expand
from sweeper.search import policy_for
from sweeper.spec import check_same_spec, load_spec, parse_spec
from tests.conftest import invoke_cli, run_cli, write_spec

BAD = {
    "unknown key": ("rewrd: {}\n", "unknown field 'rewrd'", "did you mean 'reward'"),
    "wrong type": ("train:\n  total_timesteps: lots\n", "train.total_timesteps", "valid integer"),
    "negative weight": ("reward:\n  bonus_weight: [1, -2]\n", "reward.bonus_weight", "negative"),
    "unknown task": ("task: pointng\n", "task: 'pointng'", "did you mean 'pointing'"),
    "unknown model": ("model: arms\n", "model: 'arms'", "did you mean 'arm'"),
    "unknown effort": (
        "reward:\n  effort_model: [dc, jack]\n",
        "effort_model",
        "did you mean 'jac'",
    ),
    "distribution in grid": (
        "reward:\n  bonus_weight: {loguniform: [1, 50]}\n",
        "bonus_weight",
        "search: random or tpe",
    ),
    "bad yaml": ("reward: [unclosed\n", "not valid YAML", ""),
    "unknown task option": (
        "task: pointing\ntask_kwargs: {dwell_second: 0.2}\n",
        "bad.yaml:3: task_kwargs: unknown option 'dwell_second'",
        "did you mean 'dwell_seconds'",
    ),
    "unknown evaluation option": (
        "task: typing\nevaluation:\n  task_kwargs: {phrases: true}\n",
        "evaluation.task_kwargs: unknown option 'phrases'",
        "did you mean 'phrase'",
    ),
    "bad option value": (
        "task: typing\ntask_kwargs: {hands: two}\n",
        "task_kwargs.hands: 'two' is not a int",
        "default 1",
    ),
    "unknown hyperparameter": (
        "train:\n  hyperparameters: {learnin_rate: 0.001}\n",
        "bad.yaml:3: train.hyperparameters: 'learnin_rate' is not a parameter of PPO",
        "did you mean 'learning_rate'",
    ),
    "unknown exclude field": (
        "exclude:\n  - {bonus_weigt: 0}\n",
        "exclude: 'bonus_weigt' is not a reward field",
        "did you mean 'bonus_weight'",
    ),
    "exclude outside a grid": (
        "search: random\nbudget: 2\nexclude:\n  - {bonus_weight: 0}\n",
        "exclude: leaves out grid points; search random has none",
        "",
    ),
    "normalisation without PPO": (
        "train:\n  algorithm: SAC\n  normalize_observations: true\n",
        "train: normalize_observations is for PPO only (algorithm SAC)",
        "use algorithm: PPO",
    ),
    "unknown normalisation": (
        "train:\n  normalize_observations: tasks\n",
        "bad.yaml:3: train.normalize_observations: use true",
        '"task" (only the task\'s part',
    ),
    "unknown user model key": (
        "model: {xml: m.xml, end_effector: tip, midline: 0.1}\n",
        "model: unknown key 'midline'",
        "did you mean 'midline_y'",
    ),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_input_exits_2_names_the_problem_and_writes_nothing(tmp_path, case):
    body, *expected = BAD[case]
    path = tmp_path / "bad.yaml"
    path.write_text("study: bad\n" + body)
    db = tmp_path / "store.db"
    for command in (["validate", path], ["submit", path, "--storage", f"sqlite:///{db}"]):
        proc = invoke_cli(*command, cwd=tmp_path)
        assert proc.returncode == 2, proc.stdout + proc.stderr
        message = " ".join(proc.stderr.split())
        assert "bad.yaml" in message
        for text in expected:
            assert text in message
    assert not db.exists() and not (tmp_path / "sweeps.db").exists()


def test_error_names_the_line(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("study: s\ntask: pointing\ntrain:\n  n_envs: -3\n")
    with pytest.raises(SpecError, match=r"s.yaml:4: train.n_envs"):
        load_spec(path)


def test_defaults_follow_the_paper():
    spec = parse_spec({"study": "x"})
    assert spec.evaluation.episodes == 5 and spec.evaluation.deterministic
    assert spec.storage == "sqlite:///sweeps.db" and spec.artifacts == "runs/"
    assert spec.objective_metric == "success_rate"
    assert parse_spec({"study": "x", "task": "tracking"}).objective_metric == "time_inside"
    assert parse_spec({"study": "x", "seeds": 3}).seeds == [0, 1, 2]


def test_an_unset_number_of_envs_is_the_models_own(monkeypatch):
    from envs.model_declarations import MODELS

    assert parse_spec({"study": "x"}).train.n_envs == 16
    monkeypatch.setitem(MODELS, "arm", dataclasses.replace(MODELS["arm"], n_envs=32))
    assert parse_spec({"study": "x"}).train.n_envs == 32
    assert parse_spec({"study": "x", "train": {"n_envs": 4}}).train.n_envs == 4
    user = {"xml": "arm.xml", "end_effector": "tip"}
    assert parse_spec({"study": "x", "model": user}).train.n_envs == 16


def test_random_search_needs_budget():
    spec = parse_spec(
        {"study": "x", "search": "tpe", "reward": {"bonus_weight": {"loguniform": [1, 50]}}}
    )
    with pytest.raises(SpecError, match="x.yaml: budget: search 'tpe' needs a number"):
        policy_for(spec, "x.yaml")


def test_validate_prints_expansion(tmp_path):
    path = write_spec(tmp_path, seeds=3, steps=1000)
    proc = run_cli("validate", path, check=True)
    lines = dict(line.split(None, 1) for line in proc.stdout.splitlines())
    assert lines["configs"] == "4" and lines["seeds"] == "3" and lines["trials"] == "12"
    assert lines["total_steps"] == "12000"
    # what the trials will train with: the sweep's hyperparameters over the model's defaults
    assert lines["training"].startswith("PPO n_steps=128, batch_size=128, n_epochs=2")
    assert "learning_rate=0.0003, net_arch=[64, 64]" in lines["training"]
    assert "normalised" not in lines["training"] and "; 4 envs" in lines["training"]


def test_studies_yaml_files_are_valid():
    from pathlib import Path

    files = sorted(Path("studies").glob("*.yaml"))
    assert files
    for f in files:
        load_spec(f)
        assert yaml.safe_load(f.read_text())["study"] == f.stem


def test_names_are_case_insensitive_and_stored_in_lower_case():
    spec = parse_spec(
        {
            "study": "x",
            "reward": {"effort_model": ["DC", "Jac"], "distance_kind": "Squared"},
            "guideline": {"start": {"effort_model": "EJK", "effort_weight": 1}},
        }
    )
    assert spec.reward.effort_model == ["dc", "jac"] and spec.reward.distance_kind == "squared"
    lower = parse_spec(
        {"study": "x", "reward": {"effort_model": ["dc", "jac"], "distance_kind": "squared"}}
    )
    assert [t.config_id for t in expand(spec)] == [t.config_id for t in expand(lower)]


def test_options_of_an_added_task_are_checked():
    task = "tests.test_new_task:ToyEnv"
    assert parse_spec({"study": "x", "task": task, "task_kwargs": {"radius": 0.1}})
    with pytest.raises(SpecError, match="did you mean 'radius'"):
        parse_spec({"study": "x", "task": task, "task_kwargs": {"radus": 0.1}})


def test_a_stored_spec_is_changed_only_by_extending_its_grid_or_seeds():
    base = {"study": "x", "reward": {"bonus_weight": [8]}, "seeds": 2}
    old = parse_spec(base)
    check_same_spec(old, parse_spec({**base, "storage": "sqlite:///elsewhere.db"}), False)
    more = parse_spec({**base, "reward": {"bonus_weight": [8, 16]}, "seeds": 3})
    with pytest.raises(SpecError, match="use --extend to add grid points or seeds"):
        check_same_spec(old, more, extend=False)
    check_same_spec(old, more, extend=True)
    other_task = parse_spec({**base, "task": "tracking"})
    for extend in (False, True):
        with pytest.raises(
            SpecError, match=r"task: stored 'pointing', file 'tracking'.*new study"
        ):
            check_same_spec(old, other_task, extend)


def test_the_reward_space_has_the_reward_config_s_fields_and_defaults():
    config = RewardConfig()
    space = {name: f.default for name, f in RewardSpace.model_fields.items()}
    assert space == {f.name: getattr(config, f.name) for f in dataclasses.fields(RewardConfig)}
