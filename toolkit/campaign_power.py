"""Power of the campaign verdict: which parameter changes the pooled test (``toolkit.campaign_verdict``) would see.

For the day's runs (each run's point, speed, fs and length, as the test used them) the measured records are
taken to come from the model with one parameter scaled by a factor f. Run r's cell statistic is
y_b = log(B_b / E_b) - E[log chi^2_m / m]; under the changed model B_b = g' E'_b chi^2_m' / m', so y_b has
mean log g' + d_b, d_b = log(E'_b / E_b), and variance psi'(m_b / 2) (the change of each cell's dof with f is
neglected: it moves E[log chi^2_m / m] by about 1/m - 1/m', under 1 % of a standard deviation here). The run's
statistic, the weighted squared residuals about the fitted road level, is then noncentral chi^2 with
(cells - 1) dof and noncentrality lambda_r = sum_b (d_b - dbar)^2 / v_b, dbar the 1/v-weighted mean of d_b (a
change that only scales every cell alike is absorbed by the fitted road level: the road level is not
detectable by construction). Runs are independent, so the day's statistic is noncentral chi^2 with the summed
dof and lambda = sum lambda_r, and

    P(the campaign verdict fails) = P(chi'^2_dof(lambda) > chi^2_dof quantile at 1 - alpha)

(Patnaik 1949; Johnson, Kotz & Balakrishnan, ch. 29). It is alpha for the model itself. The smallest
detected decrease and increase (probability >= 0.8, within x0.1-x10) are searched as in ``toolkit.power``
(:func:`toolkit.power._smallest`). E'_b is exact: the sampled PSD of the changed model through the Welch
spectral window; for a road with one track component (``tracks = "same"``) the changed PSD is the model's
times |T'(f)|^2 / |T(f)|^2, the same for every speed, so one transfer-function evaluation per parameter,
factor and sample rate serves every run. Checked against Monte Carlo in tests/toolkit/test_campaign_power.py
and benchmarks/bench_campaign_power.py.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import scipy.stats

from toolkit.campaign_verdict import ALPHA, CampaignVerdict, RunEvidence, expected_cell_power, run_cells
from toolkit.excitation import RoadExcitation
from toolkit.model import Model
from toolkit.power import (
    FACTOR_RANGE,
    ROAD_LEVEL,
    Detectable,
    DetectableFactors,
    _Derivatives,
    _smallest,
    _welch_grid,
    tunable_parameters,
    welch_plan,
)
from toolkit.response import road_psd
from toolkit.validation import ValidationSpec


@dataclass(frozen=True, kw_only=True)
class RunSetting:
    """What the pooled test needs of a run before any data: its point, speed, fs and length (a
    ``toolkit.campaign_verdict.RunEvidence`` carries the same fields)."""

    name: str
    point: str
    speed_m_s: float
    fs: float
    duration_s: float
    tracks: str = "same"


@dataclass(frozen=True, kw_only=True)
class CampaignPower(DetectableFactors):
    """Detectable factors of each parameter by the campaign verdict over ``n_runs`` runs at level ``alpha``
    (the road level, fitted to each run, is never listed as not seen)."""

    alpha: float
    n_runs: int
    dof: int
    UNLISTED: ClassVar[tuple[str, ...]] = (ROAD_LEVEL,)

    def context(self) -> dict:
        return {
            "detection_probability": self.detection,
            "factor_range": list(FACTOR_RANGE),
            "false_fail_probability": self.alpha,
            "n_runs": self.n_runs,
            "dof": self.dof,
            "not_detectable": list(self.not_seen),
            "method": "toolkit.campaign_power (noncentral chi^2 of the pooled test; no Monte Carlo)",
            "notes": list(self.notes),
        }

    def words(self) -> str:
        """One sentence: which parameters this campaign verdict could not have seen."""
        if not self.not_seen:
            return (
                f"Over these {self.n_runs} runs the campaign verdict would see a change of x0.1 or x10 in every "
                f"parameter with probability >= {self.detection:g} (the road level is fitted to each run)."
            )
        return (
            f"Over these {self.n_runs} runs the campaign verdict could not have seen a change of any size within "
            f"x0.1-x10 (probability >= {self.detection:g}) in: {', '.join(self.not_seen)} (the road level is "
            "fitted to each run)."
        )


class _Pooled:
    """The runs' cells and base expectations; :meth:`detect` is P(fail) of the pooled test at one change."""

    def __init__(self, model: Model, runs, spec: ValidationSpec, alpha: float):
        self.model, self.spec, self.alpha = model, spec, alpha
        self.derivatives = _Derivatives(model)
        self.runs = []
        for r in runs:
            nperseg, step, k, dof = welch_plan(r.fs, r.duration_s, spec.resolution_hz)
            freq_all = np.arange(nperseg // 2 + 1) * r.fs / nperseg
            cells = run_cells(model, freq_all, r.fs, nperseg=nperseg, step=step, n_segments=k, dof=dof,
                              point=r.point, speed_m_s=r.speed_m_s, spec=spec, tracks=r.tracks, name=r.name)  # fmt: skip
            road = RoadExcitation(speed_m_s=r.speed_m_s, gq_n0_m3=1.0, tracks=r.tracks)
            bins = tuple(int(b) for b in np.round(freq_all[cells.sel] * nperseg / r.fs))
            flat, inverse, wts = _welch_grid(float(r.fs), int(nperseg), "hann", bins)
            base = road_psd(model, r.point, flat, road, fs=r.fs).psd_m2_s4_hz
            self.runs.append((r, cells, freq_all, nperseg, road, (flat, inverse, wts), base))
        self.dof = int(sum(len(c.index) - 1 for _, c, *_ in self.runs))
        self.critical = float(scipy.stats.chi2.isf(alpha, self.dof))
        self.false_fail = alpha
        self.last_change = math.inf
        self._ratio: dict = {}

    def _expected(self, scaled, key, run) -> np.ndarray:
        """E'_b of the changed model on one run's cells."""
        r, cells, freq_all, nperseg, road, (flat, inverse, wts), base = run
        if road.track_mix.shape[1] != 1:  # two road components: no speed-free ratio, evaluate the run itself
            return expected_cell_power(scaled, cells, freq_all, r.fs, nperseg, point=r.point,
                                       speed_m_s=r.speed_m_s, tracks=r.tracks)[0]  # fmt: skip
        grid = (key, r.point, float(r.fs), int(nperseg))
        if grid not in self._ratio:  # |T'|^2 / |T|^2 on the grid: one evaluation for every run at this fs
            unit = RoadExcitation(speed_m_s=1.0, gq_n0_m3=1.0)
            self._ratio = {k: v for k, v in self._ratio.items() if k[0] == key}
            self._ratio[grid] = (
                road_psd(scaled, r.point, flat, unit, fs=r.fs).psd_m2_s4_hz
                / road_psd(self.model, r.point, flat, unit, fs=r.fs).psd_m2_s4_hz
            )
        E = (base * self._ratio[grid])[inverse] @ wts
        return np.array([E[idx].sum() for idx in cells.index])

    def noncentrality(self, name: str, factor: float) -> float:
        """lambda of the pooled statistic when the measured runs come from the model with ``name`` x ``factor``."""
        scaled = self.derivatives.scaled(name, factor)
        lam, change = 0.0, 0.0
        for run in self.runs:
            cells = run[1]
            d = np.log(self._expected(scaled, (name, factor), run) / cells.expected)
            v = cells.variance
            lam += float(np.sum((d - np.sum(d / v) / np.sum(1 / v)) ** 2 / v))
            change = max(change, float(np.max(np.abs(d))))
        self.last_change = change
        return lam

    def detect(self, name: str, factor: float) -> float:
        try:
            lam = self.noncentrality(name, factor)
        except (ValueError, np.linalg.LinAlgError, FloatingPointError):
            self.last_change = math.inf
            return math.nan
        return float(scipy.stats.ncx2.sf(self.critical, self.dof, lam)) if lam > 0 else self.alpha


def campaign_power(
    model: Model,
    runs: list[RunEvidence | RunSetting] | tuple[RunEvidence | RunSetting, ...],
    parameters: list[str] | None = None,
    *,
    alpha: float = ALPHA,
    spec: ValidationSpec | None = None,
) -> CampaignPower:
    """Detectable factors of every connection parameter (default) by the pooled test over ``runs`` (their
    settings only: RunEvidence of a verdict, or RunSetting of runs not yet compared)."""
    from harvib.base.errors import HarvibError

    runs = tuple(runs)
    if not runs:
        raise HarvibError("campaign power: no run")
    spec = spec or ValidationSpec()
    names = list(parameters) if parameters is not None else tunable_parameters(model)
    for n in names:
        if n not in model.parameters:
            raise HarvibError(
                f"campaign power: parameter {n!r} unknown; known: {', '.join(sorted(model.parameters))}"
            )
    setup = _Pooled(model, runs, spec, alpha)
    table = {
        n: Detectable(
            decrease=_smallest(setup, n, (FACTOR_RANGE[0], 0.5)),
            increase=_smallest(setup, n, (FACTOR_RANGE[1], 2.0)),
        )
        for n in names
    }
    table[ROAD_LEVEL] = Detectable(decrease=None, increase=None)
    return CampaignPower(
        parameters=table,
        alpha=alpha,
        n_runs=len(runs),
        dof=setup.dof,
        notes=("road level fitted to each run: not detectable by construction",),
    )


def with_power(
    verdict: CampaignVerdict, model: Model, parameters: list[str] | None = None
) -> CampaignVerdict:
    """``verdict`` with what it could have seen over its own runs (:func:`campaign_power`)."""
    return dataclasses.replace(
        verdict, power=campaign_power(model, verdict.runs, parameters, alpha=verdict.alpha)
    )
