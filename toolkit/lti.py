"""Exact discrete-time response of M x'' + C x' + K x = B0 u(t) + B1 u'(t).

The inputs are sampled at step h and taken piecewise linear between samples (first-order hold,
so u' is the piecewise-constant slope, as a fixed-step derivative block reports it). For such
inputs the response at the samples is exact: each complex mode z' = lambda z + b u obeys
z[k+1] = e^(lambda h) z[k] + (g0 - g1/h) u[k] + (g1/h) u[k+1] with g0 = (e^(lambda h) - 1)/lambda,
g1 = (e^(lambda h) - 1 - lambda h)/lambda^2 (Franklin, Powell & Workman, Digital Control, 4.3),
run through ``scipy.signal.lfilter``. Rigid-body modes (common null vectors of K and C, such as
the harvester's free pitch about the wheel axle) are split off M-orthogonally and integrated in
closed form, since they make the state matrix defective.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy import signal

_RIGID_TOL = 1e-9


@dataclass(frozen=True, kw_only=True)
class SplitSystem:
    """A second-order system split into rigid-body and flexible parts.

    x = N rho + P y with N^T M P = 0; the flexible part is the first-order system
    s' = A s + B u, s = [y, w], w = y' - D1 u (which removes u' from the state equation).
    """

    N: np.ndarray  # (n, r) rigid-body mode shapes
    P: np.ndarray  # (n, n - r) flexible basis
    Mr_inv_B0: np.ndarray  # (r, m) rigid acceleration per input
    Mr_inv_B1: np.ndarray  # (r, m) rigid velocity jump per unit input
    A: np.ndarray  # (2f, 2f)
    B: np.ndarray  # (2f, m)
    D1: np.ndarray  # (f, m)
    Mf_inv_K: np.ndarray
    Mf_inv_C: np.ndarray
    Mf_inv_B0: np.ndarray

    @property
    def n_rigid(self) -> int:
        return self.N.shape[1]


def rigid_body_modes(K: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the common null space of K and C (motions no connection resists)."""
    stacked = np.vstack([K / max(np.abs(K).max(), 1e-300), C / max(np.abs(C).max(), 1e-300)])
    _, s, vt = np.linalg.svd(stacked)
    rank = int(np.sum(s > _RIGID_TOL * s[0]))
    return vt[rank:].T.copy()


def split_system(M, C, K, B0, B1) -> SplitSystem:
    """Split off rigid-body modes and form the flexible first-order system."""
    M, C, K, B0, B1 = (np.asarray(a, dtype=float) for a in (M, C, K, B0, B1))
    N = rigid_body_modes(K, C)
    if N.shape[1]:
        P = sla.null_space((M @ N).T)
        Mr = N.T @ M @ N
        Mr_inv_B0 = np.linalg.solve(Mr, N.T @ B0)
        Mr_inv_B1 = np.linalg.solve(Mr, N.T @ B1)
    else:
        P = np.eye(M.shape[0])
        Mr_inv_B0 = np.zeros((0, B0.shape[1]))
        Mr_inv_B1 = np.zeros((0, B0.shape[1]))
    Mf, Cf, Kf = P.T @ M @ P, P.T @ C @ P, P.T @ K @ P
    Mf_inv_K = np.linalg.solve(Mf, Kf)
    Mf_inv_C = np.linalg.solve(Mf, Cf)
    Mf_inv_B0 = np.linalg.solve(Mf, P.T @ B0)
    D1 = np.linalg.solve(Mf, P.T @ B1)
    f = P.shape[1]
    A = np.block([[np.zeros((f, f)), np.eye(f)], [-Mf_inv_K, -Mf_inv_C]])
    B = np.vstack([D1, Mf_inv_B0 - Mf_inv_C @ D1])
    return SplitSystem(N=N, P=P, Mr_inv_B0=Mr_inv_B0, Mr_inv_B1=Mr_inv_B1, A=A, B=B, D1=D1,
                       Mf_inv_K=Mf_inv_K, Mf_inv_C=Mf_inv_C, Mf_inv_B0=Mf_inv_B0)


def foh_gains(lam: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-mode e^(lambda h), g0 and g1 of the first-order-hold recursion (series near 0)."""
    lam = np.asarray(lam, dtype=complex)
    x = lam * h
    small = np.abs(x) < 1e-4
    safe = np.where(small, 1.0, lam)
    e = np.exp(x)
    em1 = np.expm1(x)
    g0 = np.where(small, h * (1 + x / 2 + x**2 / 6), em1 / safe)
    g1 = np.where(small, h**2 * (0.5 + x / 6 + x**2 / 24), (em1 - x) / safe**2)
    return e, g0, g1


def backward_difference(u: np.ndarray, h: float) -> np.ndarray:
    """Slope of the first-order hold ending at each sample: (u[k] - u[k-1]) / h, 0 at k = 0."""
    du = np.zeros_like(u)
    du[1:] = np.diff(u, axis=0) / h
    return du


def solve(M, C, K, B0, B1, u: np.ndarray, h: float, *, split: SplitSystem | None = None):
    """Displacement, velocity, acceleration (each (n_samples, n_dof)) from rest.

    ``u`` is (n_samples, m), sampled at step ``h``; see the module docstring for the hold.
    """
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    sp = split if split is not None else split_system(M, C, K, B0, B1)
    n_t = u.shape[0]
    du = backward_difference(u, h)

    # Flexible part in complex modal coordinates.
    lam, V = np.linalg.eig(sp.A)
    Bm = np.linalg.solve(V, sp.B.astype(complex))
    um = u @ Bm.T  # (n_t, 2f) modal inputs
    e, g0, g1 = foh_gains(lam, h)
    b0 = g1 / h
    b1 = g0 - g1 / h
    zm = np.empty_like(um)
    zm[0] = 0.0
    for i in range(lam.size):
        if n_t > 1:
            zi = np.array([b1[i] * um[0, i]])
            zm[1:, i], _ = signal.lfilter([b0[i], b1[i]], [1.0, -e[i]], um[1:, i], zi=zi)
    s = (zm @ V.T).real
    f = sp.P.shape[1]
    y, w = s[:, :f], s[:, f:]
    yd = w + u @ sp.D1.T
    ydd = -y @ sp.Mf_inv_K.T - yd @ sp.Mf_inv_C.T + u @ sp.Mf_inv_B0.T + du @ sp.D1.T
    x = y @ sp.P.T
    v = yd @ sp.P.T
    a = ydd @ sp.P.T

    if sp.n_rigid:
        # rho'' = Mr^-1 (N^T B0 u + N^T B1 u'): exact double integral of a piecewise-linear force.
        acc_r = u @ sp.Mr_inv_B0.T  # (n_t, r) at samples, linear in between
        jump = u @ sp.Mr_inv_B1.T  # velocity part from the u' term
        dvel = np.zeros_like(acc_r)
        dvel[1:] = h * 0.5 * (acc_r[1:] + acc_r[:-1])
        vel_r = np.cumsum(dvel, axis=0) + jump
        dpos = np.zeros_like(acc_r)
        # position increment over [t_k, t_k+1]: h v_k + h^2 (2 a_k + a_k+1) / 6 (+ h * jump slope)
        dpos[1:] = h * (vel_r[:-1] - jump[:-1]) + h**2 * (2 * acc_r[:-1] + acc_r[1:]) / 6
        dpos[1:] += h * 0.5 * (jump[1:] + jump[:-1])
        pos_r = np.cumsum(dpos, axis=0)
        acc_full = acc_r + du @ sp.Mr_inv_B1.T
        x = x + pos_r @ sp.N.T
        v = v + vel_r @ sp.N.T
        a = a + acc_full @ sp.N.T
    return x, v, a


def solve_lsim(M, C, K, B0, B1, u: np.ndarray, h: float):
    """Reference solution with ``scipy.signal.lsim`` on the full first-order model (no split).

    Same hold (``interp=True`` is a first-order hold), same change of variable w = x' - M^-1 B1 u.
    """
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    D1 = Minv @ B1
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    B = np.vstack([D1, Minv @ (B0 - C @ D1)])
    Cout = np.eye(2 * n)
    D = np.zeros((2 * n, u.shape[1]))
    t = np.arange(u.shape[0]) * h
    _, _, s = signal.lsim((A, B, Cout, D), u, t, interp=True)
    s = s.reshape(len(t), 2 * n)
    x = s[:, :n]
    v = s[:, n:] + u @ D1.T
    a = (-x @ K.T - v @ C.T + u @ B0.T) @ Minv.T + backward_difference(u, h) @ D1.T
    return x, v, a
