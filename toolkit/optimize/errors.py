"""Error and warning types of the optimisation modules."""

from __future__ import annotations

from harvib.base.errors import HarvibError, HarvibWarning


class OptimizeError(HarvibError):
    """Bad optimisation input (parameter range, weights, excitation, stored run)."""


class OptimizeWarning(HarvibWarning):
    """Something about an optimisation run worth knowing (e.g. a resumed run that diverged)."""
