"""The search settings, written once: one frozen, validated object that every search and the CLI share.

Imports nothing heavy (the CLI reads its defaults from here while it builds its options).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace

from toolkit.defaults import FS_HZ, INTERNAL_SOURCES, OBJECTIVE_WEIGHTS
from toolkit.optimize.errors import OptimizeError

PULSE_DURATION_S = 10.0  # paper 2.3: pulse at 2 s, 10 s simulated
ROAD_DURATION_S = 30.0
METHODS = ("bo", "random", "grid")
ACQ_FUNCS = ("EI", "PI", "LCB", "gp_hedge")
ROAD_METHODS = ("expected", "simulated")
MAX_N_CALLS = 2000  # a bound on the work of one run; SearchSettings(max_n_calls=...) raises it


@dataclass(frozen=True)
class ProposalBudget:
    """The BO proposal's own work (``toolkit.optimize.proposals.propose_bo``), the one default of
    ``harvib optimize``, the Optimisation page and the library (issue 28: at most a third of the model's time).

    The acquisition is minimised over ``n_points`` uniform candidates and then ``n_local`` more, normal
    about the incumbent and the 3 best candidates (standard deviation ``local_sigma`` of the unit cube,
    clipped into it, so a bound or a corner of the box is reached exactly); then the best ``acq_restarts`` are
    polished by L-BFGS (at most ``polish_maxiter`` iterations) on the acquisition's analytic gradient
    (scikit-optimize's way; about 0.5 ms each with :mod:`toolkit.optimize.gp`): 30-call runs of the paper's
    problem reach its optimum J 42.16825 in 20 of 20 seeds with 2 polishes (4 of 8 without), Branin's median
    gap after 30 calls is 1.8e-3 against 5.8e-3 without (20 seeds). The GP's
    hyperparameters are fitted (``gp_restarts`` restarts) on the history at every ``refit_every``-th adaptive
    row and held fixed in between (a cached fit: every proposal stays a function of its history).
    """

    n_points: int = 500
    n_local: int = 250
    local_sigma: float = 0.05
    acq_restarts: int = 2
    polish_maxiter: int = 10
    gp_restarts: int = 0
    refit_every: int = 4


BO_BUDGET = ProposalBudget()


@dataclass(frozen=True, kw_only=True)
class SearchSettings:
    """How one search evaluates and proposes: the objective, its excitation and the budget.

    ``excitation`` is ``"pulse"``, ``"road"``, an excitation object or its dict; ``road_method``
    ``expected`` (exact stationary RMS) or ``simulated`` (records of ``seeds`` pooled).
    ``internal_sources`` and ``fs`` follow the toolkit defaults (``toolkit.defaults``).
    """

    weights: Mapping[str, float] = field(default_factory=lambda: dict(OBJECTIVE_WEIGHTS))
    excitation: object = "pulse"
    road_method: str = "expected"
    fs: float = FS_HZ
    duration_s: float | None = None
    seeds: tuple[int, ...] = (0,)
    internal_sources: bool = INTERNAL_SOURCES
    n_calls: int = 30
    n_initial_points: int = 8
    acq_func: str = "EI"
    seed: int = 0
    n_parallel: int = 1
    points_per_dim: int | None = None
    max_n_calls: int = MAX_N_CALLS

    def __post_init__(self):
        set_ = object.__setattr__
        if not self.weights:
            raise OptimizeError("weights: expected at least one DOF=WEIGHT")
        clean = {}
        for dof, w in dict(self.weights).items():
            try:
                w = float(w)
            except (TypeError, ValueError):
                raise OptimizeError(f"weights {dof}={w!r}: expected a number") from None
            if not math.isfinite(w):
                raise OptimizeError(f"weights {dof}={w}: expected a finite number")
            clean[str(dof)] = w
        set_(self, "weights", clean)
        if self.road_method not in ROAD_METHODS:
            raise OptimizeError(f"road_method {self.road_method!r}: expected expected or simulated")
        try:
            set_(self, "fs", float(self.fs))
        except (TypeError, ValueError):
            raise OptimizeError(f"fs {self.fs!r}: expected a sample rate in Hz") from None
        if not (self.fs > 0 and math.isfinite(self.fs)):
            raise OptimizeError(f"fs {self.fs}: expected a positive sample rate in Hz")
        if self.duration_s is not None:
            set_(self, "duration_s", float(self.duration_s))
            if not (self.duration_s > 0 and math.isfinite(self.duration_s)):
                raise OptimizeError(f"duration_s {self.duration_s}: expected a positive number of seconds")
        set_(self, "seeds", tuple(int(s) for s in self.seeds))
        if self.road_method == "simulated" and not self.seeds:
            raise OptimizeError("seeds: road_method simulated needs at least one seed")
        set_(self, "internal_sources", bool(self.internal_sources))
        for name in ("n_calls", "n_initial_points", "seed", "n_parallel", "max_n_calls"):
            set_(self, name, int(getattr(self, name)))
        if self.n_calls < 1:
            raise OptimizeError(f"n_calls {self.n_calls}: expected at least 1")
        if self.max_n_calls < 1:
            raise OptimizeError(f"max_n_calls {self.max_n_calls}: expected a positive number of calls")
        if self.n_calls > self.max_n_calls:
            raise OptimizeError(
                f"n_calls {self.n_calls}: more than the cap of {self.max_n_calls} evaluations; "
                "raise max_n_calls if you mean it"
            )
        if self.n_initial_points < 1:
            raise OptimizeError(
                f"n_initial_points {self.n_initial_points}: the GP needs at least 1 initial point"
            )
        if self.n_parallel < 1:
            raise OptimizeError(f"n_parallel {self.n_parallel}: expected at least 1")
        if self.acq_func not in ACQ_FUNCS:
            raise OptimizeError(f"acq_func {self.acq_func!r}: expected one of {', '.join(ACQ_FUNCS)}")
        if self.points_per_dim is not None:
            set_(self, "points_per_dim", int(self.points_per_dim))
            if self.points_per_dim < 2:
                raise OptimizeError(f"points_per_dim {self.points_per_dim}: expected at least 2")

    def check_bo_budget(self) -> None:
        """Bayesian optimisation starts with ``n_initial_points`` design points within ``n_calls``."""
        if self.n_initial_points > self.n_calls:
            raise OptimizeError(
                f"n_initial_points {self.n_initial_points}: more than n_calls {self.n_calls}; "
                "the Gaussian process would never be used"
            )

    def with_changes(self, **changes) -> SearchSettings:
        """A copy with some fields replaced (unknown names are refused by name)."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise OptimizeError(f"unknown search settings {unknown}; known: {', '.join(sorted(known))}")
        return replace(self, **changes)


def search_settings(settings: SearchSettings | None, changes: dict) -> SearchSettings:
    """``settings`` (default: the defaults) with keyword changes; ``spec=ObjectiveSpec`` sets the weights."""
    spec = changes.pop("spec", None)
    if spec is not None:
        changes["weights"] = spec.weights
    return (settings or SearchSettings()).with_changes(**changes)


DEFAULTS = SearchSettings()
