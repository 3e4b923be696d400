"""Frequency-response functions between two measured channels, and their peaks against a model's modes.

The FRF here is *measured* (from two channels' spectra); the *model's* FRF (from M, C, K) is
``toolkit.response.frf``.

H1 = G_xy / G_xx (unbiased by noise on the output), H2 = G_yy / G_yx (unbiased by noise on the
input) and the ordinary coherence gamma² = |G_xy|² / (G_xx G_yy) from Welch-averaged auto- and
cross-spectra (Bendat & Piersol, *Random Data*, 4th ed., 9.1-9.2). The interval of |H1| and of its
phase at the level ``confidence`` is each one's own: given the input, the error of H1 is complex
Gaussian with the noise estimated from 2(n_d - 1) real dof (Goodman 1965), so its component along H1
(magnitude) and across it (phase) are Student t: |H1| ± r_m, phase ± asin(r_m/|H1|),
r_m = t(2(n_d - 1); (1 + confidence)/2) sqrt((1 - gamma²) / (2 (n_d - 1) gamma²)) |H1| (asymptotically
Bendat & Piersol's random error eq. 9.65 times the normal quantile). Bendat & Piersol eq. 9.90,
r² = 2/(n_d - 2) F(2, n_d - 2; alpha) (1 - gamma²)/gamma² |H1|², is a *joint* region of gain and
phase, about 1.8 times wider: it is kept as ``h1_joint_radius`` and covers the magnitude alone
at 99.9 %, not at its label. n_d is the number of independent averages (the equivalent dof of the
overlapped Welch average over 2, ``toolkit.spectra.welch_dof``).
Peaks of |H1| (parabolic interpolation) carry a half-power damping estimate; ``mode_table`` identifies
the modes by poly-reference LSCF (``toolkit.modal_id``: stabilisation diagram, physical-mode selection,
mains lines left out), puts them beside the model's modes visible at the same points and, with several
output points, the MAC of the identified shape against the model's mode shape.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.fft
import scipy.signal
import scipy.stats

from harvib.base.errors import HarvibError
from toolkit.spectra import FREQ_INDEX, _one_sided_factor, welch_dof

__all__ = [
    "FrequencyResponse",
    "frf",
    "FrfPeak",
    "frf_peaks",
    "mac",
    "mode_table",
    "identify",
    "mains_lines_in",
]

_CHUNK_SAMPLES = 2_000_000


@dataclass(frozen=True, kw_only=True, eq=False)
class FrequencyResponse:
    """H1, H2 (output unit per input unit), coherence, the intervals of |H1| and of its phase at
    ``confidence`` each, and the radius of Bendat & Piersol's joint region (eq. 9.90), one value per bin."""

    freq_hz: np.ndarray
    h1: np.ndarray
    h2: np.ndarray
    coherence: np.ndarray
    h1_mag_lower: np.ndarray
    h1_mag_upper: np.ndarray
    h1_phase_ci_rad: np.ndarray
    h1_joint_radius: np.ndarray
    gxx: np.ndarray
    gyy: np.ndarray
    fs: float
    resolution_hz: float
    n_segments: int
    n_independent: float
    confidence: float
    input_name: str = "input"
    output_name: str = "output"
    input_unit: str = ""
    output_unit: str = ""

    @property
    def unit(self) -> str:
        return f"({self.output_unit})/({self.input_unit})" if self.input_unit or self.output_unit else ""

    def to_frame(self) -> pd.DataFrame:
        """One row per bin, indexed by ``frequency (Hz)``."""
        return pd.DataFrame({
            "h1_mag": np.abs(self.h1), "h1_phase_rad": np.angle(self.h1), "h2_mag": np.abs(self.h2),
            "h2_phase_rad": np.angle(self.h2), "coherence": self.coherence, "h1_mag_lower": self.h1_mag_lower,
            "h1_mag_upper": self.h1_mag_upper, "h1_phase_ci_rad": self.h1_phase_ci_rad,
            "h1_joint_radius": self.h1_joint_radius,
        }, index=pd.Index(self.freq_hz, name=FREQ_INDEX))  # fmt: skip

    def to_dict(self) -> dict:
        return {"input": self.input_name, "output": self.output_name, "unit": self.unit, "fs": self.fs,
                "resolution_hz": self.resolution_hz, "n_segments": self.n_segments,
                "n_independent": self.n_independent, "confidence": self.confidence,
                "frequency_hz": self.freq_hz, **{k: v.to_numpy() for k, v in self.to_frame().items()}}  # fmt: skip


def _spectra(x, y, nperseg, step, n_seg, w):
    """Welch sums of |X|², |Y|², conj(X) Y over the segments (mean removed per segment)."""
    nb = nperseg // 2 + 1
    sxx, syy, sxy = np.zeros(nb), np.zeros(nb), np.zeros(nb, dtype=complex)
    sx = np.lib.stride_tricks.sliding_window_view(x, nperseg)[::step][:n_seg]
    sy = np.lib.stride_tricks.sliding_window_view(y, nperseg)[::step][:n_seg]
    per = max(1, _CHUNK_SAMPLES // nperseg)
    for i in range(0, n_seg, per):
        bx, by = sx[i : i + per], sy[i : i + per]
        X = scipy.fft.rfft((bx - bx.mean(axis=1, keepdims=True)) * w, axis=1)
        Y = scipy.fft.rfft((by - by.mean(axis=1, keepdims=True)) * w, axis=1)
        sxx += (X.real**2 + X.imag**2).sum(axis=0)
        syy += (Y.real**2 + Y.imag**2).sum(axis=0)
        sxy += (X.conj() * Y).sum(axis=0)
    return sxx, syy, sxy


def frf(
    x,
    y,
    fs: float,
    *,
    resolution_hz: float = 0.25,
    window: str = "hann",
    overlap: float = 0.5,
    confidence: float = 0.95,
    input_name: str = "input",
    output_name: str = "output",
    input_unit: str = "",
    output_unit: str = "",
) -> FrequencyResponse:
    """Measured H1, H2, coherence and the H1 confidence band of output ``y`` per input ``x`` (Bendat & Piersol
    9.1-9.2); the model's FRF is ``toolkit.response.frf``."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.ndim != 1 or y.ndim != 1 or x.size != y.size:
        raise HarvibError(
            f"x and y: expected two 1-D records of one length, got shapes {x.shape} and {y.shape}"
        )
    if not (math.isfinite(fs) and fs > 0):
        raise HarvibError(f"fs={fs!r}: expected a positive sample rate in Hz")
    if not (resolution_hz > 0 and math.isfinite(resolution_hz)):
        raise HarvibError(f"resolution_hz={resolution_hz!r}: expected a positive bin spacing in Hz")
    if not 0 <= overlap < 1:
        raise HarvibError(f"overlap={overlap!r}: expected 0 <= overlap < 1")
    if not 0 < confidence < 1:
        raise HarvibError(f"confidence={confidence!r}: expected 0 < confidence < 1")
    nperseg = int(round(fs / resolution_hz))
    step = max(1, int(round(nperseg * (1 - overlap))))
    n_seg = 0 if nperseg > x.size else 1 + (x.size - nperseg) // step
    if n_seg < 3:
        raise HarvibError(
            f"resolution_hz={resolution_hz:g}: a record of {x.size / fs:g} s holds {n_seg} segments of "
            f"{nperseg / fs:g} s; an FRF needs at least 3 averages (coarser resolution or a longer record)"
        )
    try:
        w = scipy.signal.get_window(window, nperseg, fftbins=True)
    except (ValueError, TypeError) as exc:
        raise HarvibError(f"window={window!r}: not a window scipy.signal.get_window knows ({exc})") from None
    sxx, syy, sxy = _spectra(x, y, nperseg, step, n_seg, w)
    # one-sided densities as scipy.signal.welch/csd: doubled except at DC and (even nperseg) Nyquist
    scale = _one_sided_factor(nperseg) / (n_seg * fs * float(np.dot(w, w)))
    gxx, gyy, gxy = sxx * scale, syy * scale, sxy * scale
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = gxy / gxx
        h2 = gyy / np.conj(gxy)
        coh = np.clip(np.abs(gxy) ** 2 / (gxx * gyy), 0.0, 1.0)
        nd = welch_dof(w, step, n_seg) / 2  # independent averages equivalent to the overlapped ones
        fcrit = scipy.stats.f.ppf(confidence, 2, max(nd - 2, 1e-9)) if nd > 2 else math.inf
        mag = np.abs(h1)
        r = np.sqrt(2.0 / max(nd - 2, 1e-9) * fcrit * (1 - coh) / coh) * mag  # B&P 9.90, joint
        nu = 2 * max(nd - 1, 1e-9)
        r_m = scipy.stats.t.ppf((1 + confidence) / 2, nu) * np.sqrt((1 - coh) / (coh * nu)) * mag
        phase_ci = np.where(r_m < mag, np.arcsin(np.minimum(r_m / mag, 1.0)), math.pi)
    return FrequencyResponse(
        freq_hz=scipy.fft.rfftfreq(nperseg, 1 / fs), h1=h1, h2=h2, coherence=coh,
        h1_mag_lower=np.maximum(mag - r_m, 0.0), h1_mag_upper=mag + r_m, h1_phase_ci_rad=phase_ci,
        h1_joint_radius=r, gxx=gxx, gyy=gyy,
        fs=float(fs), resolution_hz=fs / nperseg, n_segments=n_seg, n_independent=float(nd), confidence=confidence,
        input_name=input_name, output_name=output_name, input_unit=input_unit, output_unit=output_unit,
    )  # fmt: skip


# ------------------------------------------------------------------------------------- peaks
@dataclass(frozen=True, kw_only=True)
class FrfPeak:
    """A resonance peak of |H1|: frequency (parabolic interpolation), height, coherence there, and the
    half-power damping ratio (f_b - f_a) / (2 f_n) (Ewins, *Modal Testing*, 4.3), NaN when the peak is
    too broad or too close to the band edges to find both half-power points."""

    frequency_hz: float
    magnitude: float
    coherence: float
    damping_ratio: float
    bin: int


def frf_peaks(
    resp: FrequencyResponse,
    *,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
    max_peaks: int = 6,
    min_coherence: float = 0.5,
    prominence_db: float = 6.0,
    mains_hz: Sequence[float] = (),
) -> list[FrfPeak]:
    """The strongest peaks of |H1| between ``fmin_hz`` and ``fmax_hz`` where the coherence is at least
    ``min_coherence``, sorted by frequency; a peak within ``toolkit.mains.TOL_HZ`` of a hum line in
    ``mains_hz`` (``mains_lines_in``, ``toolkit.quality.hum_frequencies_hz``) is no resonance and is left out."""
    from toolkit.mains import TOL_HZ

    f = resp.freq_hz
    mag = np.abs(resp.h1)
    lo = fmin_hz if fmin_hz is not None else 2 * resp.resolution_hz
    hi = fmax_hz if fmax_hz is not None else resp.fs / 2
    sel = (f >= lo) & (f <= hi) & np.isfinite(mag) & (mag > 0)
    if sel.sum() < 3:
        return []
    logm = np.full(mag.size, -np.inf)
    logm[sel] = 20 * np.log10(mag[sel])
    idx, props = scipy.signal.find_peaks(np.where(sel, logm, -1e300), prominence=prominence_db)
    # a peak needs both neighbours inside the band (a band edge is not a resonance)
    idx = [
        i
        for i in idx
        if 0 < i < f.size - 1
        and sel[i - 1]
        and sel[i + 1]
        and resp.coherence[i] >= min_coherence
        and not any(abs(f[i] - hum) <= TOL_HZ for hum in mains_hz)
    ]
    idx = sorted(sorted(idx, key=lambda i: -mag[i])[:max_peaks])
    out = []
    for i in idx:
        fi, mi = f[i], mag[i]
        if 0 < i < f.size - 1:  # parabolic interpolation of the dB values
            a, b, c = logm[i - 1], logm[i], logm[i + 1]
            den = a - 2 * b + c
            d = 0.5 * (a - c) / den if den != 0 and np.isfinite(den) else 0.0
            fi = f[i] + d * resp.resolution_hz
            mi = 10 ** ((b - 0.25 * (a - c) * d) / 20)
        out.append(FrfPeak(frequency_hz=float(fi), magnitude=float(mi), coherence=float(resp.coherence[i]),
                           damping_ratio=_half_power_damping(f, mag, i, mi, fi), bin=int(i)))  # fmt: skip
    return out


def _half_power_damping(f, mag, i, peak, fn) -> float:
    level = peak / math.sqrt(2)
    left = np.nonzero(mag[:i] < level)[0]
    right = np.nonzero(mag[i + 1 :] < level)[0]
    if not left.size or not right.size:
        return math.nan
    j, k = left[-1], i + 1 + right[0]
    fa = np.interp(level, [mag[j], mag[j + 1]], [f[j], f[j + 1]])
    fb = np.interp(level, [mag[k], mag[k - 1]], [f[k], f[k - 1]])
    return float((fb - fa) / (2 * fn))


def mac(a, b) -> float:
    """Modal assurance criterion |a^H b|² / ((a^H a)(b^H b)) (Allemang & Brown 1982)."""
    a, b = np.asarray(a, dtype=complex), np.asarray(b, dtype=complex)
    den = np.vdot(a, a).real * np.vdot(b, b).real
    return float(abs(np.vdot(a, b)) ** 2 / den) if den > 0 else math.nan


# ------------------------------------------------------------------------------------- model modes
def mains_lines_in(responses: Sequence[FrequencyResponse]) -> list[float]:
    """Frequencies of the mains hum lines the FRFs' input or output spectra show (``toolkit.mains``)."""
    from toolkit.mains import hum_lines

    found = set()
    for r in responses:
        for g in (r.gxx, r.gyy):
            found.update(round(h.frequency_hz, 6) for h in hum_lines(r.freq_hz, g, fs=r.fs))
    return sorted(found)


def identify(
    responses: Sequence[FrequencyResponse],
    *,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
    max_order: int | None = None,
    mains_hz: Sequence[float] = (),
):
    """pLSCF modal identification (``toolkit.modal_id``) of one input's FRFs to several outputs, the bins of
    mains hum lines the spectra show (and of those in ``mains_hz``) left out and no mode kept there."""
    from toolkit import modal_id

    f = responses[0].freq_hz
    h = np.column_stack([r.h1 for r in responses])
    lo = max(2 * responses[0].resolution_hz, MODAL_FMIN_HZ) if fmin_hz is None else fmin_hz
    hi = min(responses[0].fs / 2, MODAL_FMAX_HZ) if fmax_hz is None else fmax_hz
    # the random error of each H1 (Bendat & Piersol 9.65: |H1| sqrt((1 - γ²) / (2 γ² n_d))): a mode must stand out of it
    with np.errstate(divide="ignore", invalid="ignore"):
        noise = np.column_stack(
            [
                np.abs(r.h1) * np.sqrt((1 - r.coherence) / (2 * r.coherence * r.n_independent))
                for r in responses
            ]
        )
    return modal_id.identify_modes(
        f,
        h,
        fmin_hz=lo,
        fmax_hz=hi,
        mains_hz=sorted(set(mains_lines_in(responses)) | {float(x) for x in mains_hz}),
        max_order=max_order or modal_id.MAX_ORDER,
        noise=np.where(np.isfinite(noise), noise, 0.0),
    )


MODAL_FMIN_HZ = 0.5  # ISO 2631-1's band starts here; below, the road's rigid-body response
MODAL_FMAX_HZ = 20.0


def _pair_modes(measured_hz, model_hz, visible, max_error_percent: float) -> dict[int, int]:
    """{identified index: model index}, one to one: the (identified, visible model mode) pairs within
    ``max_error_percent`` in natural frequency taken in order of increasing relative error, each mode used once."""
    cand = sorted(
        (abs(f - fm) / fm, k, j)
        for k, f in enumerate(measured_hz)
        for j, fm in enumerate(model_hz)
        if visible[j] and fm > 0 and abs(f - fm) <= max_error_percent / 100 * fm
    )
    out: dict[int, int] = {}
    for _, k, j in cand:
        if k not in out and j not in out.values():
            out[k] = j
    return out


def mode_table(
    responses: Sequence[FrequencyResponse],
    model,
    points: Sequence[tuple[str, float, float]],
    *,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
    min_share: float = 0.01,
    max_error_percent: float = 25.0,
    identification=None,
) -> pd.DataFrame:
    """Modes identified by pLSCF (``identify``) against the model's modes seen at the output points.

    ``responses``: one FRF per output point (same input and frequency bins); ``points``: the
    (body, longitudinal_m, lateral_m) of each output. Each identified mode (stable in the
    stabilisation diagram, 0 < ζ < 0.3, not a mains line) is paired one to one (``_pair_modes``, nearest
    first) with a model mode whose amplitude at the points is at least ``min_share`` of the largest (a mode
    that does not move the points cannot be seen; the paper model's mode 2 moves the frame points by 4.9 %
    of the largest and is identified at 1.04 Hz) and within ``max_error_percent`` of it in natural
    frequency (else the model columns stay empty: no mode explains it, e.g. an aliased mode or a machine
    tone). With two or more points,
    ``mac`` compares the identified shape (LSFD residues) with the model's mode shape at the points.
    Frequencies are natural frequencies |λ|/2π on both sides.
    """
    from toolkit.model import Attachment
    from toolkit.modes import modal_analysis

    if not responses or len(responses) != len(points):
        raise HarvibError(f"points: expected one point per FRF ({len(responses)}), got {len(points)}")
    f0 = responses[0].freq_hz
    if any(r.freq_hz.shape != f0.shape or not np.allclose(r.freq_hz, f0) for r in responses):
        raise HarvibError("responses: expected FRFs on the same frequency bins (same fs and resolution)")
    G = np.array(
        [model.point_gradient(Attachment(body=b, longitudinal_m=lo, lateral_m=la)) for b, lo, la in points]
    )
    modal = modal_analysis(model)
    shapes = G @ modal.shapes.to_numpy()  # (points, modes)
    amp = np.sqrt((shapes**2).sum(axis=0))
    visible = amp >= min_share * amp.max() if amp.size and amp.max() > 0 else np.zeros(amp.size, bool)
    ident = (
        identification
        if identification is not None
        else identify(responses, fmin_hz=fmin_hz, fmax_hz=fmax_hz)
    )
    power = np.sqrt(sum(np.abs(r.h1) ** 2 for r in responses))
    coh = np.min([r.coherence for r in responses], axis=0)
    modes = modal.modes
    fn_model = modes["frequency_hz"].to_numpy()
    pairs = _pair_modes([p.frequency_hz for p in ident.modes], fn_model, visible, max_error_percent)
    rows = []
    for k, p in enumerate(ident.modes):
        i = int(np.argmin(np.abs(f0 - p.frequency_hz)))
        row = {"measured_frequency_hz": p.frequency_hz, "measured_damping_ratio": p.damping_ratio,
               "stable_orders": p.stable_orders, "coherence": float(coh[i]), "peak_magnitude": float(power[i])}  # fmt: skip
        m = pairs.get(k)
        if m is not None:
            fm = float(fn_model[m])
            row.update(model_mode=int(modes.index[m]), model_frequency_hz=fm,
                       model_damping_ratio=float(modes["damping_ratio"].iloc[m]),
                       model_dominant_dof=str(modes["dominant_dof"].iloc[m]),
                       frequency_error_percent=100 * (p.frequency_hz - fm) / fm)  # fmt: skip
            if len(responses) > 1:
                row["mac"] = mac(p.shape, shapes[:, m])
        rows.append(row)
    cols = [
        "measured_frequency_hz",
        "measured_damping_ratio",
        "stable_orders",
        "coherence",
        "peak_magnitude",
        "model_mode",
        "model_frequency_hz",
        "model_damping_ratio",
        "model_dominant_dof",
        "frequency_error_percent",
    ]
    if len(responses) > 1:
        cols.append("mac")
    table = pd.DataFrame(rows, columns=cols)
    table.index = pd.RangeIndex(1, len(rows) + 1, name="mode")
    table.attrs.update(
        points=[f"{b}:{lo:g}:{la:g}" for b, lo, la in points],
        visible_modes=[int(modes.index[m]) for m in range(len(modes)) if visible[m]],
        band_hz=[ident.fmin_hz, ident.fmax_hz],
        excluded_mains_hz=list(ident.excluded_mains_hz),
        method="pLSCF",
    )
    return table
