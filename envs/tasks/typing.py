"""Keyboard typing: press the target key of a physical keyboard, the key's position given.

The keyboard has a QWERTY layout (three staggered letter rows and a space bar) of real key
bodies on sprung slide joints; a key registers when it is pushed past its activation depth,
by whatever touches it. Training (`hands=1`): one right hand, one target key per episode, the
episode ends on the correct press or after 3 s (`keys_per_episode` chains keys, and with
`stop_at_mistake=False` a wrong press or time-out moves on to the next key). Typing
(`phrase=True`): a phrase is typed key by key without resetting the arm, every press (correct
or not) is typed, and the episode's `cer` is the character error rate. With `hands=2` a
mirrored left arm joins and each key is typed by the nearer hand, driven by the same one-hand
policy through mirrored observations. The keyboard's layout and bodies: `envs.tasks.keyboard`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from envs.errors import EnvConfigError
from envs.models.mirror import mirror_arm
from envs.phrases import EVAL_PHRASES, N_EVAL, PHRASES, levenshtein
from envs.tasks.base import VEL_STAGE, Advance, Marker, StepOutcome, TaskSim
from envs.tasks.declarations import TYPING
from envs.tasks.env import HCIEnv
from envs.tasks.keyboard import (
    KEYBOARD_HALF_DEPTH,
    KEYBOARD_OFFSET,
    KEYS,
    SPACE_INDEX,
    add_keyboard,
    key_names,
    key_positions,
)
from envs.tasks.observation import ObservedArm, Proprioception
from envs.tasks.posture import reaching_posture
from envs.tasks.records import row_norm

# the target key's offset from the fingertip is observed in units of 10 cm: in metres, the few
# centimetres that tell the target from its neighbour were small inputs, and the policy learned
# to aim more slowly (CER 0.145 instead of 0.113 at 2M steps, one seed)
OFFSET_SCALE = 10.0
HOME_HOVER = 0.02  # m: how high above j's top the fingertip starts (`start_over_home_row`)


@dataclass(frozen=True)
class Hand:
    """One typing hand: its observation, its muscles' columns of the excitations and the scale
    of its observed target offset (mirrored for the left hand)."""

    proprioception: Proprioception
    muscle_cols: slice
    offset_scale: np.ndarray


class TypingSim(TaskSim):
    """Keyboard in front of the body, centred on its midline, on a table at key height."""

    declaration = TYPING
    n_trials = 1
    trial_seconds = 3.0
    episode_seconds = 3.0
    # target key point - fingertip (scaled), target key depth, deepest other key, time in trial
    task_obs_parts = (3, 1, 1, 1)

    def __init__(
        self,
        n: int = 1,
        *,
        hands: int = 1,
        phrase: bool = False,
        key_pitch: float = 0.045,
        activation_depth: float = 0.006,
        key_travel: float = 0.008,
        key_stiffness: float = 600.0,
        keys_per_episode: int = 1,
        keyboard_jitter: float = 0.0,
        stop_at_mistake: bool = True,
        rest_between_keys: float = 0.0,
        keyboard_offset: tuple[float, float] = KEYBOARD_OFFSET,
        start_over_home_row: bool = False,
        start_at_near_edge: bool = False,
        retry_after_mistake: bool = False,
        mistake_seconds: float = 0.0,
        keys_by_frequency: bool = False,
        desk: bool = False,
        **kwargs: Any,
    ) -> None:
        if start_over_home_row and start_at_near_edge:
            raise EnvConfigError(
                "typing: start_over_home_row and start_at_near_edge are two start postures;"
                " set one of them"
            )
        _check_options(
            n,
            hands=hands,
            activation_depth=activation_depth,
            key_travel=key_travel,
            keyboard_jitter=keyboard_jitter,
            keyboard_offset=keyboard_offset,
            keys_per_episode=keys_per_episode,
            rest_between_keys=rest_between_keys,
            retry=retry_after_mistake,
            mistake_seconds=mistake_seconds,
        )
        self.jitter = keyboard_jitter
        self.desk = desk
        self.offset = tuple(float(v) for v in keyboard_offset)
        self.hands, self.phrase_mode = hands, phrase
        self.stop_at_mistake = stop_at_mistake
        # practice that goes on after a mistake ends as a truncation, as phrase typing goes on
        # there: as a terminal state its end stopped the distance cost (mobl26 learned to press
        # 5 wrong keys within 2 s, CER 0.93 at 1.75M)
        self.practice_goes_on = not phrase and not stop_at_mistake
        # the paper's trial: a wrong press changes nothing, the key is typed or times out (when
        # a wrong press moved on, pressing at random drew new targets until one lay under the
        # finger: mobl26 pressed every 3 steps, 3 of 47 presses right, at 750k steps)
        self.retry = retry_after_mistake and not phrase
        # practice where a mistake costs what correcting it costs a typist, time: each wrong
        # press uses up `mistake_seconds` of the key's trial (in steps once dt is known)
        self.mistake_seconds = mistake_seconds if self.retry else 0.0
        self.rest_max = rest_between_keys
        if keys_per_episode > 1 and not phrase:  # chained keys: move on from the last press
            self.n_trials = keys_per_episode
            self.episode_seconds = keys_per_episode * self.trial_seconds
        self.pitch, self.activation = key_pitch, activation_depth
        self.travel, self.stiffness = key_travel, key_stiffness
        if phrase:  # the episode ends when the phrase is typed (trials: one per character)
            self.n_trials = 10**6
            self.episode_seconds = 40 * self.trial_seconds
        self.target = np.zeros(n, dtype=int)
        self.was_pressed = np.zeros((n, len(KEYS)), dtype=bool)
        self.typed: list[list[str]] = [[] for _ in range(n)]
        self.trial_typed_from = np.zeros(n, dtype=int)  # where the trial's presses begin in typed
        self.phrases = [""] * n
        self.next_phrase: str | None = None  # set to type a given phrase on the next reset
        super().__init__(n, **kwargs)
        m = self.model
        self.key_qpos = np.array([m.joint(f"key_{k}").qposadr[0] for k in key_names()])
        self.key_top = np.array([m.site(f"key_{k}_top").id for k in key_names()])
        self.mocap_pos = self.batch.bind("mocap_pos")
        self.space_sites = np.array([m.site("space_right").id, m.site("space_left").id])
        self._hands_setup()
        self.own_key_p = self._key_frequencies() if keys_by_frequency else None
        if start_over_home_row or start_at_near_edge:  # the left arm takes the same angles
            self.start_qpos = self._posture_above_j(at_near_edge=start_at_near_edge)

    # -------------------------------------------------------------------- the scene
    def build_scene(self, spec: mujoco.MjSpec) -> None:
        arm = self.arm
        if arm.midline_y is None:
            raise EnvConfigError(
                f"typing needs the body's midline of model {arm.name!r} (ArmModel.midline_y)"
            )
        if self.hands == 2:
            self.left = mirror_arm(spec, arm, prefix="left_")
        cx = arm.shoulder[0] + self.offset[0]
        cz = arm.shoulder[2] + self.offset[1]
        self.key_pos = key_positions(self.pitch, cx, arm.midline_y)
        # the keyboard is a mocap body, so that practice can shift it (keyboard_jitter)
        self.keyboard_pos = np.array([cx, arm.midline_y, cz])
        add_keyboard(
            spec,
            self.keyboard_pos,
            self.key_pos,
            self.pitch,
            self.travel,
            self.stiffness,
            desk=self.desk,
        )

    def _hands_setup(self) -> None:
        """Each hand's observation and muscles, and which hand types each key (the nearer
        shoulder)."""
        m = self.model
        nact = len(self.muscles) // self.hands  # each hand's muscles: the right's come first
        right = self.proprioception
        self.hand_list = [Hand(right, slice(0, nact), right.arm.frame_sign * OFFSET_SCALE)]
        right_keys = self._right_hand_keys()
        self.own_keys = np.flatnonzero(right_keys)
        self.key_hand = np.zeros(len(KEYS), dtype=int)
        if self.hands == 2:
            left_arm = ObservedArm.find(
                m,
                self.left["end_effector"],
                self.left["joints"],
                self.muscles[nact:],
                self.left["shoulder"],
                frame_sign=(1.0, -1.0, 1.0),  # the left arm is observed mirrored: y flips
            )
            left = Hand(
                self.proprioception_of(left_arm),
                slice(nact, 2 * nact),
                left_arm.frame_sign * OFFSET_SCALE,
            )
            self.hand_list.append(left)
            self.start_pose_qpos.append(left_arm.qpos)
            self.key_hand = np.where(right_keys, 0, 1)
            # one hand's action (and observation): the one-hand policy drives either hand
            self.action_space = gym.spaces.Box(0.0, 1.0, (nact,), np.float32)
        self.hand = self.hand_list[0]  # the observed and driven hand (see new_trial)
        self.active = np.zeros(self.n, dtype=int)
        self.excitation = np.zeros((self.n, len(self.muscles)))  # both hands' last actions

    def _posture_above_j(self, at_near_edge: bool) -> np.ndarray:
        """The right arm's joint angles that hold its fingertip `HOME_HOVER` above the height
        of j's top: over j, or in j's line over the keyboard's near edge (in the air before the
        edge, every posture found for `mobl26` fell 12+ cm in 0.1 s; at the edge it sinks 3.6
        cm onto it)."""
        m = self.model
        data = mujoco.MjData(m)
        mujoco.mj_kinematics(m, data)
        home = data.site_xpos[m.site("key_j_top").id] + [0.0, 0.0, HOME_HOVER]
        if at_near_edge:
            home[0] = self.keyboard_pos[0] - KEYBOARD_HALF_DEPTH * self.pitch
        arm = self.hand_list[0].proprioception.arm
        qpos = np.arange(m.nq)[arm.qpos]
        try:
            return reaching_posture(m, qpos, arm.end_effector, home)[qpos]
        except EnvConfigError as exc:
            option = "start_at_near_edge" if at_near_edge else "start_over_home_row"
            raise EnvConfigError(
                f"typing: {option} on model {self.arm.name!r}: {exc}; leave the option off"
            ) from None

    def _key_frequencies(self) -> np.ndarray:
        """How often two hands type each of the right hand's keys in the training phrases (not
        the evaluation's), as probabilities: a left-hand key counts for the right-hand key
        nearest its mirror image, as the mirrored left hand types it with the right hand's
        policy; a key never typed keeps one count, so it is still practised."""
        text = "".join(PHRASES[N_EVAL:])
        own = [KEYS[k] for k in self.own_keys]
        mid = self.arm.midline_y
        counts = dict.fromkeys(own, 1)
        for key in KEYS:
            x, y, _ = self.key_pos[key]
            mirrored = (x, y) if key in counts else (x, 2 * mid - y)
            nearest = min(own, key=lambda o: np.hypot(*np.subtract(self.key_pos[o][:2], mirrored)))
            counts[nearest] += text.count(key)
        p = np.array([counts[k] for k in own], dtype=float)
        return p / p.sum()

    def observed_muscles(self) -> np.ndarray:
        """The right hand's muscles (the first half with two hands)."""
        return self.muscles[: len(self.muscles) // self.hands]

    def _right_hand_keys(self) -> np.ndarray:
        """Keys nearer to the right shoulder than to its mirror image (what the right hand
        types when two hands type): the keys a one-hand training practises."""
        mid, sy = self.arm.midline_y, self.arm.shoulder[1]
        left_y = 2 * mid - sy
        return np.array(
            [abs(self.key_pos[k][1] - sy) <= abs(self.key_pos[k][1] - left_y) for k in KEYS]
        )

    # -------------------------------------------------------------------- task hooks
    def reset(self, ids: np.ndarray | list[int] | None = None) -> np.ndarray:
        obs = super().reset(ids)
        if self.jitter:  # the keyboard moved in reset_task: recompute the key positions
            self.batch.forward(np.arange(self.n) if ids is None else np.asarray(ids, dtype=int))
            obs = self.observation()
        return obs

    def reset_task(self, i: int) -> None:
        if self.jitter:  # practise on a keyboard shifted by up to `keyboard_jitter` (x, y)
            shift = self.rngs[i].uniform(-self.jitter, self.jitter, 2)
            self.mocap_pos[i, 0] = self.keyboard_pos + [shift[0], shift[1], 0.0]
        self.excitation[i] = 0.0
        self.was_pressed[i] = False
        self.typed[i] = []
        self.trial_typed_from[i] = 0
        if self.phrase_mode:
            phrase = self.next_phrase
            if phrase is None:
                phrase = EVAL_PHRASES[int(self.rngs[i].integers(len(EVAL_PHRASES)))]
            bad = sorted(set(phrase) - set(KEYS))
            if bad or not phrase:
                raise EnvConfigError(
                    f"typing: phrase {phrase!r} has keys not on the keyboard: {bad}"
                )
            self.phrases[i] = phrase

    def new_trial(self, i: int) -> None:
        if self.phrase_mode:
            if self.trial_index[i] >= len(self.phrases[i]):
                return  # the phrase is typed: update() ends the episode
            self.target[i] = KEYS.index(self.phrases[i][self.trial_index[i]])
        elif self.own_key_p is not None:  # practice keys as often as two hands type them
            self.target[i] = self.rngs[i].choice(self.own_keys, p=self.own_key_p)
        else:
            self.target[i] = self.own_keys[self.rngs[i].integers(len(self.own_keys))]
        self.active[i] = self.key_hand[self.target[i]]
        if self.hands == 2:  # observe and drive the hand that types this key (n = 1)
            self.hand = self.hand_list[self.active[i]]
            self.observe(self.hand.proprioception)

    def target_point(self) -> np.ndarray:
        """Each simulation's point to press: the target key's top, or for the space bar its side
        of the hand that types it."""
        sites = self.key_top[self.target]
        sites = np.where(self.target == SPACE_INDEX, self.space_sites[self.active], sites)
        return self.site_xpos[np.arange(self.n), sites]

    def _depths(self) -> np.ndarray:
        return np.clip(-self.qpos[:, self.key_qpos] / self.travel, 0.0, 1.0)

    def task_observation(self, parts: tuple[np.ndarray, ...]) -> None:
        offset, target_key, other_keys, time = parts
        idx = np.arange(self.n)
        depth = self._depths()
        others = depth.copy()
        others[idx, self.target] = 0.0
        if self.hands == 2:  # the idle hand's resting key is not the active hand's concern
            others *= self._nearer_to_active_hand()
        to_target = self.target_point() - self.ee_xpos
        np.multiply(to_target, self.hand.offset_scale, out=offset)
        target_key[:] = depth[idx, self.target]
        other_keys[:] = others.max(axis=1)
        np.divide(self.trial_t, self.trial_limit, out=time)

    def _advance(self, actions: np.ndarray) -> Advance:
        if self.hands == 1:
            return super()._advance(actions)
        # the one-hand action drives the active hand; the other hand keeps its last excitation,
        # resting where it pressed its last key (relaxed, it would fall onto the keyboard)
        hand_actions = np.asarray(actions, dtype=float).reshape(self.n, -1)
        self.excitation[:, self.hand.muscle_cols] = hand_actions
        return super()._advance(self.excitation)

    def _nearer_to_active_hand(self) -> np.ndarray:
        """(1, keys): keys whose top is nearer to the active fingertip than to the idle one."""
        tops = self.site_xpos[0, self.key_top]
        idle = self.hand_list[1 - self.active[0]].proprioception.arm.end_effector
        near_active = row_norm(tops - self.ee_xpos[0])
        near_idle = row_norm(tops - self.site_xpos[0, idle])
        return (near_active <= near_idle)[None, :]

    def update(self, tip: np.ndarray, sensors: np.ndarray | None) -> StepOutcome:
        target = self.target_point()
        d = row_norm(tip - target)
        depth = self._depths() * self.travel
        pressed = depth >= self.activation
        released = depth < self.activation / 2
        events = pressed & ~self.was_pressed
        self.was_pressed = (self.was_pressed | pressed) & ~released
        if self.hands == 2:  # a resting hand does not type: drop presses nearer to it
            events &= self._nearer_to_active_hand()
        idx = np.arange(self.n)
        success = events[idx, self.target]
        if self.mistake_seconds:  # retry: each wrong press uses up some of the trial's time
            wrong = events.sum(axis=1) - success
            self.trial_t = self.trial_t + wrong * (self.mistake_seconds / self.dt)
        inside = d < 0.6 * self.pitch
        self.note_approach(np.maximum(d / self.pitch - 0.5, 0.0), inside)
        timeout = self.trial_t >= self.trial_limit
        for i in (events.any(axis=1) | timeout).nonzero()[0].tolist():
            hit = np.flatnonzero(events[i])
            self.typed[i].extend(KEYS[k] for k in hit)
            if success[i] or timeout[i] or (hit.size and not self.retry):
                typed = self.typed[i][self.trial_typed_from[i] :]
                self.trial_typed_from[i] = len(self.typed[i])
                self.end_trial(i, bool(success[i]), key=KEYS[self.target[i]], typed=typed)
                if self.phrase_mode and self.trial_index[i] >= len(self.phrases[i]):
                    self.finished[i] = True
                if not self.phrase_mode and not success[i] and self.stop_at_mistake:
                    self.finished[i] = True  # practice: a mistake or a time-out ends it
                # a press ends the episode in a true terminal state; a time-out truncates it,
                # and so does every end of practice that goes on after a mistake
                ended = self.finished[i] and not timeout[i]
                self.terminal[i] = ended and not self.practice_goes_on
                if self.rest_max and not self.phrase_mode and not self.finished[i]:
                    self._rest(i)
        return StepOutcome(success.astype(float), d, np.maximum(d - 0.5 * self.pitch, 0.0), inside)

    def _rest(self, i: int) -> None:
        """Practice: before its next key, simulation i's arm rests for up to `rest_between_keys`
        seconds under its last excitation, as the idle hand does while the other one types."""
        steps = int(self.rngs[i].integers(round(self.rest_max / self.dt) + 1))
        if steps:
            self.batch.step([i], nstep=steps * self.frame_skip, stage=VEL_STAGE)

    def episode_metrics(self, i: int) -> dict[str, float]:
        steps = max(int(self.t[i]), 1)
        trials = self.trials[i]
        if self.phrase_mode:
            target = self.phrases[i]
        else:  # the keys asked for so far; keys never asked for count as not typed
            target = "".join(t["key"] for t in trials) or KEYS[self.target[i]]
        n = max(len(target), self.n_trials if not self.phrase_mode else 0)
        successes = sum(t["success"] for t in trials)
        times = [t["completion_time"] for t in trials] + [self.trial_seconds] * (n - len(trials))
        edits = levenshtein("".join(self.typed[i]), target) + (n - len(target))
        return {
            "success_rate": successes / n,
            "completion_time": float(np.mean(times)),
            "cer": edits / n,
            "mean_distance": float(self.surface_sum[i] / steps),
            "time_inside": float(self.inside_steps[i] / steps),
        }

    def task_diagnostics(self, i: int) -> dict[str, Any]:
        trials = self.trials[i]
        wrong = sum(any(k != t["key"] for k in t["typed"]) for t in trials)
        return {
            "typed": "".join(self.typed[i]),
            "wrong_presses": wrong / max(len(trials), 1),
        }

    def markers(self, i: int) -> list[Marker]:
        return [Marker(self.target_point()[i] + [0, 0, 0.01], 0.008, (0.95, 0.55, 0.1, 0.8))]


def _check_options(
    n: int,
    *,
    hands: int,
    activation_depth: float,
    key_travel: float,
    keyboard_jitter: float,
    keyboard_offset: tuple[float, float],
    keys_per_episode: int,
    rest_between_keys: float,
    retry: bool,
    mistake_seconds: float,
) -> None:
    """Refuse option values `TypingSim` cannot simulate, naming the option and the bound."""
    if hands not in (1, 2):
        raise EnvConfigError(f"typing: hands {hands!r} must be 1 or 2")
    if hands == 2 and n != 1:
        raise EnvConfigError("typing: two hands are simulated one environment at a time (n=1)")
    if not 0 < activation_depth < key_travel:
        raise EnvConfigError(
            f"typing: activation_depth {activation_depth} must lie in (0, key_travel {key_travel})"
        )
    if keyboard_jitter < 0:
        raise EnvConfigError(f"typing: keyboard_jitter {keyboard_jitter!r} must be >= 0")
    if np.shape(keyboard_offset) != (2,) or not keyboard_offset[0] > 0:
        raise EnvConfigError(
            f"typing: keyboard_offset {keyboard_offset!r} must be [forward, up] in m from "
            f"the shoulder, forward > 0 (default {list(KEYBOARD_OFFSET)})"
        )
    if keys_per_episode < 1:
        raise EnvConfigError(f"typing: keys_per_episode {keys_per_episode!r} must be >= 1")
    if rest_between_keys < 0:
        raise EnvConfigError(f"typing: rest_between_keys {rest_between_keys!r} must be >= 0")
    if mistake_seconds < 0:
        raise EnvConfigError(f"typing: mistake_seconds {mistake_seconds!r} must be >= 0")
    if mistake_seconds and not retry:
        raise EnvConfigError(
            f"typing: mistake_seconds {mistake_seconds!r} needs retry_after_mistake: true"
            " (without it a wrong press ends the key's trial)"
        )


class TypingEnv(HCIEnv):
    task_class = TypingSim


def type_phrases(
    predict: Any, phrases: list[str], hands: int = 2, model: Any = "arm", **kwargs: Any
) -> list[str]:
    """Type each phrase with a policy (`predict(obs) -> action`); returns what was typed."""
    env = TypingEnv(model=model, hands=hands, phrase=True, **kwargs)
    typed = []
    for k, phrase in enumerate(phrases):
        env.sim.next_phrase = phrase
        obs, _ = env.reset(seed=k)
        done, info = False, {}
        while not done:
            obs, _, terminated, truncated, info = env.step(predict(obs))
            done = terminated or truncated
        typed.append(info["episode_diagnostics"]["typed"])
    return typed
