"""Search policies (grid, random, TPE, the guidelines) behind one interface, `SearchPolicy`.

`policy_for` is the only code that reads a spec's `search`; the driver and `validate` ask the
policy it returns, which also judges whether it can search the spec.
"""

from __future__ import annotations

from sweeper.errors import SpecError
from sweeper.search.base import Counts, SearchPolicy
from sweeper.search.grid import GridPolicy
from sweeper.search.guided import GuidelinePolicy
from sweeper.search.sampled import RandomPolicy, TPEPolicy
from sweeper.spec import SweepSpec

POLICIES: dict[str, type[SearchPolicy]] = {
    p.name: p for p in (GridPolicy, RandomPolicy, TPEPolicy, GuidelinePolicy)
}


def policy_for(spec: SweepSpec, where: str = "the sweep") -> SearchPolicy:
    """The search policy that `spec.search` names; SpecError, naming `where` (the sweep file),
    when it cannot search this spec (a distribution in a grid, random search without budget)."""
    policy = POLICIES[spec.search](spec)
    try:
        policy.check()
    except ValueError as exc:
        raise SpecError(f"{where}: {exc}") from None
    return policy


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
