"""ISO 2631-1:1997 (+ Amd 1:2010) frequency weightings Wk, Wd, Wf, Wc, We, Wj as digital filters.

Each weighting is the product of up to four analogue sections (ISO 2631-1 Annex A, the parameters
f1..f6, Q4..Q6 in ``docs/iso2631.md``): band-limiting high-pass and low-pass (2nd-order
Butterworth at f1, f2), the acceleration-velocity transition (1 + s/w3)/(1 + s/(Q4 w4) + (s/w4)²)
and the upward step (1 + s/(Q5 w5) + (s/w5)²)/(1 + s/(Q6 w6) + (s/w6)²)·(w5/w6)². Every section
becomes one biquad fitted to the sample rate (``matched_biquad``: poles by impulse invariance, the
numerator by a least-squares match of the squared magnitude, Vicanek 2016), so the digital response
is within 0.2 dB of the analogue one up to fs/10 at any fs (about 0.03 dB in practice; a plain or
prewarped bilinear transform is 0.3-0.9 dB off there, because it compresses the steep roll-offs).
Tested against ISO 2631-1 Tables 3 and 4 and against Annex A evaluated in continuous time.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.signal

from harvib.base.errors import HarvibError

__all__ = ["WeightingParameters", "WEIGHTINGS", "analogue_response", "matched_biquad", "weighting_sos", "digital_response",
           "settling_time_s", "backcast", "apply_weighting"]  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class WeightingParameters:
    """Parameters of one weighting (ISO 2631-1 Annex A); a ``None`` frequency is infinite (section absent)."""

    name: str
    use: str
    f1_hz: float
    f2_hz: float
    f3_hz: float | None = None
    f4_hz: float | None = None
    q4: float | None = None
    f5_hz: float | None = None
    q5: float | None = None
    f6_hz: float | None = None
    q6: float | None = None
    gain: float = 1.0

    def analogue_sections(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """(b, a, characteristic frequency in Hz) of each section in descending powers of s (Annex A)."""
        w1, w2 = 2 * math.pi * self.f1_hz, 2 * math.pi * self.f2_hz
        out = [
            (np.array([1.0, 0.0, 0.0]), np.array([1.0, math.sqrt(2) * w1, w1**2]), self.f1_hz),  # high-pass
            (np.array([0.0, 0.0, w2**2]), np.array([1.0, math.sqrt(2) * w2, w2**2]), self.f2_hz),  # low-pass
        ]
        if self.f4_hz is not None:  # acceleration-velocity transition
            w4 = 2 * math.pi * self.f4_hz
            num = (
                [0.0, w4**2 / (2 * math.pi * self.f3_hz), w4**2]
                if self.f3_hz is not None
                else [0.0, 0.0, w4**2]
            )
            out.append((np.array(num), np.array([1.0, w4 / self.q4, w4**2]), self.f4_hz))
        if self.f5_hz is not None:  # upward step
            w5, w6 = 2 * math.pi * self.f5_hz, 2 * math.pi * self.f6_hz
            # (1 + s/(Q5 w5) + (s/w5)^2) / (1 + s/(Q6 w6) + (s/w6)^2) * (w5/w6)^2: gain (w5/w6)^2 at DC, 1 above
            out.append(
                (
                    np.array([1.0, w5 / self.q5, w5**2]),
                    np.array([1.0, w6 / self.q6, w6**2]),
                    math.sqrt(self.f5_hz * self.f6_hz),
                )
            )
        return out


# ISO 2631-1:1997 Annex A parameters (docs/iso2631.md; the same numbers as ISO 8041-1:2017 Table B.1).
WEIGHTINGS: dict[str, WeightingParameters] = {
    "Wk": WeightingParameters(name="Wk", use="z seat surface, standing, recumbent (except head); feet",
                              f1_hz=0.4, f2_hz=100.0, f3_hz=12.5, f4_hz=12.5, q4=0.63,
                              f5_hz=2.37, q5=0.91, f6_hz=3.35, q6=0.91),
    "Wd": WeightingParameters(name="Wd", use="x, y seat surface, standing, recumbent; seat-back y, z",
                              f1_hz=0.4, f2_hz=100.0, f3_hz=2.0, f4_hz=2.0, q4=0.63),
    "Wf": WeightingParameters(name="Wf", use="z motion sickness", f1_hz=0.08, f2_hz=0.63, f3_hz=None,
                              f4_hz=0.25, q4=0.86, f5_hz=0.0625, q5=0.80, f6_hz=0.1, q6=0.80),
    "Wc": WeightingParameters(name="Wc", use="x seat-back", f1_hz=0.4, f2_hz=100.0, f3_hz=8.0, f4_hz=8.0, q4=0.63),
    "We": WeightingParameters(name="We", use="rotational rx, ry, rz (seated)", f1_hz=0.4, f2_hz=100.0,
                              f3_hz=1.0, f4_hz=1.0, q4=0.63),
    "Wj": WeightingParameters(name="Wj", use="x, y, z under the head (recumbent)", f1_hz=0.4, f2_hz=100.0,
                              f5_hz=3.75, q5=0.91, f6_hz=5.32, q6=0.91),
}  # fmt: skip


def _params(name: str) -> WeightingParameters:
    try:
        return WEIGHTINGS[name]
    except KeyError:
        raise HarvibError(
            f"weighting={name!r}: expected one of {', '.join(WEIGHTINGS)} (ISO 2631-1)"
        ) from None


def analogue_response(name: str, freq_hz) -> np.ndarray:
    """Complex H(j 2 pi f) of the continuous-time weighting, product of the Annex A sections (ISO 2631-1 A.2)."""
    p = _params(name)
    s = 2j * math.pi * np.asarray(freq_hz, dtype=float)
    h = np.full(s.shape, p.gain, dtype=complex)
    for b, a, _ in p.analogue_sections():
        h *= np.polyval(b, s) / np.polyval(a, s)
    return h


def _phi(w: np.ndarray) -> np.ndarray:
    """Vicanek's basis (phi0, phi1, phi2) with |c0 + c1 z^-1 + c2 z^-2|^2 = C0 phi0 + C1 phi1 + C2 phi2."""
    phi1 = np.sin(w / 2) ** 2
    phi0 = 1.0 - phi1
    return np.column_stack([phi0, phi1, 4 * phi0 * phi1])


def matched_biquad(b: np.ndarray, a: np.ndarray, fs: float, f0_hz: float) -> np.ndarray:
    """One sos row matching the analogue section b(s)/a(s) in magnitude (Vicanek 2016, "Matched
    second order digital filters"): poles by impulse invariance z = e^(sT), the numerator's
    squared-magnitude coefficients (B0, B1, B2) by least squares on the relative error over
    0 < f < fs/2, then factored into a minimum-phase numerator."""
    T = 1.0 / fs
    poles = np.roots(a)
    az = np.real(np.poly(np.exp(poles * T)))
    A = np.array([(1 + az[1] + az[2]) ** 2, (1 - az[1] + az[2]) ** 2, -4 * az[2]])
    nyq = fs / 2
    f = np.unique(np.concatenate([np.geomspace(min(f0_hz / 100, nyq / 1e3), nyq * 0.999, 400),
                                  np.linspace(nyq / 200, nyq * 0.999, 200)]))  # fmt: skip
    s = 2j * math.pi * f
    target = np.abs(np.polyval(b, s) / np.polyval(a, s)) ** 2
    P = _phi(2 * math.pi * f * T)
    den = P @ A
    # rows scaled to the relative error of |H|^2; above fs/8 (beyond what is promised) weighted down
    weight = np.where(f <= fs / 8, 1.0, 0.05) / (target * den)
    if b[-1] == 0 and b[-2] == 0:  # double zero at DC (the high-pass): numerator g (1 - z^-1)^2 exactly
        g2, *_ = np.linalg.lstsq(
            (16 * P[:, 1] ** 2 * weight)[:, None], np.where(f <= fs / 8, 1.0, 0.05), rcond=None
        )
        bz = math.sqrt(max(float(g2[0]), 0.0)) * np.array([1.0, -2.0, 1.0])
        return np.concatenate([bz, az])
    X = P * weight[:, None]
    scale = np.abs(X).max(axis=0)
    coef, *_ = np.linalg.lstsq(X / scale, np.where(f <= fs / 8, 1.0, 0.05), rcond=None)
    B = coef / scale
    W, V = math.sqrt(max(B[0], 0.0)), math.sqrt(max(B[1], 0.0))
    best = None
    for v in (V, -V):
        total = (W + v) / 2
        disc = total**2 + B[2]
        root = math.sqrt(max(disc, 0.0))
        cand = np.array([(total + root) / 2, (W - v) / 2, (total - root) / 2])
        if best is None or disc >= 0 > best[0]:
            best = (disc, cand)
    bz = best[1]
    return np.concatenate([bz, az])


@functools.lru_cache(maxsize=64)
def _sos(name: str, fs: float) -> np.ndarray:
    p = _params(name)
    sos = np.array([matched_biquad(b, a, fs, f0) for b, a, f0 in p.analogue_sections()])
    sos[0, :3] *= p.gain
    sos.flags.writeable = False
    return sos


def weighting_sos(name: str, fs: float) -> np.ndarray:
    """Second-order sections (``scipy.signal.sosfilt`` layout) of weighting ``name`` at sample rate ``fs``.

    One matched biquad per Annex A section (``matched_biquad``: impulse-invariant poles, least-squares
    magnitude numerator; ISO 8041-1 allows any realisation within the tolerance of the analogue response).
    """
    if not (isinstance(fs, (int, float, np.floating)) and math.isfinite(fs) and fs > 0):
        raise HarvibError(f"fs={fs!r}: expected a positive sample rate in Hz")
    return _sos(name, float(fs))


def digital_response(name: str, fs: float, freq_hz) -> np.ndarray:
    """Complex frequency response of the digital weighting at ``freq_hz``."""
    f = np.asarray(freq_hz, dtype=float)
    _, h = scipy.signal.sosfreqz(weighting_sos(name, fs).copy(), worN=f.ravel(), fs=fs)
    return h.reshape(f.shape)


def settling_time_s(name: str, n_time_constants: float = 8.0) -> float:
    """``n_time_constants`` times the slowest decay time 1/|Re p| of the Annex A poles (s)."""
    slowest = max(1.0 / abs(np.roots(a).real).min() for _, a, _ in _params(name).analogue_sections())
    return n_time_constants * slowest


BACKCAST_ORDER = 24  # AR order of the backcast
BACKCAST_FIT_S = 10.0  # the record's first seconds the AR model is fitted to


def _ar_forward_backward(r: np.ndarray, order: int) -> np.ndarray:
    """AR(order) coefficients a (r[n] ~ sum_k a_k r[n-k]) by forward-backward least squares (the
    modified covariance method, Marple 1987 ch. 8): unbiased for sinusoids, unlike Yule-Walker,
    whose windowed autocorrelation bends a low-frequency sine's poles inside the unit circle."""
    n = r.size
    lagged = np.lib.stride_tricks.sliding_window_view(r, order + 1)  # rows r[n-order .. n]
    fwd = lagged[:, ::-1]  # [r[n], r[n-1], ..., r[n-order]]
    rows = np.vstack([fwd[:, 1:], lagged[:, 1:]])
    target = np.concatenate([fwd[:, 0], lagged[:, 0]])
    scale = math.sqrt(float(np.dot(r, r)) / n) or 1.0
    a, *_ = np.linalg.lstsq(rows / scale, target / scale, rcond=1e-10)
    return a


def _stabilised(den: np.ndarray) -> np.ndarray:
    """The polynomial with every root outside the unit circle reflected to 1/conj(z) (same spectrum shape)."""
    roots = np.roots(den)
    out = np.abs(roots) > 1.0
    if not out.any():
        return den
    roots[out] = 1.0 / np.conj(roots[out])
    return np.real(np.poly(roots))


def backcast(
    x: np.ndarray, n: int, fs: float, *, order: int = BACKCAST_ORDER, fit_s: float = BACKCAST_FIT_S
) -> np.ndarray:
    """The ``n`` samples before the record, predicted from its start (Box & Jenkins backforecasting).

    An AR(order) model of the time-reversed first ``fit_s`` seconds, mean removed, fitted by
    forward-backward least squares and made stable (roots reflected into the unit circle), is run
    forward from the record's first samples with no innovation: a sine continues as itself (its
    poles sit on the unit circle), a random signal decays to its conditional mean. Chronological order.
    """
    n_fit = min(x.size, max(50 * order, int(fit_s * fs)))
    r = x[:n_fit][::-1]
    mean = float(r.mean())
    r = r - mean
    if n_fit < 4 * order:
        return np.full(n, x[0])
    if not np.dot(r, r) > 0:
        return np.full(n, mean)
    den = _stabilised(np.concatenate([[1.0], -_ar_forward_backward(r, order)]))
    zi = scipy.signal.lfiltic([1.0], den, y=r[-order:][::-1])
    ahead, _ = scipy.signal.lfilter([1.0], den, np.zeros(n), zi=zi)
    return ahead[::-1] + mean


def apply_weighting(x, fs: float, name: str, *, start: str = "backcast") -> np.ndarray:
    """Frequency-weighted acceleration a_w(t) of a 1-D record (ISO 2631-1 clause 6.1 / Annex A).

    ``start="backcast"`` first runs the filter, from the steady state of a constant, over the
    record's past predicted by :func:`backcast` for eight time constants of the slowest pole, so
    the weighting's start-up transient does not enter a_w, MTVV or VDV (a sine of any phase reads
    its steady-state RMS to 1e-4 from 2 Hz up; a constant offset such as gravity gives 0). ``start="rest"``
    filters from rest (the signal taken as zero before the record).
    """
    a = np.asarray(x, dtype=float)
    sos = weighting_sos(name, fs).copy()
    if start == "rest":
        return scipy.signal.sosfilt(sos, a)
    if start != "backcast":
        raise HarvibError(f"start={start!r}: expected 'backcast' or 'rest'")
    if a.ndim != 1:
        raise HarvibError(f"x has shape {a.shape}: expected a 1-D record")
    if a.size < 2:
        return scipy.signal.sosfilt(sos, a)
    head = backcast(a, int(math.ceil(settling_time_s(name) * fs)), fs)
    zi = scipy.signal.sosfilt_zi(sos) * head[0]
    _, zf = scipy.signal.sosfilt(sos, head, zi=zi)
    out, _ = scipy.signal.sosfilt(sos, a, zi=zf)
    return out
