"""The Gram matrix of a batch of modal solvers' states from a few sums per set (``lti.rms_batch``).

``ModalSolver.rms`` needs G = sum_t W_t W_t^T over the rows W_t = [Re z, Im z, u, u', rho, rho', rho'']
(d = 39 columns for the paper model), a product of N x d per set. Here the modal block of G comes from the
Stein (discrete Lyapunov) identity of the recursion z[t] = E z[t-1] + D0 u[t] + D1 u[t-1], z[0] = 0
(``toolkit.modal_kernel``; Franklin, Powell & Workman 4.3), summed over t = 1..N-1:

    S - E S E^H = -E z_N z_N^H E^H + E X + X^H E^H + Q,   S = sum_t z z^H,   z_N = z[N-1],
    X = C1 D0^H + C0 D1^H,   C0 = sum_{t<N-1} z[t] u[t]^T,   C1 = sum_{t<N-1} z[t] u[t+1]^T,

with Q made of input sums alone (and the same with ^T for sum z z^T), solved element by element:
S_ij (1 - e_i conj(e_j)) = RHS_ij. The inputs u, their hold slopes u' and the rigid-body columns are
linear in four signals of the input alone, F = [u, u', V, X2] (V, X2 its first and second integrals under
the hold, ``ModalSolver._rigid``), whose Gram is computed once; the cross sums of z with V and X2 follow
from the same recursion (T (1 - e_i) = ...). What is left per set is sum_t z [u, u_next]^T: one recursion
of all sets' modes side by side and one product of their states with 2 m input columns, instead of a
d x d Gram per set.
"""

from __future__ import annotations

import numpy as np

BLOCK_ROWS = 512  # samples of all sets' modal states held at once (512 x 2400 x 8 B = 10 MB for 100 sets)
STEIN_MIN_GAP = 1e-7  # |1 - e_i conj(e_j)| below this (an undamped or very slow mode): the direct Gram


def input_signals(u: np.ndarray, h: float) -> np.ndarray:
    """F = [u, u', V, X2] (n_samples, 4 m): the hold slope, and the exact first and second integrals of the
    piecewise-linear input from rest (V[t] = V[t-1] + h (u[t-1] + u[t]) / 2, X2[t] = X2[t-1] + h V[t-1]
    + h^2 (2 u[t-1] + u[t]) / 6), the signals every non-modal column of W is a combination of."""
    n, m = u.shape
    F = np.zeros((n, 4 * m))
    F[:, :m] = u
    if n > 1:
        F[1:, m : 2 * m] = np.diff(u, axis=0) / h
        np.cumsum(h * 0.5 * (u[1:] + u[:-1]), axis=0, out=F[1:, 2 * m : 3 * m])
        V = F[:, 2 * m : 3 * m]
        np.cumsum(h * V[:-1] + h * h * (2 * u[:-1] + u[1:]) / 6, axis=0, out=F[1:, 3 * m :])
    return F


def column_map(rb0: np.ndarray, rb1: np.ndarray) -> np.ndarray:
    """L (4 m, 2 m + 3 r) with W[:, 2k:] = F L: u, u', then rho = X2 rb0^T + V rb1^T, rho' = V rb0^T +
    u rb1^T, rho'' = u rb0^T + u' rb1^T (the rigid recursions of ``modal_kernel``)."""
    r, m = rb0.shape
    L = np.zeros((4 * m, 2 * m + 3 * r))
    eye = np.eye(m)
    L[:m, :m] = eye
    L[m : 2 * m, m : 2 * m] = eye
    c = 2 * m
    L[3 * m :, c : c + r], L[2 * m : 3 * m, c : c + r] = rb0.T, rb1.T
    L[2 * m : 3 * m, c + r : c + 2 * r], L[:m, c + r : c + 2 * r] = rb0.T, rb1.T
    L[:m, c + 2 * r :], L[m : 2 * m, c + 2 * r :] = rb0.T, rb1.T
    return L


def stein_ready(solver) -> bool:
    """True when every mode of ``solver`` is far enough from |e| = 1 for the element-wise Stein solve."""
    e = solver.e
    if not e.size:
        return True
    gaps = (1 - e[:, None] * np.conj(e)[None, :], 1 - e[:, None] * e[None, :], 1 - e)
    return bool(min(np.min(np.abs(g)) for g in gaps) >= STEIN_MIN_GAP)


def gram_batch(solvers, u: np.ndarray) -> np.ndarray:
    """G (n_sets, d, d) of each solver's state rows over ``u`` (n_samples, m), d = 2k + 2m + 3r; all solvers
    of one shape (k, m, r) and one step h. Equal to ``W^T W`` of ``ModalSolver._state_blocks`` to rounding."""
    from toolkit.modal_kernel import modal_block  # loads numba on first use

    n_sets, h = len(solvers), solvers[0].h
    k, m = solvers[0].lam.size, solvers[0].m
    n = u.shape[0]
    e = np.stack([s.e for s in solvers])  # (S, k)
    Bm = np.stack([s.Bm for s in solvers])  # (S, k, m)
    D0 = np.stack([s.b0 for s in solvers])[:, :, None] * Bm
    D1 = np.stack([s.b1 for s in solvers])[:, :, None] * Bm
    L = np.stack([column_map(s._rigid_b0, s._rigid_b1) for s in solvers])  # (S, 4m, 2m + 3r)
    F = input_signals(u, h)
    G_FF = F.T @ F

    # sum_t z [u, u_next]^T of all sets' modes, the one pass over the samples, through w = z - D0 u
    # (w[t] = E w[t-1] + (E D0 + D1) u[t-1]: one input term per step, ``modal_kernel.modal_block``)
    K = n_sets * k
    flat = lambda a: np.ascontiguousarray(a.transpose(2, 0, 1).reshape(m, K))  # noqa: E731  (S, k, m) -> (m, K)
    Dw = e[:, :, None] * D0 + D1
    dr, di = flat(Dw.real), flat(Dw.imag)
    er, ei = np.ascontiguousarray(e.real.ravel()), np.ascontiguousarray(e.imag.ravel())
    UU = np.zeros((n, 2 * m))
    UU[:, :m] = u
    UU[:-1, m:] = u[1:]
    acc = np.zeros((2 * m, 2 * K))  # [u, u_next]^T Z, the transpose of the cross sums (the faster product)
    w0 = -(D0 @ u[0]).ravel()
    wr, wi, u_prev = np.ascontiguousarray(w0.real), np.ascontiguousarray(w0.imag), np.zeros(m)
    Z = np.empty((min(BLOCK_ROWS, n), 2 * K))
    for start in range(0, n, BLOCK_ROWS):
        ub = u[start : start + BLOCK_ROWS]
        Zb = Z[: ub.shape[0]]
        modal_block(ub, u_prev, start == 0, er, ei, dr, di, wr, wi, Zb)
        acc += UU[start : start + ub.shape[0]].T @ Zb
    Cw = (acc[:, :K] + 1j * acc[:, K:]).T.reshape(n_sets, k, 2 * m)
    z_N = (wr + 1j * wi).reshape(n_sets, k) + D0 @ u[-1]
    C_full = Cw[:, :, :m] + D0 @ (u.T @ u)
    C1 = Cw[:, :, m:] + D0 @ (u[:-1].T @ u[1:])
    C0 = C_full - z_N[:, :, None] * u[-1][None, None, :]

    # sums of the input alone over t = 1..N-1
    U11, U10, U00 = u[1:].T @ u[1:], u[1:].T @ u[:-1], u[:-1].T @ u[:-1]
    V, X2 = F[:, 2 * m : 3 * m], F[:, 3 * m :]
    A1, A0 = u[1:].T @ V[1:], u[:-1].T @ V[1:]
    B1, B0 = u[1:].T @ X2[1:], u[:-1].T @ X2[1:]
    E = e[:, :, None]  # E acting from the left, element-wise

    def stein(conj: bool) -> np.ndarray:
        """S = sum_t z z^H (conj) or z z^T, from S - E S E^(H or T) = RHS."""
        tr = (lambda a: np.conj(a).transpose(0, 2, 1)) if conj else (lambda a: a.transpose(0, 2, 1))
        X = C1 @ tr(D0) + C0 @ tr(D1)
        Q = D0 @ U11 @ tr(D0) + D0 @ U10 @ tr(D1) + D1 @ U10.T @ tr(D0) + D1 @ U00 @ tr(D1)
        zz = z_N[:, :, None] * (np.conj(z_N) if conj else z_N)[:, None, :]
        er_ = (np.conj(e) if conj else e)[:, None, :]
        rhs = -E * zz * er_ + E * X + tr(X) * er_ + Q
        return rhs / (1 - E * er_)

    SH, ST = stein(True), stein(False)
    P_du = (C_full - (E * C0 + D0 @ U10 + D1 @ U00)) / h
    VN, X2N = V[-1], X2[-1]
    T = (-E * z_N[:, :, None] * VN + E * (h / 2) * (C0 + C1) + D0 @ A1 + D1 @ A0) / (1 - E)
    T2_rhs = (
        -E * z_N[:, :, None] * X2N
        + E * (h * (T - z_N[:, :, None] * VN) + h * h / 6 * (2 * C0 + C1))
        + D0 @ B1
        + D1 @ B0
    )
    T2 = T2_rhs / (1 - E)
    P = np.concatenate([C_full, P_du, T, T2], axis=2)  # sum_t z F^T, (S, k, 4m)

    d = 2 * k + L.shape[2]
    G = np.empty((n_sets, d, d))
    G[:, :k, :k] = 0.5 * (SH + ST).real
    G[:, k : 2 * k, k : 2 * k] = 0.5 * (SH - ST).real
    G_ab = 0.5 * (ST - SH).imag
    G[:, :k, k : 2 * k] = G_ab
    G[:, k : 2 * k, :k] = G_ab.transpose(0, 2, 1)
    G_zF = np.concatenate([P.real, P.imag], axis=1) @ L  # (S, 2k, 2m + 3r)
    G[:, : 2 * k, 2 * k :] = G_zF
    G[:, 2 * k :, : 2 * k] = G_zF.transpose(0, 2, 1)
    G[:, 2 * k :, 2 * k :] = L.transpose(0, 2, 1) @ G_FF @ L
    return G
