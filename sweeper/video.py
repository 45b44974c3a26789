"""Videos and key frames of a trained trial's evaluation episodes, rendered offscreen."""

from __future__ import annotations

import io
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import imageio.v2 as imageio
import numpy as np

from envs.errors import EnvConfigError
from envs.rewards import RewardConfig
from sweeper.errors import SweeperError
from sweeper.spec import SweepSpec
from sweeper.study.artifacts import read_bytes
from sweeper.study.store import StoredTrial
from sweeper.trial import ALGORITHMS, make_env

FPS = 20  # one frame per control step (20 Hz)
Progress = Callable[[int, int], None]  # (frames done, frames in all)


class Policy:
    """A completed trial's trained policy and a fresh evaluation env of its reward."""

    def __init__(self, spec: SweepSpec, trial: StoredTrial) -> None:
        if trial.state.name != "COMPLETE":
            raise SweeperError(
                f"trial {trial.number} is {trial.state.name}; only completed trials have a "
                "trained policy"
            )
        path = trial.user_attrs.get("artifacts", {}).get("model", "")
        try:
            if not path:
                raise FileNotFoundError("no path recorded")
            model = io.BytesIO(read_bytes(path))
        except FileNotFoundError:
            raise SweeperError(
                f"trial {trial.number}: trained model {path!r} is missing (deleted, or the "
                "trial's artifacts live elsewhere: give the study's artifacts location)"
            ) from None
        except (OSError, ValueError) as exc:
            raise SweeperError(
                f"trial {trial.number}: trained model {path!r} cannot be read ({exc}); artifacts "
                "must be on a folder or URL this machine can read (credentials of an object "
                "store: the client library's environment, e.g. AWS_* variables)"
            ) from None
        self.spec = spec
        reward = RewardConfig.from_dict(trial.user_attrs["reward"])
        try:
            self.env = make_env(spec, reward, evaluation=True)
        except EnvConfigError as exc:
            raise SweeperError(
                f"trial {trial.number}: its env cannot be built as the study's spec describes "
                f"it ({exc}); a moved model file must be put back where the spec names it"
            ) from None
        if not hasattr(self.env, "sim"):
            raise SweeperError(
                f"task {spec.task!r} is not a built-in task; videos need its MuJoCo simulation"
            )
        try:
            self.model = ALGORITHMS[spec.train.algorithm].load(model, device="cpu")
        except Exception as exc:  # a zip, pickle or torch error of a damaged file
            raise SweeperError(
                f"trial {trial.number}: trained model {path!r} is damaged and cannot be loaded "
                f"({type(exc).__name__}: {exc}); train the trial again (a new study)"
            ) from None

    def steps(self, episode: int) -> Iterator[None]:
        """Play evaluation episode `episode` (same seeds as the evaluation), one yield per step,
        the first before any action."""
        ev = self.spec.evaluation
        obs, _ = self.env.reset(seed=ev.seed + episode)
        yield
        done = False
        while not done:
            action, _ = self.model.predict(obs, deterministic=ev.deterministic)
            obs, _, terminated, truncated, _ = self.env.step(action)
            done = terminated or truncated
            yield

    def length(self, episode: int) -> int:
        """Frames of an episode (its steps + the start); the policy and env are deterministic."""
        return sum(1 for _ in self.steps(episode))


def record(
    policy: Policy,
    out: Path,
    episodes: int = 1,
    size: tuple[int, int] = (640, 480),
    progress: Progress | None = None,
) -> int:
    """Render `episodes` evaluation episodes into an mp4 at 20 fps; returns the frame count."""
    from envs.render import SimRenderer

    total = sum(policy.length(e) for e in range(episodes))
    out.parent.mkdir(parents=True, exist_ok=True)
    renderer = SimRenderer(policy.env.sim, *size)
    written = 0
    tmp = out.with_name(out.stem + ".partial" + out.suffix)
    with imageio.get_writer(tmp, fps=FPS, codec="libx264", quality=7) as writer:
        for e in range(episodes):
            for _ in policy.steps(e):
                writer.append_data(renderer.frame())
                written += 1
                if progress and (written % 20 == 0 or written == total):
                    progress(written, total)
    renderer.close()
    tmp.replace(out)
    return written


def key_frames(
    policy: Policy,
    moments: tuple[float, ...] = (0.0, 0.5, 1.0),
    size: tuple[int, int] = (320, 240),
) -> list[np.ndarray]:
    """Pictures of the first evaluation episode at fractions of its length (start, middle, end)."""
    from envs.render import SimRenderer

    last = policy.length(0) - 1
    wanted = {round(m * last): k for k, m in enumerate(moments)}
    renderer = SimRenderer(policy.env.sim, *size)
    frames: list[Any] = [None] * len(moments)
    for t, _ in enumerate(policy.steps(0)):
        if t in wanted:
            frames[wanted[t]] = renderer.frame()
    renderer.close()
    return [f for f in frames if f is not None]
