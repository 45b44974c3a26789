"""MoBL-26: myo-sim's MyoArm reduced to MoBL's shoulder/elbow/forearm (optional extra `mobl`)."""

from __future__ import annotations

from envs.errors import EnvConfigError
from envs.models import ArmModel


def build_mobl26() -> ArmModel:
    """Not available yet: myo-sim 0.2.4 pins mujoco < 4 and composes MyoArm through a build
    pipeline that this project has not wired up; see the README ("Models")."""
    try:
        import myo_sim  # noqa: F401
    except ImportError as exc:
        raise EnvConfigError(
            "model 'mobl26' needs the optional extra: pip install 'reward-sweeper[mobl]'"
        ) from exc
    raise EnvConfigError(
        "model 'mobl26' is not built yet in this version of reward-sweeper; use model 'arm' or a "
        "user model {xml: path, end_effector: site}"
    )
