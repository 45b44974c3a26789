"""reward-sweeper: sweep YAML -> Ray training jobs -> Optuna/SQL store.

The names below are imported when first used, so that `import sweeper.spec` (validation)
loads neither Ray nor MuJoCo.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "resume": "sweeper.driver",
    "submit": "sweeper.driver",
    "SpecError": "sweeper.errors",
    "StoreError": "sweeper.errors",
    "SweeperError": "sweeper.errors",
    "TrialConfig": "sweeper.expand",
    "expand": "sweeper.expand",
    "by_config": "sweeper.results",
    "trials": "sweeper.results",
    "SweepSpec": "sweeper.spec",
    "load_spec": "sweeper.spec",
    "parse_spec": "sweeper.spec",
    "load_study": "sweeper.study.store",
    "open_storage": "sweeper.study.store",
}


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'sweeper' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)


__all__ = sorted(_EXPORTS)
