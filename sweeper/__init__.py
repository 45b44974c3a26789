"""reward-sweeper: sweep YAML -> Ray training jobs -> Optuna/SQL store."""

from sweeper.driver import resume, submit
from sweeper.errors import SpecError, StoreError, SweeperError
from sweeper.expand import TrialConfig, expand
from sweeper.results import by_config, trials
from sweeper.spec import SweepSpec, load_spec, parse_spec
from sweeper.store import load_study, open_storage

__all__ = [
    "SpecError",
    "StoreError",
    "SweepSpec",
    "SweeperError",
    "TrialConfig",
    "by_config",
    "expand",
    "load_spec",
    "load_study",
    "open_storage",
    "parse_spec",
    "resume",
    "submit",
    "trials",
]
