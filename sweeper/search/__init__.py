"""Search policies (grid, random, TPE, the guidelines) behind one interface, `SearchPolicy`.

`policy_for` is the only code that reads a spec's `search`; the driver, `validate` and the
spec's checks ask the policy it returns.
"""

from __future__ import annotations

from sweeper.search.base import Counts, SearchPolicy
from sweeper.search.grid import GridPolicy
from sweeper.search.guided import GuidelinePolicy
from sweeper.search.sampled import RandomPolicy, TPEPolicy
from sweeper.spec import SweepSpec

POLICIES: dict[str, type[SearchPolicy]] = {
    p.name: p for p in (GridPolicy, RandomPolicy, TPEPolicy, GuidelinePolicy)
}


def policy_for(spec: SweepSpec) -> SearchPolicy:
    """The search policy that `spec.search` names."""
    return POLICIES[spec.search](spec)


__all__ = [
    "POLICIES",
    "Counts",
    "GridPolicy",
    "GuidelinePolicy",
    "RandomPolicy",
    "SearchPolicy",
    "TPEPolicy",
    "policy_for",
]
