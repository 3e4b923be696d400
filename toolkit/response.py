"""Model frequency-response functions and exact acceleration PSDs at body points.

The FRF here is the *model's* (from M, C, K); the FRF *measured* between two channels (H1/H2 with coherence)
is ``toolkit.transfer.frf``.

Stable API (used by ``toolkit.calibrate`` and the comfort/source-contribution code):

- :func:`frf` -- acceleration FRFs ``(nf, n_out, n_in)`` of DOFs or body points for every
  input: the two road tracks (``left_track``, ``right_track``, in (m/s^2)/m, the wheel damping
  seeing q' = j w q) and each internal source (``F5`` ..., in (m/s^2)/N). Continuous time:
  a(jw) = -w^2 g^T (K - w^2 M + j w C)^-1 B(jw) u(jw) (e.g. Ewins, Modal Testing, 2.7), one complex
  solve per frequency, batched as one ``numpy.linalg.solve`` on a stacked (nf, n, n) array.
- :func:`road_input_psd` -- one-sided PSD S_q(f) (m^2/Hz) of one track's elevation for the
  ISO 8608 road at its speed (``toolkit.road``: OU filter of docs/model_and_simulation.md, G_q(n0) (n/n0)^-2 / v
  above n_min) and the (2 x 2) track cross-spectral matrix S_q L L^T (``RoadExcitation.track_mix``;
  the two tracks are simultaneous, the wheels share one axle, so there is no time delay).
- :func:`road_psd` -- the exact one-sided acceleration PSD at a point under that road, either
  of the continuous system (``fs=None``) or of the sampled system that ``toolkit.simulate``
  integrates (``fs`` given: first-order hold, q' as the hold's backward slope, the exact AR(1)
  road). The sampled PSD integrates over [0, fs/2] to ``toolkit.stationary.expected_rms``^2; the
  continuous one diverges slowly above the band (the c q'/m feed-through is white), so its
  RMS is only defined for a band. :func:`road_psd_by_component` splits it per independent road
  component (additive contributions).
- :func:`sine_lines` -- steady-state lines of the internal sources at a point (frequency,
  peak amplitude, mean square), per source and term.

Conventions: frequencies in Hz, one-sided PSDs in (m/s^2)^2/Hz (integral over f >= 0 = variance),
points as ``BODY:LONG:LAT`` strings (``toolkit.model.parse_point``) or (body, long_m, lat_m).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd

from harvib.base.errors import HarvibError
from toolkit.excitation import RoadExcitation
from toolkit.model import Attachment, Model, parse_point

PointLike = str | tuple[str, float, float]

__all__ = [
    "FRF",
    "PointPSD",
    "frf",
    "point_gradients",
    "road_input_psd",
    "road_track_csd",
    "road_csd_matrix",
    "road_psd",
    "road_psd_by_component",
    "sine_lines",
    "point_label",
]


@dataclass(frozen=True, kw_only=True)
class FRF:
    """Acceleration FRFs: ``values[f, o, i]`` = acceleration of output o per unit input i.

    Track inputs in (m/s^2)/m (elevation), source inputs in (m/s^2)/N; outputs are DOFs
    (rad/s^2 for pitch/roll) or body points (m/s^2, vertical).
    """

    freq_hz: np.ndarray
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    values: np.ndarray

    def to_frame(self, output: str | int = 0) -> pd.DataFrame:
        """One output's FRFs as a complex frame indexed by ``frequency (Hz)``, one column per input."""
        o = self.outputs.index(output) if isinstance(output, str) else int(output)
        return pd.DataFrame(
            self.values[:, o, :],
            index=pd.Index(self.freq_hz, name="frequency (Hz)"),
            columns=list(self.inputs),
        )


@dataclass(frozen=True, kw_only=True)
class PointPSD:
    """One-sided acceleration PSD (m/s^2)^2/Hz at ``point`` under the road; ``fs`` None = continuous."""

    freq_hz: np.ndarray
    psd_m2_s4_hz: np.ndarray
    point: str
    speed_m_s: float
    gq_n0_m3: float
    fs: float | None

    def to_series(self) -> pd.Series:
        return pd.Series(
            self.psd_m2_s4_hz,
            index=pd.Index(self.freq_hz, name="frequency (Hz)"),
            name=f"model PSD at {self.point} ((m/s^2)^2/Hz)",
        )


def _as_point(p: PointLike) -> tuple[str, float, float]:
    if isinstance(p, str):
        return parse_point(p, option="point")
    body, lon, lat = p
    return str(body), float(lon), float(lat)


def point_label(p: PointLike) -> str:
    """``frame:3.5:0`` form of a point."""
    body, lon, lat = _as_point(p)
    return f"{body}:{lon:g}:{lat:g}"


def point_gradients(model: Model, points: Sequence[PointLike]) -> np.ndarray:
    """(n_points, n_dof) maps from DOF accelerations to point vertical accelerations."""
    rows = []
    for p in points:
        body, lon, lat = _as_point(p)
        model.body(body)  # names the model file and the known bodies if unknown
        rows.append(model.point_gradient(Attachment(body=body, longitudinal_m=lon, lateral_m=lat)))
    return np.array(rows).reshape(len(rows), len(model.dofs))


def _freqs(freq_hz) -> np.ndarray:
    f = np.atleast_1d(np.asarray(freq_hz, dtype=float))
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise HarvibError("freq_hz: expected a 1-D array of positive, finite frequencies (Hz)")
    return f


def frf(model: Model, freq_hz, points: Sequence[PointLike] | None = None) -> FRF:
    """The model's acceleration FRFs at the DOFs (``points=None``) or at body points, for every input (the
    measured FRF between two channels is ``toolkit.transfer.frf``).

    a = -w^2 (K - w^2 M + j w C)^-1 [B_k + j w B_c, B_f] -- one batched complex solve.
    """
    f = _freqs(freq_hz)
    mats = model.matrices()
    w = 2 * np.pi * f
    D = mats.K[None] - (w**2)[:, None, None] * mats.M[None] + 1j * w[:, None, None] * mats.C[None]
    B = np.concatenate(
        [
            mats.B_k[None] + 1j * w[:, None, None] * mats.B_c[None],
            np.broadcast_to(mats.B_f[None].astype(complex), (len(f), *mats.B_f.shape)),
        ],
        axis=2,
    )
    acc = -(w**2)[:, None, None] * np.linalg.solve(D, B)  # (nf, n_dof, n_in)
    if points is None:
        outputs = tuple(mats.dofs)
    else:
        G = point_gradients(model, points)
        acc = np.einsum("pd,fdi->fpi", G, acc)
        outputs = tuple(point_label(p) for p in points)
    return FRF(
        freq_hz=f, outputs=outputs, inputs=tuple(mats.ground_inputs) + tuple(mats.source_names), values=acc
    )


def road_input_psd(road: RoadExcitation, freq_hz, gq_n0_m3: float | None = None) -> np.ndarray:
    """One-sided PSD (m^2/Hz) of one track's elevation: b^2 / (a^2 + w^2), a = 2 pi n_min v,
    b^2 = (2 pi n0)^2 G_q(n0) v (the OU road of ``toolkit.road``; = G_q(n0) (n/n0)^-2 / v for n >> n_min)."""
    f = _freqs(freq_hz)
    gq = road.gq_n0 if gq_n0_m3 is None else float(gq_n0_m3)
    v = road.speed_m_s
    a = 2 * np.pi * road.n_min_per_m * v
    b2 = (2 * np.pi * road.n0_per_m) ** 2 * gq * v
    return b2 / (a**2 + (2 * np.pi * f) ** 2)


def road_track_csd(road: RoadExcitation, freq_hz, gq_n0_m3: float | None = None) -> np.ndarray:
    """(nf, 2, 2) one-sided cross-spectral matrix of (left, right) track elevations: S_q(f) L L^T."""
    L = road.track_mix
    return road_input_psd(road, freq_hz, gq_n0_m3)[:, None, None] * (L @ L.T)[None]


def _road_modal(model: Model, g: np.ndarray):
    """Modal form of the road-to-point acceleration map of the flexible system (``toolkit.lti``).

    With s = [y, w], w = y' - D1 q, s' = A s + B q, A = V diag(lambda) V^-1: the point
    acceleration is c (s) + D0 q + D1p q' with c = g P [-Mf^-1 K, -Mf^-1 C] V (modal), so
    T(jw) = sum_i c_i Bm_i / (jw - lambda_i) + D0 + jw D1p. Rigid-body modes are not driven by the road.
    ``g`` is one point's gradient (n_dof,) or several stacked (n_points, n_dof): one eigen-decomposition.
    """
    from toolkit import lti

    mats = model.matrices()
    sp = lti.split_system(mats.M, mats.C, mats.K, mats.B_k, mats.B_c)
    lam, V = np.linalg.eig(sp.A)
    gp = np.atleast_2d(g) @ sp.P
    c = (gp @ np.hstack([-sp.Mf_inv_K, -sp.Mf_inv_C])) @ V  # (n_points, n_state)
    Bm = np.linalg.solve(V, sp.B.astype(complex))
    D0 = gp @ (sp.Mf_inv_B0 - sp.Mf_inv_C @ sp.D1)
    D1p = gp @ sp.D1
    return lam, c[:, :, None] * Bm[None], D0, D1p


def _road_frf_point(model: Model, g: np.ndarray, freq_hz: np.ndarray, fs: float | None) -> np.ndarray:
    """(nf, 2) FRF from the track elevations to the point acceleration, continuous or sampled
    ((nf, n_points, 2) for a stacked ``g`` of shape (n_points, n_dof)).

    Sampled (the simulation's exact FOH system, ``toolkit.lti``): each mode obeys
    z[k+1] = e z[k] + b1 u[k] + b0 u[k+1] (b0 = g1/h, b1 = g0 - g1/h), and the output adds
    D0 u[k] + D1p (u[k] - u[k-1]) / h (q' as the hold's backward slope), so with z = e^(j w / fs)
    T(z) = sum_i r_i (b1_i + z b0_i) / (z - e_i) + D0 + D1p (1 - z^-1) / h.
    """
    from toolkit import lti

    lam, resid, D0, D1p = _road_modal(model, g)
    if fs is None:
        s = 2j * np.pi * freq_hz
        out = (
            np.einsum("fs,psi->fpi", 1.0 / (s[:, None] - lam[None]), resid)
            + D0[None]
            + s[:, None, None] * D1p[None]
        )
    else:
        h = 1.0 / fs
        e, g0, g1 = lti.foh_gains(lam, h)
        b0, b1 = g1 / h, g0 - g1 / h
        z = np.exp(2j * np.pi * freq_hz * h)
        modal = (b1[None] + z[:, None] * b0[None]) / (z[:, None] - e[None])
        out = np.einsum("fs,psi->fpi", modal, resid) + D0[None] + ((1 - 1 / z)[:, None, None] / h) * D1p[None]
    return out[:, 0, :] if np.ndim(g) == 1 else out


def _sampled_road_density(
    road: RoadExcitation, f: np.ndarray, fs: float, gq_n0_m3: float | None
) -> np.ndarray:
    """One-sided density S_qd = 2 sigma^2 / (fs |z - phi|^2) on [0, fs/2] of the AR(1) road sampled at ``fs``."""
    from toolkit.road import filtered_white_noise_coefficients

    if not (np.isfinite(fs) and fs > 0):
        raise HarvibError(f"fs {fs} Hz: expected a positive sample rate")
    if np.any(f > fs / 2 * (1 + 1e-12)):
        raise HarvibError(f"freq_hz: the sampled PSD is defined up to fs/2 = {fs / 2:g} Hz")
    gq = road.gq_n0 if gq_n0_m3 is None else float(gq_n0_m3)
    phi, sigma = filtered_white_noise_coefficients(road.speed_m_s, gq, fs, road.n0_per_m, road.n_min_per_m)
    z = np.exp(2j * np.pi * f / fs)
    return 2 * sigma**2 / (fs * np.abs(z - phi) ** 2)


def road_csd_matrix(
    model: Model,
    points: Sequence[PointLike],
    freq_hz,
    road: RoadExcitation | None = None,
    *,
    fs: float | None = None,
    gq_n0_m3: float | None = None,
) -> np.ndarray:
    """(nf, n_points, n_points) one-sided cross-spectral density matrix of the points' accelerations under
    the road: H S_qq H^H = sum_i (H L_i)(H L_i)^H S_q (Bendat & Piersol, Random Data, 6.2, multiple-input
    systems); its diagonal is :func:`road_psd` at each point. Continuous (``fs=None``) or sampled at ``fs``."""
    road = road if road is not None else RoadExcitation()
    f = _freqs(freq_hz)
    G = point_gradients(model, points)
    T = _road_frf_point(model, G, f, fs) @ road.track_mix  # (nf, n_points, p)
    s = road_input_psd(road, f, gq_n0_m3) if fs is None else _sampled_road_density(road, f, fs, gq_n0_m3)
    return np.einsum("fpi,fqi->fpq", T, T.conj()) * s[:, None, None]


def road_psd_by_component(
    model: Model,
    point: PointLike,
    freq_hz,
    road: RoadExcitation | None = None,
    *,
    fs: float | None = None,
    gq_n0_m3: float | None = None,
) -> np.ndarray:
    """(nf, p) one-sided acceleration PSD at ``point`` from each independent road component
    (columns of ``road.track_mix``: 1 for ``same`` tracks, 2 otherwise); their sum is :func:`road_psd`.

    Continuous (``fs=None``): |H(jw) L_i|^2 S_q(f). Sampled (``fs``): |T(e^(jw/fs)) L_i|^2 S_qd(f)
    with the AR(1) road's one-sided density S_qd = 2 sigma^2 / (fs |z - phi|^2) on [0, fs/2].
    """
    road = road if road is not None else RoadExcitation()
    f = _freqs(freq_hz)
    L = road.track_mix
    g = point_gradients(model, [point])[0]
    if fs is None:
        H = _road_frf_point(model, g, f, None)
        return np.abs(H @ L) ** 2 * road_input_psd(road, f, gq_n0_m3)[:, None]
    s_qd = _sampled_road_density(road, f, fs, gq_n0_m3)
    T = _road_frf_point(model, g, f, fs)
    return np.abs(T @ L) ** 2 * s_qd[:, None]


def road_psd(
    model: Model,
    point: PointLike,
    freq_hz,
    road: RoadExcitation | None = None,
    *,
    fs: float | None = None,
    gq_n0_m3: float | None = None,
) -> PointPSD:
    """Exact one-sided acceleration PSD at ``point`` under the ISO 8608 road (see module docstring).

    ``gq_n0_m3`` overrides the road's G_q(n0); the PSD is proportional to it.
    """
    road = road if road is not None else RoadExcitation()
    f = _freqs(freq_hz)
    comp = road_psd_by_component(model, point, f, road, fs=fs, gq_n0_m3=gq_n0_m3)
    return PointPSD(
        freq_hz=f,
        psd_m2_s4_hz=comp.sum(axis=1),
        point=point_label(point),
        speed_m_s=road.speed_m_s,
        gq_n0_m3=road.gq_n0 if gq_n0_m3 is None else float(gq_n0_m3),
        fs=fs,
    )


def sine_lines(model: Model, point: PointLike) -> pd.DataFrame:
    """Steady-state acceleration lines of the internal sources at ``point``, one row per source term:
    ``source``, ``freq_hz``, ``amplitude_m_s2`` (peak, |H(jw)| A) and ``mean_square_m2_s4`` (|H|^2 A^2 / 2).

    Lines of different sources at one frequency add as phasors (``toolkit.stationary``); this
    table lists them apart, for contributions. Zero-frequency terms are left out.
    """
    rows = []
    terms = [(j, s.name, t) for j, s in enumerate(model.sources) for t in s.terms if t.frequency_hz > 0]
    if terms:
        H = frf(model, [t.frequency_hz for _, _, t in terms], [point]).values[:, 0, :]
        for r, (j, name, t) in enumerate(terms):
            amp = abs(H[r, 2 + j]) * abs(t.amplitude)
            rows.append(
                {
                    "source": name,
                    "freq_hz": t.frequency_hz,
                    "amplitude_m_s2": amp,
                    "mean_square_m2_s4": amp**2 / 2,
                }
            )
    return pd.DataFrame(rows, columns=["source", "freq_hz", "amplitude_m_s2", "mean_square_m2_s4"])
