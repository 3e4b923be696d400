"""Modal identification from measured FRFs: poly-reference least-squares complex frequency domain
(pLSCF, "PolyMAX"; Guillaume et al. 2003, Peeters et al. 2004), a stabilisation diagram, physical-mode
selection and the mode shapes by least-squares frequency domain (LSFD).

The FRFs of one input to n_o outputs are fitted as the transposed right matrix fraction
H(ω)ᵀ = B(ω) A(ω)⁻¹ with an n_o × n_o matrix denominator A(z) = Σ_r α_r z^r, z = e^(jωΔt),
Δt = 1/(2 f_max): the outputs play the references, so one model order gives n_o p poles and a
participation vector per pole. The reduced normal equations M = 2 Σ (T − Sᵀ R⁻¹ S) are solved with
α_p = I; the poles are the eigenvalues of A's block companion matrix, λ = ln(z)/Δt, f_n = |λ|/2π,
ζ = −Re λ/|λ|. Orders 1..p_max give the stabilisation diagram; a pole is stable when the order
below has one within ``STABLE_DF`` in frequency and ``STABLE_DZETA`` in damping; a mode is physical
when, in the upper half of the orders, a cluster of poles (one per order, within ``CLUSTER_DF`` of the
cluster's median frequency and ``CLUSTER_DZETA`` of its median damping, 0 < ζ < ``MAX_ZETA``) is present
in at least ``MIN_STABLE_SHARE`` of the orders with at least ``MIN_STABLE_POLES`` of them stable, and it
is no mains line the FRF's spectra show (``toolkit.mains``); given the FRF's random error, its peak
contribution must be at least ``MIN_SNR`` times that error (else it is a fit to noise). Measured on 18 simulated 30 s runs of the
paper model (13 averages, three frame points; docs/frf_contributions.md): modes 7, 8, 9 found in 14, 13,
12 of them, 2 modes more than 3 % from every model mode; order-to-order stability alone found
0, 2, 2. Mode shapes: residues of
H(ω) = Σ_k R_k/(jω − λ_k) + R_k*/(jω − λ_k*) + residual terms, by linear least squares (LSFD).

sdypy-EMA (``pyema``) implements the same estimator but imports matplotlib at module level, which the
toolkit layer may not (docs/dependencies.md); this is its ~100 lines in numpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from harvib.base.errors import HarvibError

__all__ = [
    "ModalPole",
    "ModalIdentification",
    "plscf_poles",
    "stabilisation",
    "identify_modes",
    "lsfd_shapes",
    "selection_rule",
]

MAX_ORDER = 24
STABLE_DF = 0.01  # relative frequency change between consecutive orders of a stable pole
STABLE_DZETA = 0.05  # relative damping change
MIN_STABLE_SHARE = 0.6
MAX_ZETA = 0.3
CLUSTER_DF = 0.02  # a mode's poles over the orders: within 2 % of their median frequency
CLUSTER_DZETA = 0.25  # and within 25 % of their median damping
MIN_STABLE_POLES = 3  # of which at least 3 stable from the order below
MIN_SNR = (
    5.0  # a mode's peak contribution |R|/|Re λ| over the FRF's random error there (root-sum over outputs)
)


@dataclass(frozen=True)
class ModalPole:
    """One identified mode: natural frequency (|λ|/2π), damping ratio, the number of upper orders whose
    pole joins its cluster (``stable_orders``), shape at the outputs."""

    frequency_hz: float
    damping_ratio: float
    stable_orders: int
    shape: np.ndarray  # complex residue per output (the mode shape up to a complex factor)


@dataclass(frozen=True)
class ModalIdentification:
    """The stabilisation diagram (one row per pole and order) and the physical modes selected from it."""

    diagram: pd.DataFrame  # order, frequency_hz, damping_ratio, stable
    modes: tuple[ModalPole, ...]
    fmin_hz: float
    fmax_hz: float
    excluded_mains_hz: tuple[float, ...]
    below_noise: tuple[tuple[float, float, float], ...] = ()  # (f_n, ζ, contribution / random error) left out


def selection_rule() -> str:
    """The stability and physical-mode rule in words, from the constants (for the dashboard and the report)."""
    return (
        f"a pole is stable when the order below has one within {100 * STABLE_DF:g} % in frequency and "
        f"{100 * STABLE_DZETA:g} % in damping; a mode is kept when, over the upper half of the orders, its poles "
        f"stay within {100 * CLUSTER_DF:g} % of their median frequency and {100 * CLUSTER_DZETA:g} % of their median "
        f"damping in {100 * MIN_STABLE_SHARE:g} % of the orders ({MIN_STABLE_POLES} of them stable), "
        f"with 0 < ζ < {MAX_ZETA:g} and a peak contribution at least {MIN_SNR:g} times the FRF's random error"
    )


def _basis(freq_hz: np.ndarray, order: int, dt: float) -> np.ndarray:
    """z^r, r = 0..order, z = exp(j 2π f Δt): (nf, order + 1)."""
    return np.exp(1j * 2 * np.pi * np.outer(freq_hz, np.arange(order + 1)) * dt)


def _normal_blocks(f: np.ndarray, h: np.ndarray, order: int, weights: np.ndarray | None, dt: float):
    """R = Re(XᴴX), S = Re(XᴴY), T = Re(YᴴY) of the pLSCF equation error at ``order``; those of a lower order
    are their leading blocks (the basis z^r is a prefix)."""
    m = h.shape[1]
    w = 1.0 / np.maximum(np.sqrt(np.mean(np.abs(h) ** 2, axis=1)), 1e-300) if weights is None else weights
    omega = _basis(f, order, dt)  # (nf, p+1)
    x = w[:, None] * omega
    y = -(w[:, None, None] * omega[:, :, None] * h[:, None, :]).reshape(f.size, (order + 1) * m)
    return np.real(x.conj().T @ x), np.real(x.conj().T @ y), np.real(y.conj().T @ y)


def _poles_from_blocks(r, s, t, order: int, m: int, dt: float) -> np.ndarray:
    """Reduced normal equations M = 2 (T − Sᵀ R⁻¹ S), α_p = I, block companion eigenvalues, λ = ln z / Δt."""
    n, k = order + 1, (order + 1) * m
    r, s, t = r[:n, :n], s[:n, :k], t[:k, :k]
    mm = 2 * (t - s.T @ np.linalg.solve(r, s))
    pm = order * m
    alpha = -np.linalg.lstsq(mm[:pm, :pm], mm[:pm, pm:], rcond=None)[0]  # α_0..α_{p-1} stacked, α_p = I
    comp = np.zeros((pm, pm))  # block companion: z^p v = -Σ α_r z^r v
    comp[: pm - m, m:] = np.eye(pm - m)
    comp[pm - m :, :] = -alpha.reshape(order, m, m).transpose(1, 0, 2).reshape(m, pm)
    z = np.linalg.eigvals(comp).astype(complex)
    z = z[np.abs(z) > 0]
    return np.log(z) / dt


def plscf_poles(
    freq_hz: np.ndarray,
    h: np.ndarray,
    order: int,
    *,
    weights: np.ndarray | None = None,
    dt: float | None = None,
) -> np.ndarray:
    """Continuous-time poles λ (rad/s) of an order-``order`` pLSCF fit of ``h`` (nf, n_out) for one input.

    The outputs are the matrix denominator's dimension (the transposed FRF); ``weights`` (nf,) scale
    the equation error per frequency (default 1/RMS over the outputs of |H|)."""
    f = np.asarray(freq_hz, dtype=float)
    h = np.asarray(h, dtype=complex).reshape(f.size, -1)
    dt = 1.0 / (2 * f.max()) if dt is None else dt
    return _poles_from_blocks(*_normal_blocks(f, h, order, weights, dt), order, h.shape[1], dt)


def _physical(lam: np.ndarray, fmin_hz: float, fmax_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """(f_n, ζ) of the poles with Im λ > 0, 0 < ζ < 1 and f_n inside the band, sorted by frequency."""
    lam = lam[lam.imag > 0]
    fn = np.abs(lam) / (2 * np.pi)
    zeta = -lam.real / np.abs(lam)
    keep = (zeta > 0) & (zeta < 1) & (fn >= fmin_hz) & (fn <= fmax_hz)
    order = np.argsort(fn[keep])
    return fn[keep][order], zeta[keep][order]


def stabilisation(
    freq_hz, h, *, max_order: int = MAX_ORDER, fmin_hz: float | None = None, fmax_hz: float | None = None
) -> pd.DataFrame:
    """Poles of orders 1..max_order (rows: order, frequency_hz, damping_ratio, stable)."""
    f = np.asarray(freq_hz, dtype=float)
    h = np.asarray(h, dtype=complex).reshape(f.size, -1)
    lo, hi = (f.min() if fmin_hz is None else fmin_hz), (f.max() if fmax_hz is None else fmax_hz)
    dt = 1.0 / (2 * f.max())
    blocks = _normal_blocks(f, h, max_order, None, dt)
    rows, prev = [], (np.array([]), np.array([]))
    for p in range(1, max_order + 1):
        fn, zeta = _physical(_poles_from_blocks(*blocks, p, h.shape[1], dt), lo, hi)
        for fi, zi in zip(fn, zeta, strict=True):
            stable = bool(
                np.any((np.abs(prev[0] - fi) <= STABLE_DF * fi) & (np.abs(prev[1] - zi) <= STABLE_DZETA * zi))
            )
            rows.append({"order": p, "frequency_hz": fi, "damping_ratio": zi, "stable": stable})
        prev = (fn, zeta)
    return pd.DataFrame(rows, columns=["order", "frequency_hz", "damping_ratio", "stable"])


def _select(diagram: pd.DataFrame, max_order: int) -> list[tuple[float, float, int]]:
    """(f_n, ζ, count) of the physical modes: clusters of poles of the upper half of the orders, one per
    order, within ``CLUSTER_DF`` of the cluster's median frequency and ``CLUSTER_DZETA`` of its median
    damping (0 < ζ < MAX_ZETA), present in at least MIN_STABLE_SHARE of those orders and stable
    (``STABLE_DF``, ``STABLE_DZETA`` from the order below) in at least MIN_STABLE_POLES of them.

    Consistency with the cluster rather than with the order below: with few averages (a 30 s record) the
    poles of a real mode move by 1-2 % in frequency and 5-15 % in damping from order to order, so
    order-to-order stability alone drops modes a longer record shows; noise poles wander further."""
    n_orders = max_order - max_order // 2
    upper = diagram[(diagram["order"] > max_order // 2) & (diagram["damping_ratio"] < MAX_ZETA)]
    f_all = upper["frequency_hz"].to_numpy()
    z_all = upper["damping_ratio"].to_numpy()
    o_all = upper["order"].to_numpy()
    s_all = upper["stable"].to_numpy(bool)
    found: list[tuple[float, float, int]] = []
    for seed in np.argsort(f_all):
        f0 = f_all[seed]
        if any(abs(f0 - g[0]) <= CLUSTER_DF * g[0] for g in found):
            continue
        members = _cluster(f_all, z_all, o_all, f0)
        if members is None:
            continue
        fn, zeta, idx = members
        if len(idx) >= MIN_STABLE_SHARE * n_orders and s_all[idx].sum() >= MIN_STABLE_POLES:
            if not any(abs(fn - g[0]) <= CLUSTER_DF * g[0] for g in found):
                found.append((fn, zeta, len(idx)))
    return sorted(found)


def _cluster(f: np.ndarray, z: np.ndarray, order: np.ndarray, f0: float):
    """(median f_n, median ζ, indices) of the poles consistent with a mode near ``f0``: per order the pole
    nearest in frequency within CLUSTER_DF, then those within CLUSTER_DF and CLUSTER_DZETA of the medians
    (iterated once, so one stray pole does not move the centre)."""
    centre_f, centre_z = f0, None
    idx = np.array([], dtype=int)
    for _ in range(3):
        near = np.nonzero(np.abs(f - centre_f) <= CLUSTER_DF * centre_f)[0]
        if centre_z is not None:
            near = near[np.abs(z[near] - centre_z) <= CLUSTER_DZETA * centre_z]
        if not near.size:
            return None
        pick = {}
        for i in near[np.argsort(np.abs(f[near] - centre_f))]:
            pick.setdefault(int(order[i]), i)  # the nearest pole of each order
        idx = np.array(sorted(pick.values()), dtype=int)
        centre_f, centre_z = float(np.median(f[idx])), float(np.median(z[idx]))
    return centre_f, centre_z, idx


def lsfd_shapes(freq_hz, h, poles_rad_s: Sequence[complex]) -> np.ndarray:
    """Residues (n_modes, n_out) of h (nf, n_out) for the given poles, with constant and 1/(jω)² residual
    terms for the modes outside the band (least-squares frequency domain)."""
    f = np.asarray(freq_hz, dtype=float)
    h = np.asarray(h, dtype=complex).reshape(f.size, -1)
    jw = 2j * np.pi * f
    lam = np.asarray(poles_rad_s, dtype=complex)
    cols = [1 / (jw[:, None] - lam[None]), 1 / (jw[:, None] - lam.conj()[None]), np.ones((f.size, 1)),
            1 / jw[:, None] ** 2]  # fmt: skip
    design = np.hstack(cols)
    coef, *_ = np.linalg.lstsq(design, h, rcond=None)
    return coef[: lam.size]


def identify_modes(
    freq_hz,
    h,
    *,
    fmin_hz: float,
    fmax_hz: float,
    max_order: int = MAX_ORDER,
    mains_hz: Sequence[float] = (),
    noise=None,
) -> ModalIdentification:
    """pLSCF stabilisation diagram of ``h`` (nf, n_out) between ``fmin_hz`` and ``fmax_hz``, its physical
    modes (stable, 0 < ζ < MAX_ZETA, not within ``toolkit.mains.TOL_HZ`` of a line in ``mains_hz``) and
    their shapes at the outputs. ``noise`` (nf, n_out): the standard deviation of each H estimate (e.g.
    Bendat & Piersol 9.65's random error); given it, a mode whose peak contribution sqrt(Σ_o |R_o|²)/|Re λ|
    is below MIN_SNR times the root-sum of the noise at f_n is a fit to noise and left out (``below_noise``)."""
    from toolkit.mains import TOL_HZ

    f = np.asarray(freq_hz, dtype=float)
    h = np.asarray(h, dtype=complex).reshape(f.size, -1)
    band = (f >= fmin_hz) & (f <= fmax_hz) & np.all(np.isfinite(h), axis=1)
    for hum in mains_hz:  # a mains line is no part of the structure's response
        band &= np.abs(f - hum) > TOL_HZ
    if band.sum() < 4 * h.shape[1] + 8:
        raise HarvibError(
            f"modal identification: {int(band.sum())} usable bins between {fmin_hz:g} and "
            f"{fmax_hz:g} Hz; a finer resolution or a wider band is needed"
        )
    fb, hb = f[band], h[band]
    diagram = stabilisation(fb, hb, max_order=max_order, fmin_hz=fmin_hz, fmax_hz=fmax_hz)
    picked = [g for g in _select(diagram, max_order)
              if not any(abs(g[0] - hum) <= TOL_HZ for hum in mains_hz)]  # fmt: skip
    lam = [complex(-z * 2 * np.pi * fn, 2 * np.pi * fn * math.sqrt(1 - z * z)) for fn, z, _ in picked]
    shapes = lsfd_shapes(fb, hb, lam) if lam else np.zeros((0, h.shape[1]), complex)
    keep, below = list(range(len(picked))), []
    if noise is not None and lam:
        sigma = np.asarray(noise, dtype=float).reshape(f.size, -1)[band]
        keep = []
        for i, (fn, z, _) in enumerate(picked):
            level = float(np.sqrt(np.sum(sigma[int(np.argmin(np.abs(fb - fn)))] ** 2)))
            snr = (
                float(np.sqrt(np.sum(np.abs(shapes[i]) ** 2)) / abs(lam[i].real)) / level
                if level > 0
                else math.inf
            )
            if snr >= MIN_SNR:
                keep.append(i)
            else:
                below.append((fn, z, snr))
        if below:  # the residues of the modes kept, without the noise poles in the fit
            lam = [lam[i] for i in keep]
            shapes = lsfd_shapes(fb, hb, lam) if lam else np.zeros((0, h.shape[1]), complex)
            picked = [picked[i] for i in keep]
    modes = tuple(ModalPole(frequency_hz=fn, damping_ratio=z, stable_orders=c, shape=shapes[i])
                  for i, (fn, z, c) in enumerate(picked))  # fmt: skip
    return ModalIdentification(
        diagram=diagram,
        modes=modes,
        fmin_hz=float(fmin_hz),
        fmax_hz=float(fmax_hz),
        excluded_mains_hz=tuple(float(x) for x in mains_hz),
        below_noise=tuple(below),
    )
