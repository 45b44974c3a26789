"""Typed errors of the sweeper; the CLI turns each into one line and exit code 2."""

from __future__ import annotations


class SweeperError(Exception):
    """Base of every error the sweeper reports to a user."""


class SpecError(SweeperError, ValueError):
    """A sweep file that cannot be run: names the file, the field, the value and the fix."""


class StoreError(SweeperError):
    """The study storage cannot be reached or does not hold what was asked for."""
