"""The built-in tasks' declarations, and where any task's declaration is found.

Each task class points at its declaration here (`PointingSim.declaration = POINTING`); a task
outside this package carries its own on its class and is named in a sweep by its entry point
('package.module:EnvClass'). Nothing here imports MuJoCo or a task class until asked for one.
"""

from __future__ import annotations

import functools
import json
from typing import Any

from envs.errors import unknown_name
from envs.tasks.declaration import (
    ONE_SHOT,
    PER_STEP,
    TaskDeclaration,
    declaration_of,
    load_entry_point,
)

POINTING = TaskDeclaration(
    name="pointing",
    gym_id="hci/Pointing-v0",
    main_metric="success_rate",
    bonus=ONE_SHOT,
    report_metrics=("success_rate", "completion_time"),
    option_docs={
        "dwell_seconds": "how long the fingertip stays inside a target to hit it (s)",
        "radius_range": "the targets' radii are drawn from U[low, high] (m)",
    },
    goal="fingertip inside a sphere (r ~ U[0.05, 0.15] m) for 0.5 s; then the next target",
    episode="10 trials, 4 s timeout",
    observation="target − fingertip, radius, dwell and trial-time fractions",
    entry_point="envs.tasks.pointing:PointingEnv",
)
TRACKING = TaskDeclaration(
    name="tracking",
    gym_id="hci/Tracking-v0",
    main_metric="time_inside",
    bonus=PER_STEP,
    report_metrics=("mean_distance", "time_inside"),
    option_docs={
        "radius": "the moving target's radius (m)",
        "frequency_range": "the path's sine frequencies are drawn from U[low, high] (Hz)",
    },
    goal="fingertip inside a sphere (r = 0.05 m) moving as a sum of sines (≤ 0.5 Hz), every step",
    episode="10 s",
    observation="target − fingertip, target velocity, time",
    entry_point="envs.tasks.tracking:TrackingEnv",
)
CHOICE_REACTION = TaskDeclaration(
    name="choice_reaction",
    gym_id="hci/ChoiceReaction-v0",
    main_metric="success_rate",
    bonus=ONE_SHOT,
    report_metrics=("success_rate", "completion_time"),
    option_docs={
        "force_window": "a press counts with a fingertip contact force in [low, high] (N)",
        "button_spacing": "the buttons' offset from the panel's centre, up/down and sideways (m)",
    },
    goal="the button of the displayed colour pressed by the fingertip with a contact force in "
    "`force_window` (default 25-50 N, checked every physics substep); other buttons or other "
    "arm parts do not count",
    episode="10 trials, 4 s timeout",
    observation="one-hot colour, the 4 button positions − fingertip, trial time, fingertip forces",
    entry_point="envs.tasks.choice_reaction:ChoiceReactionEnv",
)
TYPING = TaskDeclaration(
    name="typing",
    gym_id="hci/Typing-v0",
    main_metric="success_rate",  # keys typed correctly; the report also shows the CER
    bonus=ONE_SHOT,
    report_metrics=("cer", "success_rate"),
    option_docs={
        "hands": "1: the right hand; 2: a mirrored left arm joins, each key typed by the nearer",
        "phrase": "type a phrase key by key without resets and report its CER",
        "key_pitch": "the distance between neighbouring keys' centres (m)",
        "activation_depth": "how deep a key is pushed to register (m, below key_travel)",
        "key_travel": "how deep a key can be pushed (m)",
        "key_stiffness": "the keys' spring stiffness (N/m)",
        "keys_per_episode": "target keys chained in one training episode",
        "keyboard_jitter": "the keyboard shifts by up to this per episode (m, practice)",
        "stop_at_mistake": "a wrong press or time-out ends a training episode",
        "rest_between_keys": "the arm rests for up to this before the next key (s, practice)",
        "keyboard_offset": "the keyboard's centre [forward, up] from the shoulder (m)",
        "start_over_home_row": "episodes start with the fingertip 2 cm above j (the left "
        "hand's mirrored), not in the model's start pose",
        "start_at_near_edge": "episodes start with the fingertip over the keyboard's "
        "near edge in j's line, 2 cm above the key tops' height (the left hand's mirrored; "
        "beyond arm's reach)",
        "retry_after_mistake": "a wrong press leaves the trial on until the target key is "
        "pressed or times out (practice; phrases move on)",
        "mistake_seconds": "with `retry_after_mistake`, each wrong press uses up this much of "
        "the key's 3 s, as correcting a typo costs a typist time (s, practice)",
        "keys_by_frequency": "practice draws each key as often as two hands type it in phrases "
        "(a left-hand key counts for its mirror image; the space a sixth), not equally often",
        "desk": "the keyboard lies on a desk, its near edge the keyboard's, that the arm "
        "cannot pass beneath",
    },
    goal="the target key (its position is observed) pushed past its activation depth (6 of 8 mm)",
    episode="one key, 3 s timeout; a wrong key ends it (`keys_per_episode: N` chains N keys; "
    "`stop_at_mistake: false` goes on after a mistake)",
    observation="target key − fingertip (in units of 10 cm), target key depth, deepest other "
    "key, trial time",
    entry_point="envs.tasks.typing:TypingEnv",
)
REMOTE_CONTROL = TaskDeclaration(
    name="remote_control",
    gym_id="hci/RemoteControl-v0",
    main_metric="success_rate",  # car parked in the target at the end
    bonus=PER_STEP,
    report_metrics=("success_rate", "mean_distance"),
    option_docs={
        "max_tilt": "the joystick's tilt range ± (rad)",
        "car_speed": "the car's speed at full tilt (m/s)",
        "rail_half_length": "the car's rail reaches this far each way (m)",
        "target_half_width": "the target area's half width (m)",
        "joystick_distance_weight": "weight of the fingertip-knob distance (default: distance's)",
        "contact_bonus_weight": "weight of a bonus for touching the knob",
        "joystick_axis": "the joystick tilts `sideways` (left-right) or `forward` (forward-"
        "backward, the paper's gamepad); its tilt to the left or forward drives the car left",
        "gamepad_offset": "the gamepad moved [forward, left, up] from its default place (m)",
    },
    goal="the car parked inside the target area, every step",
    episode="10 s, no early termination",
    observation="joystick knob − fingertip, tilt, tilt velocity, target − car, car velocity, time",
    entry_point="envs.tasks.remote_control:RemoteControlEnv",
)
BUILTIN: dict[str, TaskDeclaration] = {
    d.name: d for d in (POINTING, TRACKING, CHOICE_REACTION, TYPING, REMOTE_CONTROL)
}
BY_GYM_ID = {d.gym_id: d for d in BUILTIN.values()}


def register_gym_ids() -> None:
    """Register the built-in tasks' gymnasium ids (hci/...), once."""
    import gymnasium as gym

    for d in BUILTIN.values():
        if d.gym_id not in gym.registry:
            gym.register(d.gym_id, entry_point=d.entry_point)


def env_class(task: str) -> Any:
    """The env class of a built-in task name, a 'package.module:EnvClass' entry point or a
    registered gymnasium id (imports it)."""
    if task in BUILTIN:
        return load_entry_point(BUILTIN[task].entry_point)
    if ":" in task:
        return load_entry_point(task)
    import gymnasium as gym

    register_gym_ids()
    if task not in gym.registry:
        raise unknown_name("task", task, BUILTIN)
    entry = gym.spec(task).entry_point
    return load_entry_point(entry) if isinstance(entry, str) else entry


@functools.cache
def declaration(task: str) -> TaskDeclaration | None:
    """The declaration of a task as a sweep names it; None for an env that declares nothing.
    Built-in names and ids are answered without importing their classes."""
    if task in BUILTIN:
        return BUILTIN[task]
    if task in BY_GYM_ID:
        return BY_GYM_ID[task]
    return declaration_of(env_class(task))


def markdown_tables() -> str:
    """The task and options tables of docs/tasks-and-models.md, from the declarations."""
    rows = [
        "| task | goal state (bonus) | episode | task observation | main metric | bonus |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for d in BUILTIN.values():
        bonus = "ends a trial" if d.bonus == ONE_SHOT else "every step"
        rows.append(
            f"| `{d.name}` (`{d.gym_id}`) | {d.goal} | {d.episode} | {d.observation} | "
            f"`{d.main_metric}` | {bonus} |"
        )
    rows += ["", "| task | option | default | meaning |", "| --- | --- | --- | --- |"]
    for d in BUILTIN.values():
        for o in env_class(d.name).task_class.options():
            rows.append(f"| `{d.name}` | `{o.name}` | `{json.dumps(o.default)}` | {o.doc} |")
    return "\n".join(rows) + "\n"
