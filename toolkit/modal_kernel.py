"""Compiled inner loop of the exact modal solver (``toolkit.lti``): one pass over the samples.

``fill_states`` writes, for every sample k of a block, the row W[k] = [Re z, Im z, u, u', rho,
rho', rho''] that ``ModalSolver`` multiplies by its output map; the state is carried from block to
block, so a long record never needs all its rows at once. The recursions are the ones ``lti`` documents:

- complex mode i, modal input p_i[k] = (B_m u[k])_i (computed beforehand, one matrix product),
  first-order hold (Franklin, Powell & Workman 4.3):
  z_i[k] = e_i z_i[k-1] + b0_i p_i[k] + b1_i p_i[k-1], z_i[0] = 0 (from rest);
- rigid-body coordinate, a = Mr^-1 N^T B0 u (linear between samples), j = Mr^-1 N^T B1 u:
  rho'[k] = rho'[k-1] + h (a[k-1] + a[k]) / 2 (+ j[k]), rho[k] = rho[k-1] + h rho'[k-1]
  + h^2 (2 a[k-1] + a[k]) / 6 + h (j[k-1] + j[k]) / 2, rho'' = a + Mr^-1 N^T B1 u'.

The loop is compiled by numba and cached on disk after the first use. Importing this module
loads numba (about 0.3 s), so ``lti`` imports it only when the compiled engine runs; it falls
back to ``scipy.signal.lfilter`` when numba is not installed. Both give the same numbers to rounding.
"""

from __future__ import annotations

import numba


def _compile(fn):
    """njit with an on-disk cache; without one if no cache folder is writable (read-only install)."""
    try:
        return numba.njit(cache=True, nogil=True)(fn)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available"
        return numba.njit(cache=False, nogil=True)(fn)


def _fill_states(R, u, e, b0, b1, rigid_b0, rigid_b1, h, first, z, p_prev, u_prev, rigid, W):
    """Fill W (n_samples, 2k + 2m + 3r) for one block of samples; see the module docstring.

    R = [Re p, Im p] (n_samples, 2k) are the block's modal inputs and u (n_samples, m) its inputs.
    The carry z, p_prev (k, complex), u_prev (m) and rigid (4, r) = [rho, rho' - j, a, j] holds the
    state at the previous block's last sample and is updated in place; ``first`` marks the block
    that starts at t = 0, from rest (z = 0, rho = rho' = 0).
    """
    n_t, m = u.shape
    k = e.size
    r = rigid.shape[1]
    col_u, col_du, col_rigid = 2 * k, 2 * k + m, 2 * k + 2 * m
    if n_t == 0:
        return
    # complex modes: a recursion per mode, the modes of one sample side by side
    t_begin = 0
    if first:
        for i in range(k):
            p_prev[i] = complex(R[0, i], R[0, k + i])
            W[0, i] = 0.0
            W[0, k + i] = 0.0
        t_begin = 1
    for t in range(t_begin, n_t):
        for i in range(k):
            p = complex(R[t, i], R[t, k + i])
            z[i] = e[i] * z[i] + b0[i] * p + b1[i] * p_prev[i]
            p_prev[i] = p
            W[t, i] = z[i].real
            W[t, k + i] = z[i].imag
    # inputs, their hold slopes and the rigid-body coordinates
    for t in range(n_t):
        start = first and t == 0
        for c in range(m):
            W[t, col_u + c] = u[t, c]
            W[t, col_du + c] = 0.0 if start else (u[t, c] - u_prev[c]) / h
        for q in range(r):
            a = 0.0
            j = 0.0
            a_jump = 0.0
            for c in range(m):
                a += rigid_b0[q, c] * u[t, c]
                j += rigid_b1[q, c] * u[t, c]
                if not start:
                    a_jump += rigid_b1[q, c] * (u[t, c] - u_prev[c]) / h
            if not start:
                rigid[0, q] += (
                    h * rigid[1, q] + h * h * (2.0 * rigid[2, q] + a) / 6.0 + h * 0.5 * (rigid[3, q] + j)
                )
                rigid[1, q] += h * 0.5 * (rigid[2, q] + a)
            rigid[2, q] = a
            rigid[3, q] = j
            W[t, col_rigid + q] = rigid[0, q]
            W[t, col_rigid + r + q] = rigid[1, q] + j
            W[t, col_rigid + 2 * r + q] = a + a_jump
        for c in range(m):
            u_prev[c] = u[t, c]


fill_states = _compile(_fill_states)


def _modal_block(u, u_prev, first, er, ei, dr, di, wr, wi, Z):
    """Shifted modal states of many systems side by side for one block of samples (``toolkit.lti_gram``).

    w[t] = e w[t-1] + D u[t-1] for K modes at once (the modes of all parameter sets of a batch), with
    D = diag(e b0 + b1) B_m as real and imaginary parts (m, K) each; w = z - diag(b0) B_m u turns the
    recursion z[t] = e z[t-1] + b0 p[t] + b1 p[t-1] into one with a single input term. The caller sets
    the carry wr, wi to w[0] before the first block (``first``: row 0 is the carry itself). Writes
    Z[t] = [Re w, Im w] (n_samples, 2K); the carry and ``u_prev`` (the previous block's last input) are
    updated in place.
    """
    n_t, m = u.shape
    K = er.size
    for t in range(n_t):
        if not (first and t == 0):
            for i in range(K):
                a = er[i] * wr[i] - ei[i] * wi[i]
                wi[i] = er[i] * wi[i] + ei[i] * wr[i]
                wr[i] = a
            for c in range(m):
                up = u[t - 1, c] if t > 0 else u_prev[c]
                for i in range(K):
                    wr[i] += dr[c, i] * up
                    wi[i] += di[c, i] * up
        for i in range(K):
            Z[t, i] = wr[i]
            Z[t, K + i] = wi[i]
    if n_t:
        for c in range(m):
            u_prev[c] = u[n_t - 1, c]


modal_block = _compile(_modal_block)
