"""One trial: build the env, train SB3 with evaluation and checkpoints, evaluate as the paper did.

`run_trial` is what a Ray worker executes. It continues from the trial's latest checkpoint when
one exists (a retried or resumed trial), proves that the env applied the requested weights,
and fails with a readable reason on diverging physics or NaN.
"""

from __future__ import annotations

import contextlib
import fcntl
import inspect
import json
import logging
import os
import socket
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

import envs
from envs.errors import EnvConfigError, PhysicsError
from envs.evaluation import evaluate
from envs.model_declarations import MODELS, ModelDeclaration, declared_n_envs
from envs.rewards import RewardConfig
from envs.tasks.declarations import env_class
from envs.tasks.env import HCIEnv
from envs.vector import BatchedVecEnv
from sweeper.errors import SweeperError
from sweeper.normalization import (
    NormalizerUpdate,
    ObservationNormalizer,
    normalizers,
    with_normalized_returns,
)
from sweeper.result import TrialResult
from sweeper.spec import SweepSpec
from sweeper.study.artifacts import ArtifactError, TrialFolder

ALGORITHMS = {"PPO": PPO, "SAC": SAC}
PPO_DEFAULTS = {
    "n_steps": 256,
    "batch_size": 256,
    "n_epochs": 10,
    "learning_rate": 3e-4,
    "policy_kwargs": {"net_arch": [64, 64]},
}


def without_log_files(model: Any) -> Any:
    """The SB3 model with its logger writing nowhere: without a log folder, every `learn` call
    would leave an empty /tmp/SB3-* folder (benchmarks and tests that only read the model)."""
    model.set_logger(Logger(None, []))
    return model


def declaration(model: Any) -> ModelDeclaration | None:
    """A built-in model's declaration; None for a user's model."""
    return MODELS.get(model) if isinstance(model, str) else None


def ppo_defaults(model: Any) -> dict[str, Any]:
    """PPO's default hyperparameters for a model (a built-in name, or anything else)."""
    declared = declaration(model)
    return {**PPO_DEFAULTS, **(declared.ppo if declared else {})}


def declared_normalization(model: Any) -> bool | str:
    """How PPO standardises a model's observations by default (a built-in's declaration):
    False, True (all of them) or "task" (only the task's part)."""
    declared = declaration(model)
    return declared.normalize_observations if declared else False


def task_observation_width(task: Any) -> int:
    """The width of a task's own observation, which follows the arm's proprioception (0 for
    an env that is not an `HCIEnv`: it declares none)."""
    try:
        return sum(envs.task_class(task).task_class.task_obs_parts)
    except EnvConfigError:
        return 0


class LinearDecay:
    """A learning rate falling linearly from `initial` to 0 over the training (SB3 calls it with
    the share of the budget still to train; a resumed trial continues the same line)."""

    def __init__(self, initial: float) -> None:
        self.initial = initial

    def __call__(self, progress_remaining: float) -> float:
        return self.initial * progress_remaining


def with_normalizer(kwargs: dict[str, Any], how: bool | str, task: Any) -> dict[str, Any]:
    """PPO's keyword arguments with the observation normaliser as the policy's features
    extractor (`how`: True for all of the observation, "task" for the task's part; False:
    the arguments unchanged)."""
    if not how:
        return kwargs
    policy = {**kwargs.get("policy_kwargs", {}), "features_extractor_class": ObservationNormalizer}
    if how == "task":
        width = task_observation_width(task)
        if not width:
            raise EnvConfigError(
                f"train.normalize_observations: task (given, or the model's default when "
                f"unset): {task!r} declares no observation of its own (task_obs_parts) to "
                "standardise; set train.normalize_observations to true or false"
            )
        policy["features_extractor_kwargs"] = {"last": width}
    return {**kwargs, "policy_kwargs": policy}


def algorithm_kwargs(spec: SweepSpec) -> dict[str, Any]:
    """The algorithm's keyword arguments for a spec: PPO's defaults for the model, the spec's
    hyperparameters over them, the learning rate's schedule (`train.learning_rate_schedule`)
    and the observation normaliser as the policy's features extractor with
    `train.normalize_observations` (true, "task"; unset: the model's default)."""
    ppo = spec.train.algorithm == "PPO"
    kwargs = ppo_defaults(spec.model) if ppo else {}
    kwargs = {**kwargs, **spec.train.hyperparameters}
    if spec.train.learning_rate_schedule == "linear":
        algorithm = ALGORITHMS[spec.train.algorithm]
        default = inspect.signature(algorithm).parameters["learning_rate"].default
        kwargs["learning_rate"] = LinearDecay(float(kwargs.get("learning_rate", default)))
    how = spec.train.normalize_observations
    if how is None:
        how = ppo and declared_normalization(spec.model)
    return with_normalizer(kwargs, how, spec.task)


def model_defaults(model: Any, hyperparameters: dict[str, Any] | None = None) -> dict[str, Any]:
    """What `default_ppo` trains a model with, for a benchmark's record: PPO's
    hyperparameters (`hyperparameters` over the model's), the observation normalisation and
    the number of envs it declares."""
    return {
        **ppo_defaults(model),
        **(hyperparameters or {}),
        "normalize_observations": declared_normalization(model),
        "n_envs": declared_n_envs(model),
    }


def default_ppo(
    model: Any, venv: BatchedVecEnv, seed: int, hyperparameters: dict[str, Any] | None = None
) -> PPO:
    """PPO with a model's defaults (its normalisation included; `hyperparameters` over its
    PPO defaults) and no log files, for the benchmarks and tests that train without a sweep;
    train it with `learn`."""
    ppo = {**ppo_defaults(model), **(hyperparameters or {})}
    kwargs = with_normalizer(ppo, declared_normalization(model), venv.task)
    return without_log_files(PPO("MlpPolicy", venv, seed=seed, verbose=0, **kwargs))


def learn(model: Any, steps: int, callback: BaseCallback | None = None, **kwargs: Any) -> None:
    """Train `steps` more steps, continuing the model's step count, with the normaliser's
    updates when its policy has one."""
    if normalizers(model.policy):
        callback = CallbackList([c for c in (callback, NormalizerUpdate()) if c is not None])
    model.learn(steps, callback=callback, reset_num_timesteps=False, **kwargs)


CHECKPOINT = "checkpoint.zip"
CURVE = "curve.json"
ATTEMPTS = "attempts.json"
FINAL_MODEL = "final_model.zip"
EVALUATION = "evaluation.json"
TENSORBOARD = "tb"
LOCK_WAIT_S = 300.0  # how long a trial waits for an earlier run of itself to be stopped

log = logging.getLogger(__name__)
Reporter = Callable[[int, float], bool]  # (step, objective) -> should the trial be pruned


class TrialFailed(SweeperError):
    """The trial cannot produce a result; the message is the reason recorded in the store."""


class TrialPruned(SweeperError):
    """The pruner stopped the trial on its intermediate objective."""


def write_atomic(path: Path, text: str) -> None:
    """Replace `path` with `text` in one step: a process killed meanwhile leaves the old file."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


@contextlib.contextmanager
def exclusive(directory: Path, wait_s: float = LOCK_WAIT_S) -> Iterator[None]:
    """Hold the trial folder's lock: a run of a trial whose earlier run is still being stopped
    (the worker of a killed driver, say) waits for it instead of writing the same files."""
    with open(directory / "trial.lock", "w") as lock:
        deadline = time.monotonic() + wait_s
        while True:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    raise TrialFailed(
                        f"another process still runs this trial in {directory} "
                        f"after {wait_s:.0f} s"
                    ) from None
                time.sleep(0.5)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def hci_task(spec: SweepSpec) -> type[HCIEnv] | None:
    """The spec's task class when it is an `HCIEnv` (built-in or added), else None."""
    cls = env_class(spec.task)
    return cls if isinstance(cls, type) and issubclass(cls, HCIEnv) else None


def make_env(spec: SweepSpec, reward: RewardConfig, evaluation: bool = False) -> gym.Env:
    """One env of the spec's task: built-in name, `package.module:EnvClass` or gymnasium id;
    an evaluation env takes `evaluation.task_kwargs` over the task's."""
    kwargs = {**spec.task_kwargs, **(spec.evaluation.task_kwargs if evaluation else {})}
    task = hci_task(spec)
    if task is not None:
        return envs.make(task, model=spec.model, reward=reward, **kwargs)
    if ":" in spec.task:
        return env_class(spec.task)(reward=reward, **kwargs)
    return gym.make(spec.task, reward=reward, **kwargs).unwrapped


def make_vec_env(spec: SweepSpec, reward: RewardConfig, seed: int) -> VecEnv:
    """The training VecEnv: batched on mujoco.batch for `HCIEnv` tasks whose behaviour is
    all in their simulation class, else DummyVecEnv (an env class with an `__init__` of its
    own would be bypassed by the batched one)."""
    n = spec.train.n_envs
    task = hci_task(spec)
    if task is not None and task.__init__ is HCIEnv.__init__:
        return BatchedVecEnv(
            task, n, model=spec.model, reward=reward, seed=seed * 1000, **spec.task_kwargs
        )
    venv = DummyVecEnv([lambda: make_env(spec, reward) for _ in range(n)])
    venv.seed(seed * 1000)
    return venv


def check_weights(applied: dict[str, float] | None, reward: RewardConfig, where: str) -> None:
    """Fail the trial when the env did not apply exactly the weights the trial asked for."""
    wanted = reward.weights()
    if applied is None:
        raise TrialFailed(f"{where} did not report info['reward_weights']; see the env contract")
    differ = {k: (v, applied.get(k)) for k, v in wanted.items() if applied.get(k) != v}
    if differ:
        detail = ", ".join(f"{k}: asked {a}, applied {b}" for k, (a, b) in differ.items())
        raise TrialFailed(f"swept weights did not reach the reward in {where} ({detail})")


def evaluate_trial(
    model: Any, env: gym.Env, episodes: int, seed: int, deterministic: bool = True
) -> dict[str, Any]:
    """`envs.evaluation.evaluate`, failing the trial when the physics diverges."""
    try:
        return evaluate(model, env, episodes, seed, deterministic)
    except PhysicsError as exc:
        raise TrialFailed(str(exc)) from exc


class TrialCallback(BaseCallback):
    """Periodic evaluation (reported for pruning), checkpoints and checks of every step's info."""

    def __init__(self, runner: TrialRunner) -> None:
        super().__init__()
        self.runner = runner
        self.next_eval = runner.next_multiple(runner.spec.train.eval_every)
        self.next_checkpoint = runner.next_multiple(runner.spec.train.checkpoint_every)
        self.checked = False

    def _on_step(self) -> bool:
        infos = self.locals.get("infos", [])
        if not self.checked and infos:
            check_weights(infos[0].get("reward_weights"), self.runner.reward, "the training env")
            self.checked = True
        for info in infos:
            if "physics_error" in info:
                raise TrialFailed(info["physics_error"])
        steps = self.num_timesteps
        if steps >= self.next_checkpoint:
            self.runner.save_checkpoint(self.model)
            self.next_checkpoint += self.runner.spec.train.checkpoint_every
        if steps >= self.next_eval:
            self.next_eval += self.runner.spec.train.eval_every
            if self.runner.intermediate(self.model, steps):
                raise TrialPruned(f"pruned at step {steps}")
            return not self.runner.reached_stop_at()
        return True

    def _on_rollout_end(self) -> None:
        self.runner.note_progress(self.num_timesteps)


class TrialRunner:
    """Trains and evaluates one (reward, seed) in its artifact folder (a local path or URL:
    files are written in a local folder and stored there after each write)."""

    def __init__(
        self,
        spec: SweepSpec,
        reward: dict[str, Any],
        seed: int,
        trial_dir: Path | str,
        report: Reporter | None = None,
    ) -> None:
        self.spec = spec
        self.reward = RewardConfig.from_dict(reward)
        self.seed = seed
        self.files = TrialFolder(str(trial_dir))
        self.dir = self.files.local
        self.report = report
        self.curve: list[list[float]] = []
        self.start_steps = 0
        self.attempts: list[list[int]] = []

    def note_progress(self, steps: int) -> None:
        """Record how far this attempt trained (`attempts.json`: [start, reached] per run of
        the trial), so that the work lost to interruptions can be counted."""
        self.attempts[-1][1] = steps
        self._write(ATTEMPTS, json.dumps(self.attempts))

    def _write(self, name: str, text: str) -> None:
        """Replace the trial's file `name` locally and in its store, each in one step."""
        write_atomic(self.dir / name, text)
        self.files.push(name)

    def next_multiple(self, every: int) -> int:
        return (self.start_steps // every + 1) * every

    def save_checkpoint(self, model: Any) -> None:
        tmp = self.dir / f"checkpoint.{os.getpid()}.tmp.zip"
        model.save(tmp)
        # progress first: a kill between the two leaves attempts.json at or past the checkpoint,
        # so the steps counted as trained are never fewer than the steps trained
        self.note_progress(int(model.num_timesteps))
        os.replace(tmp, self.dir / CHECKPOINT)
        self.files.push(CHECKPOINT)
        self._write(CURVE, json.dumps(self.curve))
        self.files.push(TENSORBOARD)

    def intermediate(self, model: Any, steps: int) -> bool:
        """Evaluate at a checkpoint of the learning curve; True when the trial should stop."""
        result = evaluate_trial(
            model, self.eval_env, self.spec.evaluation.episodes, self.spec.evaluation.seed
        )
        value = result["metrics"].get(self.spec.objective_metric, float("nan"))
        self.curve.append([steps, value])
        self._write(CURVE, json.dumps(self.curve))
        return bool(self.report and self.report(steps, value))

    def reached_stop_at(self) -> bool:
        """Whether the latest evaluation reached `train.stop_at` (training ends there)."""
        stop_at = self.spec.train.stop_at
        return stop_at is not None and bool(self.curve) and self.curve[-1][1] >= stop_at

    def _load_checkpoint(self, algorithm: type, venv: VecEnv) -> Any:
        """The model of the latest checkpoint; None (and the file set aside as
        checkpoint.unreadable.zip) when it cannot be read, so the trial starts over instead of
        failing on every run."""
        checkpoint = self.dir / CHECKPOINT
        try:
            return algorithm.load(checkpoint, env=venv, device=self.spec.train.device)
        except Exception as exc:
            os.replace(checkpoint, self.dir / "checkpoint.unreadable.zip")
            log.warning(
                "checkpoint %s is unreadable (%s); training from the start", checkpoint, exc
            )
            return None

    def run(self) -> TrialResult:
        """Train (from the stored checkpoint, if any), evaluate, return the result record.

        A local folder is also locked: the store's lease is the driver's, so a worker of a
        taken-over trial (its driver killed) may still write there while it is being stopped."""
        self.dir.mkdir(parents=True, exist_ok=True)
        try:
            with contextlib.nullcontext() if self.files.remote else exclusive(self.dir):
                self.files.pull(CHECKPOINT, CURVE, ATTEMPTS, TENSORBOARD)
                return self._run()
        except ArtifactError as exc:
            raise TrialFailed(str(exc)) from exc
        finally:
            self.files.close()

    def _run(self) -> TrialResult:
        torch.set_num_threads(1)
        write_atomic(self.dir / "worker.pid", str(os.getpid()))
        t0, c0 = time.time(), time.process_time()
        venv = make_vec_env(self.spec, self.reward, self.seed)
        if self.spec.train.normalize_returns:
            venv = with_normalized_returns(venv, algorithm_kwargs(self.spec).get("gamma", 0.99))
        self.eval_env = make_env(self.spec, self.reward, evaluation=True)
        model = self._model(venv)
        self._start_attempt()
        self._train(model)
        final = self._final_evaluation(model)
        return self._result(model, final, t0, c0)

    def _model(self, venv: VecEnv) -> Any:
        """The model to train: the stored checkpoint's (with the learning curve so far), or a
        new one with the algorithm's defaults for the model and the spec's hyperparameters."""
        spec = self.spec
        algorithm = ALGORITHMS[spec.train.algorithm]
        checkpoint = self.dir / CHECKPOINT
        model = self._load_checkpoint(algorithm, venv) if checkpoint.exists() else None
        if model is not None:
            self.start_steps = model.num_timesteps
            if (self.dir / CURVE).exists():
                self.curve = json.loads((self.dir / CURVE).read_text())
            return model
        kwargs = algorithm_kwargs(spec)
        return algorithm(
            "MlpPolicy",
            venv,
            seed=self.seed,
            device=spec.train.device,
            tensorboard_log=str(self.dir / TENSORBOARD),
            verbose=0,
            **kwargs,
        )

    def _start_attempt(self) -> None:
        """Add this run of the trial to `attempts.json`, starting where the checkpoint is."""
        if (self.dir / ATTEMPTS).exists():
            self.attempts = json.loads((self.dir / ATTEMPTS).read_text())
        self.attempts.append([self.start_steps, self.start_steps])
        self.note_progress(self.start_steps)

    def _train(self, model: Any) -> None:
        """Train the steps left to `total_timesteps` (or until an evaluation reaches
        `train.stop_at`); NaN in the policy fails the trial."""
        remaining = self.spec.train.total_timesteps - self.start_steps
        try:
            if remaining > 0 and not self.reached_stop_at():
                learn(model, remaining, TrialCallback(self), tb_log_name="train")
        except ValueError as exc:  # torch distributions reject NaN parameters
            if "nan" in str(exc).lower():
                raise TrialFailed(f"training diverged: NaN in the policy ({exc})") from exc
            raise

    def _final_evaluation(self, model: Any) -> dict[str, Any]:
        """Store the final model and checkpoint, evaluate with the paper's protocol, check the
        applied weights and store the evaluation's episodes."""
        model.save(self.dir / FINAL_MODEL)
        self.files.push(FINAL_MODEL)
        self.save_checkpoint(model)
        evaluation = self.spec.evaluation
        final = evaluate_trial(
            model, self.eval_env, evaluation.episodes, evaluation.seed, evaluation.deterministic
        )
        check_weights(final["applied_weights"], self.reward, "the evaluation env")
        self._write(EVALUATION, json.dumps(final["episodes"], default=float))
        return final

    def _result(self, model: Any, final: dict[str, Any], t0: float, c0: float) -> TrialResult:
        """The trial's result record (`t0`, `c0`: wall and CPU clocks at its start)."""
        objective = final["metrics"].get(self.spec.objective_metric)
        if objective is None:
            raise TrialFailed(
                f"objective {self.spec.objective_metric!r} is not among the env's episode "
                f"metrics ({', '.join(final['metrics'])})"
            )
        return TrialResult(
            objective=float(objective),
            metrics=final["metrics"],
            diagnostics=final["diagnostics"],
            applied_weights=final["applied_weights"],
            effort_coefficients=self.eval_env.unwrapped.sim.effort.coefficients.to_dict(),
            curve=self.curve,
            steps=int(model.num_timesteps),
            resumed_from=self.start_steps,
            attempts=self.attempts,
            wall_s=time.time() - t0,
            cpu_s=time.process_time() - c0,
            node=socket.gethostname(),
            artifacts={
                "dir": str(self.dir) if not self.files.remote else self.files.location,
                "model": self.files.url(FINAL_MODEL),
                "tensorboard": self.files.url(TENSORBOARD),
                "evaluation": self.files.url(EVALUATION),
            },
        )


def run_trial(
    spec: SweepSpec,
    reward: dict[str, Any],
    seed: int,
    trial_dir: Path | str,
    report: Reporter | None = None,
) -> TrialResult:
    """Train and evaluate one trial; returns its result."""
    return TrialRunner(spec, reward, seed, trial_dir, report).run()
