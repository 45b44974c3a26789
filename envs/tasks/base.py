"""The shared core of every task: n simulations of one task stepped together on `mujoco.batch`.

`TaskSim` owns the control loop (20 Hz, muscle excitations as actions), the proprioceptive
observation (`envs.tasks.observation`), reward composition (eq. 1 of the paper), trial
bookkeeping and the episode metrics and diagnostics (`envs.tasks.records`). A task subclass
adds its objects to the scene and implements `reset_task`, `task_observation` and `update`
over arrays of all simulations. The single gymnasium env
(`HCIEnv`) is a `TaskSim` with n = 1 and the batched VecEnv (`envs.vector`) one with n > 1, so
both run the same task code; the single env composes the reward and the info in Python numbers
(`step_one`), which is faster for one simulation and tested to agree step for step.

On arrays of a few numbers a numpy call costs far more than its arithmetic, and operands of
mixed dtypes or a new result array add to that cost: per-step operations use operands of one
dtype (step counters are floats) and the observation is written in place into one buffer.
"""

from __future__ import annotations

import inspect
import typing
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import mujoco.batch
import numpy as np

from envs.errors import EnvConfigError
from envs.models import ArmModel, load_model, muscle_actuators
from envs.rewards import (
    AUTHORS_EFFORT,
    TERM_NAMES,
    Effort,
    EffortCoefficients,
    RewardConfig,
    compose,
    distance_term,
)
from envs.tasks.declaration import Option, TaskDeclaration, check_options
from envs.tasks.observation import BatchState, ObservedArm, Proprioception, as_slice
from envs.tasks.records import EpisodeRecords

CONTROL_HZ = 20.0
FINGERTIP_RADIUS = 0.012  # m: the end effector's contact sphere
FINGERTIP_BIT = 4  # contact bit of objects that only the end effector touches (key caps)
VEL_STAGE = mujoco.mjtStage.mjSTAGE_VEL
MAX_QVEL = 1e3  # rad/s: a simulation faster than this has diverged


@dataclass
class StepOutcome:
    """What a task reports for every simulation after a control step (arrays of length n)."""

    bonus: np.ndarray  # f_bonus: 1.0 in a goal state
    distance: np.ndarray  # d for f_distance (m)
    surface_distance: np.ndarray  # distance to the target surface, 0 inside (metric)
    inside: np.ndarray  # bool: end effector inside the target
    # a task's further weighted terms: (name, weight, sign, raw (n,)); term = sign * weight * raw
    extra: tuple[tuple[str, float, float, np.ndarray], ...] = ()


# what a control step yields before the reward: (clipped excitations, end-effector positions,
# the task's outcome, which simulations diverged)
Advance = tuple[np.ndarray, np.ndarray, StepOutcome, np.ndarray]


@dataclass(frozen=True)
class Marker:
    """A visual-only sphere for pictures of the task (a target the physics does not contain)."""

    pos: np.ndarray
    radius: float
    rgba: tuple[float, float, float, float]


class TaskSim(EpisodeRecords):
    """n simulations of one task. Subclasses set the class attributes (`declaration` first)
    and the four hooks; their keyword-only `__init__` parameters are the task's options."""

    declaration: ClassVar[TaskDeclaration]
    episode_seconds: ClassVar[float] = 10.0  # hard limit of an episode
    n_trials: ClassVar[int] = 0  # 0: the episode is one continuous trial (tracking)
    trial_seconds: ClassVar[float] = 4.0
    task_obs_parts: ClassVar[tuple[int, ...]] = ()  # widths of the task's observation parts
    substep_sensors: ClassVar[bool] = False  # True: `update` receives per-substep sensordata
    # read by SB3's VecEnv (get_attr("render_mode") in BatchedVecEnv); pictures: envs.render
    render_mode: ClassVar[str | None] = None

    def __init__(
        self,
        n: int = 1,
        model: str | dict | ArmModel = "arm",
        reward: RewardConfig | dict | None = None,
        seed: int | None = None,
        nthread: int = 1,
    ) -> None:
        if reward is None:
            reward = RewardConfig()
        elif isinstance(reward, dict):
            reward = RewardConfig.from_dict(reward)
        self.reward_config = reward
        self.n = n
        given = load_model(model)
        # the task adds its objects to a copy: a model the caller passed stays as it was
        self.arm = replace(given, spec=given.spec.copy())
        spec = self.arm.spec
        arm_joints = [j.name for j in spec.joints]
        own_sensors = len(spec.sensors)  # the model's; the task's follow them
        self._add_end_effector_geom(spec)
        self.build_scene(spec)
        try:
            self.model = spec.compile()
        except Exception as exc:
            raise EnvConfigError(f"task {self.name!r} on model {self.arm.name!r}: {exc}") from exc
        m = self.model
        self.frame_skip = max(1, round(1.0 / (m.opt.timestep * CONTROL_HZ)))
        self.dt = m.opt.timestep * self.frame_skip
        self.muscles = muscle_actuators(m)
        self.muscle_ctrl = as_slice(self.muscles.tolist())  # the same, cheaper to index with
        # the task's sensors (`update`'s per-substep sensordata), after the model's own
        first = int(m.sensor_adr[own_sensors]) if m.nsensor > own_sensors else 0
        self.task_sensors = slice(first, None) if first else None  # None: all are the task's
        observed = ObservedArm.find(
            m, self.arm.end_effector, arm_joints, self.observed_muscles(), self.arm.shoulder
        )
        self.start_pose_qpos = [observed.qpos]  # every arm starts in the start pose
        self.start_qpos = self.arm.start_qpos  # the model's (None: its reference pose)
        work = [m.joint(j).dofadr[0] for j in self.arm.work_joints or arm_joints]
        self._bind_batch(n, nthread)
        self.effort = Effort(
            reward.effort_model, n, m.nv, self.dt, np.array(work, dtype=int), self._effort_c()
        )
        self.weights = reward.weights()
        self.signed_weights = reward.signed_weights()
        self.signed_weight_values = tuple(self.signed_weights.tolist())  # for step_one
        self.episode_steps = int(round(self.episode_seconds / self.dt))
        self.trial_steps_max = int(round(self.trial_seconds / self.dt))
        self.trial_limit = np.full(n, float(self.trial_steps_max))  # the same, as an operand
        self.rngs = [np.random.default_rng(None if seed is None else seed + i) for i in range(n)]
        nact = len(self.muscles)
        # operands of the per-step numpy calls as arrays of the operands' shape: numpy's cost
        # per call on a few numbers is lowest without Python scalars or broadcasting
        self.no_excitation, self.full_excitation = np.zeros((n, nact)), np.ones((n, nact))
        self.observe(self.proprioception_of(observed))
        self.obs_dim = self.proprioception.buffer.shape[1]
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (self.obs_dim,), np.float32)
        self.action_space = gym.spaces.Box(0.0, 1.0, (nact,), np.float32)
        self._init_bookkeeping()

    def proprioception_of(self, arm: ObservedArm) -> Proprioception:
        """The observation of `arm` in this batch (a two-hand task makes one per hand)."""
        state = BatchState(self.qpos, self.qvel, self.qacc, self.act, self.site_xpos)
        where = f"task {self.name!r} on model {self.arm.name!r}"
        return Proprioception(arm, state, self.task_obs_parts, where)

    def observe(self, proprioception: Proprioception) -> None:
        """Observe its arm from now on."""
        self.proprioception = proprioception
        self.ee_xpos = proprioception.ee_xpos  # the observed end effector, read by the tasks

    def observation(self) -> np.ndarray:
        """The observed arm's proprioception followed by the task's observation."""
        proprioception = self.proprioception
        proprioception.write()
        self.task_observation(proprioception.task_parts)
        return proprioception.buffer.astype(np.float32)

    def _bind_batch(self, n: int, nthread: int) -> None:
        """The batch of n simulations and views of its arrays (made once, used every step)."""
        self.batch = mujoco.batch.Batch(self.model, n, nthread=nthread, persistent=True)
        b = self.batch
        self.qpos, self.qvel, self.act = b.bind("qpos"), b.bind("qvel"), b.bind("act")
        self.ctrl, self.qacc = b.bind("ctrl"), b.bind("qacc")
        self.site_xpos, self.tau = b.bind("site_xpos"), b.bind("qfrc_actuator")
        # counters of MuJoCo's bad qpos, qvel and qacc warnings (a view, cleared by reset)
        unstable = [mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQACC]
        self.unstable_warnings = b.warning[:, int(unstable[0]) : int(unstable[1]) + 1, 1]

    @property
    def name(self) -> str:
        """The task's name (its declaration's)."""
        return self.declaration.name

    @classmethod
    def options(cls) -> tuple[Option, ...]:
        """The task's options: its `__init__`'s keyword-only parameters with their declared
        docs."""
        hints = typing.get_type_hints(cls.__init__)
        params = inspect.signature(cls.__init__).parameters.values()
        docs = cls.declaration.option_docs
        return tuple(
            Option(p.name, hints.get(p.name, Any), p.default, docs.get(p.name, ""))
            for p in params
            if p.kind == p.KEYWORD_ONLY
        )

    @classmethod
    def check_kwargs(cls, task_kwargs: dict[str, Any]) -> None:
        """Refuse keyword arguments that are not options of the task (nearest name given)."""
        check_options(cls.options(), task_kwargs, f"{cls.declaration.name} option")

    # ----------------------------------------------------------------- task hooks
    def build_scene(self, spec: mujoco.MjSpec) -> None:
        """Add the task's bodies, sites and sensors to the model spec."""

    def reset_task(self, i: int) -> None:
        """Start a new episode's task state for simulation i (draw from self.rngs[i])."""

    def new_trial(self, i: int) -> None:
        """Start the next trial of simulation i (trial tasks)."""

    def task_observation(self, parts: tuple[np.ndarray, ...]) -> None:
        """Write the task's own observation into `parts`, views of the observation after the
        proprioception: one per width in `task_obs_parts`, (n, k), or (n,) for a width of 1."""

    def update(self, tip: np.ndarray, sensors: np.ndarray | None) -> StepOutcome:
        """Advance the task after a control step; call `self.end_trial` for finished trials."""
        raise NotImplementedError

    def task_diagnostics(self, i: int) -> dict[str, float]:
        """Task-specific behaviour diagnostics of simulation i's finished episode."""
        return {}

    def markers(self, i: int) -> list[Marker]:
        """Visual-only spheres showing simulation i's targets in rendered pictures."""
        return []

    def observed_muscles(self) -> np.ndarray:
        """The muscle actuators whose activations are observed at first (all of them)."""
        return self.muscles

    def _effort_c(self) -> EffortCoefficients:
        """The arm's effort coefficients; the authors' MoBL values, with a warning, for a model
        that has not been calibrated."""
        if self.arm.effort is not None:
            return self.arm.effort
        if self.reward_config.effort_model != "zero":
            warnings.warn(
                f"model {self.arm.name!r} has no calibrated effort coefficients; using the "
                "paper's authors' values for a MoBL-class arm (calibrate it with "
                "benchmarks/calibrate_effort.py, then give the model effort=...)",
                stacklevel=3,
            )
        return AUTHORS_EFFORT

    # ---------------------------------------------------------------- the control loop
    def reset(self, ids: np.ndarray | list[int] | None = None) -> np.ndarray:
        """Reset the given simulations (all by default); returns the observations of all."""
        ids = np.arange(self.n) if ids is None else np.asarray(ids, dtype=int)
        self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        if self.start_qpos is not None:
            for i in ids:
                for arm_qpos in self.start_pose_qpos:
                    self.qpos[i, arm_qpos] = self.start_qpos
        self.batch.forward(ids)
        self.effort.reset(ids, self.qacc, self.tau)
        tip = self.ee_xpos
        for i in ids:
            self._reset_bookkeeping(i, tip[i])
            self.reset_task(i)
            if self.n_trials:
                self.new_trial(i)
        return self.observation()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        """One control step of all simulations.

        Returns (reward, terminated, truncated, infos); observations follow from
        `observation()`. Finished simulations are not reset here.
        """
        u, tip, out, diverged = self._advance(actions)
        effort = self.effort.step(u, self.qacc, self.qvel, self.tau)
        fdist = distance_term(out.distance, self.reward_config.distance_kind)
        reward, weighted, raw = compose(self.signed_weights, out.bonus, fdist, effort)
        for _, weight, sign, extra_raw in out.extra:
            reward = reward + sign * weight * extra_raw
        self._track_metrics(tip, out)
        done = self.finished | diverged | (self.t >= self.episode_steps)
        terminated = self.terminal & done
        truncated = done ^ terminated
        infos = [
            self._info(w, r, out.extra, i)
            for i, (w, r) in enumerate(zip(weighted.tolist(), raw.tolist()))
        ]
        for i in done.nonzero()[0].tolist():
            self._add_episode_end(i, infos[i], bool(diverged[i]))
        return reward, terminated, truncated, infos

    def step_one(self, action: np.ndarray) -> tuple[float, bool, bool, dict]:
        """`step` of a single simulation (n = 1) with Python numbers: the same task hooks and
        the same arithmetic, without the per-call cost of numpy on arrays of one row.

        Returns (reward, terminated, truncated, info).
        """
        u, tip, out, diverged = self._advance(action)
        effort = float(self.effort.step(u, self.qacc, self.qvel, self.tau)[0])
        bonus = float(out.bonus[0])
        fdist = float(distance_term(out.distance[0], self.reward_config.distance_kind))
        wb, wd, we = self.signed_weight_values
        info = self._info(
            (bonus * wb, fdist * wd, effort * we), (bonus, fdist, effort), out.extra, 0
        )
        terms = info["reward_terms"]
        b, d, e = TERM_NAMES
        reward = terms[b] + terms[d] + terms[e]
        for name, *_ in out.extra:
            reward = reward + terms[name]
        t = int(self.t[0])  # _track_metrics for one simulation
        self.surface_sum[0] += out.surface_distance[0]
        self.inside_steps[0] += out.inside[0]
        self.tip_history[0, min(t, self.episode_steps)] = tip[0]
        self.inside_history[0, min(t, self.episode_steps)] = out.inside[0]
        done = bool(self.finished[0]) or bool(diverged[0]) or t >= self.episode_steps
        terminated = done and bool(self.terminal[0])
        if done:
            self._add_episode_end(0, info, bool(diverged[0]))
        return reward, terminated, done and not terminated, info

    def _advance(self, actions: np.ndarray) -> Advance:
        """Apply the muscle excitations, step the physics a control period and the task.

        Returns (clipped excitations, end-effector positions, the task's outcome, diverged).
        """
        # (n, nu) float64 operands: a single env's (nu,) float32 action broadcasts to one row
        u = np.minimum(np.maximum(actions, self.no_excitation), self.full_excitation)
        self.ctrl[:, self.muscle_ctrl] = u
        sensors = None
        if self.substep_sensors:
            sensors = self.batch.rollout(self.frame_skip, record=("sensordata",))["sensordata"]
            if self.task_sensors is not None:
                sensors = sensors[..., self.task_sensors]
            self.batch.forward(stage=VEL_STAGE)
        else:
            self.batch.step(nstep=self.frame_skip, stage=VEL_STAGE)
        diverged = self._diverged()
        tip = self.ee_xpos.copy()
        # rebinding (not +=): in-place numpy operations cost more on arrays of one row
        self.t = self.t + self.one_step
        self.trial_t = self.trial_t + self.one_step
        return u, tip, self.update(tip, sensors), diverged

    def _add_episode_end(self, i: int, info: dict, diverged: bool) -> None:
        """Put simulation i's episode metrics and diagnostics into its info."""
        info["episode_metrics"] = self.episode_metrics(i)
        info["episode_diagnostics"] = self.episode_diagnostics(i)
        if diverged:
            info["physics_error"] = (
                f"physics diverged in {self.name} at step {int(self.t[i])} (joint velocity not "
                "finite or above 1000 rad/s, or a state MuJoCo found unstable and reset)"
            )

    def _diverged(self) -> np.ndarray:
        """Whether each simulation's joint velocities are non-finite or above 1000 rad/s, or
        MuJoCo reset it for a bad position, velocity or acceleration (it warns and restarts the
        simulation from the model's initial state)."""
        reset = self.unstable_warnings
        # the usual case in one check for all simulations (False for NaN)
        if np.vdot(self.qvel, self.qvel) < MAX_QVEL**2 and not np.count_nonzero(reset):
            return self.none_diverged
        return ~(np.abs(self.qvel).max(axis=1) < MAX_QVEL) | reset.any(axis=1)

    def _info(
        self, weighted: Sequence[float], raw: Sequence[float], extra: Sequence[tuple], i: int
    ) -> dict:
        """Simulation i's info: its reward terms weighted (they sum to its reward), raw, and
        the weights applied, the task's extra terms (`StepOutcome.extra`) included. Both step
        paths build their infos here; every info gets its own dicts (a user may keep infos,
        gymnasium's checker tests it)."""
        b, d, e = TERM_NAMES
        info = {
            "reward_terms": {b: weighted[0], d: weighted[1], e: weighted[2]},
            "reward_raw": {b: raw[0], d: raw[1], e: raw[2]},
            "reward_weights": {**self.weights},
        }
        for name, weight, sign, extra_raw in extra:
            value = float(extra_raw[i])
            info["reward_terms"][name] = sign * weight * value
            info["reward_raw"][name] = value
            info["reward_weights"][name] = weight
        return info

    def _add_end_effector_geom(self, spec: mujoco.MjSpec) -> None:
        """A small contact sphere at the end-effector site, so tasks can sense touches by it."""
        site = spec.site(self.arm.end_effector)
        if site is None:
            raise EnvConfigError(f"model {self.arm.name!r} has no site {self.arm.end_effector!r}")
        body = site.parent
        body.add_geom(
            name="ee_contact",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[FINGERTIP_RADIUS, 0, 0],
            pos=site.pos,
            mass=0.01,
            contype=2 | FINGERTIP_BIT,  # touches what the arm touches, and fingertip-only parts
            conaffinity=0,
            rgba=[0.9, 0.5, 0.4, 1],
        )
