"""The pooled verdict of a model over every run of a day: one goodness-of-fit test, each run's road fitted.

Per-run verdicts fit the road level to each run's RMS and then have little power left (one 30 s run
cannot see k4, toolkit.power). This test pools the spectral shape of all runs:

- each run's Welch PSD (``toolkit.spectra.welch_psd`` at the spec's resolution, mean removed) is
  summed over cells of the model's valid band (1/3-octave bands, merged until each holds at least
  ``MIN_BINS`` bins; bins within two bins of a model sine line are left out), giving band powers B_b;
- the model's expected band powers for a unit road, E_b (``toolkit.power.expected_welch_bins``: the
  exact sampled PSD at the run's point, speed and fs, through the Welch spectral window);
- under the model, B_b = g E_b chi^2_m / m with g the run's road level (a nuisance, fitted) and m
  Satterthwaite's dof of the band sum (bin correlations ``toolkit.whittle.bin_correlation``), so
  y_b = log(B_b / E_b) - E[log chi^2_m / m] has mean log g and variance psi'(m/2) (the log-gamma moments);
- log g is the weighted mean of y_b (its maximum-likelihood estimate under the normal approximation) and
  the run's statistic sum (y_b - log g)^2 / psi'(m/2) is chi^2 with (cells - 1) dof; the runs are
  independent, so the day's statistic is the sum, chi^2 with the summed dof (the Whittle likelihood of
  band-averaged periodograms, Whittle 1953; a log-spectral chi^2 test as in Priestley 1981, 6.2).

The model fails when p < ``ALPHA`` (0.01). The false-fail rate is measured in
benchmarks/bench_campaign_verdict.py (docs/validation.md states it). The cells, E_b and m_b depend on the
model and the run's setting only (:func:`run_cells`); ``toolkit.campaign_power`` uses them for the test's
power (``CampaignVerdict.power``, set by ``toolkit.campaign_power.with_power``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.special
import scipy.stats

from harvib.base.errors import HarvibError
from toolkit import whittle
from toolkit.excitation import RoadExcitation
from toolkit.model import Model
from toolkit.power import MAX_LAG, expected_welch_bins
from toolkit.response import point_label
from toolkit.spectra import third_octave_bands, welch_psd
from toolkit.validation import ValidationSpec

ALPHA = 0.01
MIN_BINS = 4
LINE_GUARD_BINS = 2


@dataclass(frozen=True, kw_only=True)
class RunEvidence:
    """One run's part of the pooled test: statistic, dof, fitted road level and the worst cell."""

    name: str
    statistic: float
    dof: int
    gq_n0_m3: float
    worst_band: str
    worst_z: float
    fs: float
    speed_m_s: float
    point: str
    duration_s: float
    tracks: str = "same"

    @property
    def p_value(self) -> float:
        return float(scipy.stats.chi2.sf(self.statistic, self.dof))

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "statistic": self.statistic,
            "dof": self.dof,
            "p_value": self.p_value,
            "gq_n0_m3_fitted": self.gq_n0_m3,
            "worst_band": self.worst_band,
            "worst_z": self.worst_z,
            "fs": self.fs,
            "speed_m_s": self.speed_m_s,
            "point": self.point,
            "duration_s": self.duration_s,
        }


@dataclass(frozen=True, kw_only=True)
class CampaignVerdict:
    """The pooled test over the runs; ``passed`` when p >= alpha."""

    statistic: float
    dof: int
    p_value: float
    alpha: float
    runs: tuple[RunEvidence, ...]
    band_hz: tuple[float, float]
    notes: tuple[str, ...] = field(default=())
    power: object | None = (
        None  # toolkit.campaign_power.CampaignPower of this test (``campaign_power.with_power``)
    )

    @property
    def passed(self) -> bool:
        return self.p_value >= self.alpha

    @property
    def power_words(self) -> str:
        return self.power.words() if self.power is not None else ""

    @property
    def criteria(self) -> list[dict]:
        crit = float(scipy.stats.chi2.isf(self.alpha, self.dof)) if self.dof > 0 else math.nan
        return [
            {
                "name": f"pooled band-power goodness of fit over {len(self.runs)} runs, {self.band_hz[0]:g}-"
                f"{self.band_hz[1]:g} Hz (chi^2, each run's road level fitted)",
                "value": self.statistic,
                "threshold": crit,
                "dof": self.dof,
                "p_value": self.p_value,
                "alpha": self.alpha,
                "pass": self.passed,
                "rule": f"statistic <= chi^2_{self.dof} quantile at 1 - alpha (p >= {self.alpha:g})",
            }
        ]

    def summary(self) -> str:
        word = "PASS" if self.passed else "FAIL"
        worst = max(self.runs, key=lambda r: r.statistic / max(r.dof, 1), default=None)
        tail = f"; largest misfit {worst.name} ({worst.worst_band}, z = {worst.worst_z:.1f})" if worst else ""
        return (
            f"Campaign verdict: {word} - pooled goodness of fit of {len(self.runs)} runs, chi^2 = "
            f"{self.statistic:.1f} on {self.dof} dof, p = {self.p_value:.2g} (fails below {self.alpha:g}){tail}"
        )

    def to_dict(self) -> dict:
        return {
            "pass": self.passed,
            "statistic": self.statistic,
            "dof": self.dof,
            "p_value": self.p_value,
            "alpha": self.alpha,
            "criteria": self.criteria,
            "band_hz": list(self.band_hz),
            "runs": [r.to_dict() for r in self.runs],
            "notes": list(self.notes),
            "method": "toolkit.campaign_verdict (docs/validation.md)",
            "power": self.power.to_dict() if self.power is not None else None,
            "power_context": self.power.context() if self.power is not None else None,
            "power_words": self.power_words,
        }


def _cells(freq: np.ndarray, used: np.ndarray, lo: float, hi: float) -> list[tuple[str, np.ndarray]]:
    """Contiguous 1/3-octave cells of the used bins, merged upward until each has MIN_BINS bins."""
    table = third_octave_bands(max(lo, 0.1), hi)
    edges = sorted({lo, hi, *[e for e in table.lower_hz if lo < e < hi]})
    cells: list[tuple[float, float, np.ndarray]] = []
    start = edges[0]
    for b in edges[1:]:
        sel = used & (freq >= start) & (freq < b)
        if sel.sum() >= MIN_BINS or b == edges[-1]:
            cells.append((start, b, sel))
            start = b
    if len(cells) > 1 and cells[-1][2].sum() < MIN_BINS:  # a short last cell joins its neighbour
        a, _, s1 = cells[-2]
        _, b, s2 = cells.pop()
        cells[-1] = (a, b, s1 | s2)
    return [(f"{a:.3g}-{b:.3g} Hz", sel) for a, b, sel in cells if sel.sum() > 0]


@dataclass(frozen=True)
class RunCells:
    """The cells of one run's test, fixed by the model and the run's setting (not by its data): the Welch bins
    of the valid band kept (``sel`` of the Welch grid), each cell's bin indices into them, its expected power
    for a unit road (E_b, summed over the cell) and Satterthwaite's dof m_b."""

    sel: np.ndarray
    labels: tuple[str, ...]
    index: tuple[np.ndarray, ...]
    expected: np.ndarray
    dof: np.ndarray

    @property
    def variance(self) -> np.ndarray:
        """psi'(m/2): the variance of log(chi^2_m / m) of each cell."""
        return scipy.special.polygamma(1, self.dof / 2)

    @property
    def log_bias(self) -> np.ndarray:
        """E[log(chi^2_m / m)] = psi(m/2) - log(m/2) of each cell."""
        return scipy.special.digamma(self.dof / 2) - np.log(self.dof / 2)


def expected_cell_power(model, cells: RunCells, freq_all, fs, nperseg, *, point, speed_m_s, tracks="same"):
    """E_b of ``model`` (unit road) on ``cells``: the exact sampled PSD through the Welch spectral window."""
    freq = np.asarray(freq_all)[cells.sel]
    road = RoadExcitation(speed_m_s=speed_m_s, gq_n0_m3=1.0, tracks=tracks)
    E = expected_welch_bins(model, point_label(point), road, fs, freq, nperseg)
    return np.array([E[idx].sum() for idx in cells.index]), E


def run_cells(
    model: Model,
    freq_all,
    fs: float,
    *,
    nperseg: int,
    step: int,
    n_segments: int,
    dof: float,
    point,
    speed_m_s: float,
    spec: ValidationSpec,
    tracks: str = "same",
    name: str = "run",
) -> RunCells:
    """The cells of a run's Welch grid ``freq_all`` (see module): valid band, sine lines left out, E_b and m_b."""
    freq_all = np.asarray(freq_all, float)
    lo, hi = spec.valid_band(fs)
    sel = (freq_all >= lo) & (freq_all < hi)
    freq = freq_all[sel]
    res = fs / nperseg
    used = np.ones(freq.size, bool)
    for src in model.sources:
        for t in src.terms:
            if t.frequency_hz > 0:
                used &= np.abs(freq - t.frequency_hz) > LINE_GUARD_BINS * res
    labels, index = zip(*[(label, np.flatnonzero(c)) for label, c in _cells(freq, used, lo, hi)], strict=True)
    cells = RunCells(sel=sel, labels=labels, index=index, expected=np.zeros(0), dof=np.zeros(0))
    expected, E = expected_cell_power(
        model, cells, freq_all, fs, nperseg, point=point, speed_m_s=speed_m_s, tracks=tracks
    )
    rho = whittle.bin_correlation("hann", nperseg, step, int(n_segments), MAX_LAG)
    m = []
    for idx in index:
        s = E[idx]
        gaps = np.subtract.outer(idx, idx)
        corr = np.where(np.abs(gaps) <= MAX_LAG, rho[np.minimum(np.abs(gaps), MAX_LAG)], 0.0)
        m.append(
            dof * s.sum() ** 2 / float(s @ corr @ s)
        )  # Satterthwaite: 2 mean^2 / var, var = (2/nu) s' R s
    if len(m) < 2:
        raise HarvibError(f"{name}: {len(m)} band(s) in the valid band {lo:g}-{hi:g} Hz; expected at least 2")
    return RunCells(sel=sel, labels=labels, index=index, expected=expected, dof=np.array(m))


def run_evidence(
    model: Model,
    x,
    fs: float,
    *,
    point,
    speed_m_s: float,
    name: str = "run",
    spec: ValidationSpec | None = None,
    tracks: str = "same",
) -> RunEvidence:
    """One run's statistic (see module): band powers against the model's, road level fitted."""
    spec = spec or ValidationSpec()
    x = np.asarray(x, float)
    est = welch_psd(x - x.mean(), fs, resolution_hz=spec.resolution_hz)
    nperseg = int(est.attrs["nperseg"])
    cells = run_cells(
        model,
        est.index.to_numpy(),
        fs,
        nperseg=nperseg,
        step=nperseg - int(round(est.attrs["overlap"] * nperseg)),
        n_segments=int(est.attrs["n_segments"]),
        dof=float(est.attrs["dof"]),
        point=point,
        speed_m_s=speed_m_s,
        spec=spec,
        tracks=tracks,
        name=name,
    )
    P = est["psd"].to_numpy()[cells.sel]
    y = np.log(np.array([P[idx].sum() for idx in cells.index]) / cells.expected) - cells.log_bias
    v = cells.variance
    log_g = float(np.sum(y / v) / np.sum(1 / v))
    z = (y - log_g) / np.sqrt(v)
    k = int(np.argmax(np.abs(z)))
    return RunEvidence(
        name=name,
        statistic=float(np.sum(z**2)),
        dof=len(y) - 1,
        gq_n0_m3=math.exp(log_g),
        worst_band=cells.labels[k],
        worst_z=float(z[k]),
        fs=float(fs),
        speed_m_s=float(speed_m_s),
        point=point_label(point),
        duration_s=x.size / fs,
        tracks=tracks,
    )


def pooled_verdict(runs, *, alpha: float = ALPHA, spec: ValidationSpec | None = None) -> CampaignVerdict:
    """Sum of the runs' statistics against chi^2 with the summed dof."""
    runs = tuple(runs)
    if not runs:
        raise HarvibError("campaign verdict: no run could be compared with the model")
    if not 0 < alpha < 1:
        raise HarvibError(f"alpha = {alpha!r}: expected a probability in (0, 1)")
    spec = spec or ValidationSpec()
    stat = float(sum(r.statistic for r in runs))
    dof = int(sum(r.dof for r in runs))
    fs_min = min(r.fs for r in runs)
    return CampaignVerdict(
        statistic=stat,
        dof=dof,
        p_value=float(scipy.stats.chi2.sf(stat, dof)),
        alpha=alpha,
        runs=runs,
        band_hz=spec.valid_band(fs_min),
        notes=(
            "each run's road level is fitted (a nuisance): the test is of the spectral shape "
            "across runs, speeds and sample rates",
        ),
    )
