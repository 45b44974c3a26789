"""A deliberately broken env for the weight-verification test: it ignores the bonus weight."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from envs.rewards import RewardConfig
from envs.tasks.pointing import PointingEnv, PointingSim


class IgnoresBonusWeightEnv(PointingEnv):
    """Trains with bonus weight 1 whatever it is asked for (the nested-config bug of FACTS.md),
    and reports the weights it really applied."""

    def __init__(self, reward: RewardConfig | None = None, **kwargs):
        super().__init__(reward=replace(reward or RewardConfig(), bonus_weight=1.0), **kwargs)


class CrashesWithBigBonusSim(PointingSim):
    """Kills its own process (as a segfaulting simulator would) whenever the bonus weight is
    above 1, every time it is tried; other rewards train normally."""

    def __init__(self, *args: Any, crash_log: str = "", **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.reward_config.bonus_weight > 1:
            import os

            with open(crash_log, "a") as log:
                log.write(f"{os.getpid()}\n")
            os._exit(1)


class CrashesWithBigBonusEnv(PointingEnv):
    """Pointing on `CrashesWithBigBonusSim` (its option `crash_log` names the file that counts
    the crashes)."""

    task_class = CrashesWithBigBonusSim
