"""The error every sweep-file rule raises."""

from __future__ import annotations

from tailload.cases.fields import CaseError

__all__ = [
    "SweepError",
]


class SweepError(CaseError):
    """A sweep file breaks a rule; the message names the key and the rule."""
