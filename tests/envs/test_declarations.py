"""Each task is declared once: its class, gymnasium, the README and a light import agree."""

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import envs
from envs.errors import EnvConfigError
from envs.tasks.declarations import BUILTIN, markdown_tables

ROOT = Path(__file__).resolve().parents[2]


def _between(text: str, start: str, end: str) -> str:
    return text[text.index(start) :].split("\n", 1)[1].split(end)[0]


def test_readme_task_tables_are_the_declarations():
    readme = (ROOT / "docs" / "tasks-and-models.md").read_text()
    tables = _between(readme, "<!-- task tables:", "<!-- end of task tables -->")
    assert tables == markdown_tables(), (
        "docs/tasks-and-models.md's task tables differ from the declarations: paste "
        "`python -c 'from envs.tasks.declarations import markdown_tables as t; print(t())'`"
    )


@pytest.mark.parametrize("task", BUILTIN)
def test_class_registry_and_declaration_agree(task):
    d = BUILTIN[task]
    cls = envs.task_class(task)
    assert cls.declaration is d and cls.task_class.declaration is d
    assert gym.spec(d.gym_id).entry_point == d.entry_point
    options = cls.task_class.options()
    assert [o.name for o in options] == list(d.option_docs)  # every option has its one doc
    assert all(o.doc for o in options)


@pytest.mark.parametrize("task", BUILTIN)
def test_declared_metrics_are_what_an_episode_reports(task):
    d = BUILTIN[task]
    env = envs.make(task)
    env.reset(seed=0)
    done, info = False, {}
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
        done = terminated or truncated
    assert {d.main_metric, *d.report_metrics} <= set(info["episode_metrics"])


def test_an_unknown_option_names_the_nearest():
    with pytest.raises(EnvConfigError, match="did you mean 'dwell_seconds'"):
        envs.make("pointing", dwell_second=0.3)


def test_declarations_and_validation_load_neither_mujoco_nor_ray():
    code = (
        "import sys, envs, sweeper.spec; "
        "print(*(m in sys.modules for m in ('mujoco', 'ray', 'torch', 'envs.tasks.base')))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == ["False"] * 4


def test_models_are_declared_once_and_every_reader_reads_the_declaration():
    from envs.models import BUILTIN, MODELS, load_model
    from sweeper.spec import BUILTIN_MODELS
    from sweeper.trial import PPO_DEFAULTS, ppo_defaults

    assert tuple(BUILTIN) == tuple(MODELS) == BUILTIN_MODELS
    arm = MODELS["arm"]
    assert load_model("arm").effort == arm.effort and load_model("arm").name == "arm"
    for name, declared in MODELS.items():
        assert ppo_defaults(name) == {**PPO_DEFAULTS, **declared.ppo}
    assert ppo_defaults({"xml": "lab.xml", "end_effector": "tip"}) == PPO_DEFAULTS


def test_a_benchmarks_record_of_defaults_is_the_models_declaration():
    from envs.models import MODELS
    from sweeper.trial import PPO_DEFAULTS, model_defaults

    for name, declared in MODELS.items():
        assert model_defaults(name) == {
            **PPO_DEFAULTS,
            **declared.ppo,
            "normalize_observations": declared.normalize_observations,
            "n_envs": declared.n_envs,
        }
    user_model = model_defaults({"xml": "lab.xml", "end_effector": "tip"})
    assert user_model == {**PPO_DEFAULTS, "normalize_observations": False, "n_envs": 16}
