"""Compiled inner loop of the exact modal solver (``toolkit.lti``): one pass over the samples.

``fill_states`` writes, for every sample k, the row W[k] = [Re z, Im z, u, u', rho, rho', rho'']
that ``ModalSolver`` multiplies by its output map. The recursions are the ones ``lti`` documents:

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
import numpy as np


def _compile(fn):
    """njit with an on-disk cache; without one if no cache folder is writable (read-only install)."""
    try:
        return numba.njit(cache=True, nogil=True)(fn)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available"
        return numba.njit(cache=False, nogil=True)(fn)


def _fill_states(R, u, e, b0, b1, rigid_b0, rigid_b1, h, W):
    """Fill W (n_samples, 2k + 2m + 3r) from the modal inputs R = [Re p, Im p] (n_samples, 2k) and
    u (n_samples, m); see the module docstring."""
    n_t, m = u.shape
    k = e.size
    r = rigid_b0.shape[0]
    col_u, col_du, col_rigid = 2 * k, 2 * k + m, 2 * k + 2 * m
    if n_t == 0:
        return
    # complex modes: a recursion per mode, the modes of one sample side by side
    z = np.zeros(k, dtype=np.complex128)
    W[0, :2 * k] = 0.0
    for t in range(1, n_t):
        for i in range(k):
            z[i] = e[i] * z[i] + b0[i] * complex(R[t, i], R[t, k + i]) + b1[i] * complex(R[t - 1, i], R[t - 1, k + i])
            W[t, i] = z[i].real
            W[t, k + i] = z[i].imag
    # inputs, their hold slopes and the rigid-body coordinates
    pos = np.zeros(r)
    vel = np.zeros(r)  # rho' without the jump term j
    a_prev = np.zeros(r)
    j_prev = np.zeros(r)
    for t in range(n_t):
        for c in range(m):
            W[t, col_u + c] = u[t, c]
            W[t, col_du + c] = (u[t, c] - u[t - 1, c]) / h if t > 0 else 0.0
        for q in range(r):
            a = 0.0
            j = 0.0
            a_jump = 0.0
            for c in range(m):
                a += rigid_b0[q, c] * u[t, c]
                j += rigid_b1[q, c] * u[t, c]
                if t > 0:
                    a_jump += rigid_b1[q, c] * (u[t, c] - u[t - 1, c]) / h
            if t > 0:
                pos[q] += h * vel[q] + h * h * (2.0 * a_prev[q] + a) / 6.0 + h * 0.5 * (j_prev[q] + j)
                vel[q] += h * 0.5 * (a_prev[q] + a)
            a_prev[q] = a
            j_prev[q] = j
            W[t, col_rigid + q] = pos[q]
            W[t, col_rigid + r + q] = vel[q] + j
            W[t, col_rigid + 2 * r + q] = a + a_jump


fill_states = _compile(_fill_states)
