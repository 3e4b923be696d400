"""Exact discrete-time response of M x'' + C x' + K x = B0 u(t) + B1 u'(t).

The inputs are sampled at step h and taken piecewise linear between samples (first-order hold,
so u' is the piecewise-constant slope, as a fixed-step derivative block reports it). For such
inputs the response at the samples is exact: each complex mode z' = lambda z + b u obeys
z[k+1] = e^(lambda h) z[k] + (g0 - g1/h) u[k] + (g1/h) u[k+1] with g0 = (e^(lambda h) - 1)/lambda,
g1 = (e^(lambda h) - 1 - lambda h)/lambda^2 (Franklin, Powell & Workman, Digital Control, 4.3),
run by a compiled loop over the samples (``toolkit.modal_kernel``, numba) or, without numba, by
one ``scipy.signal.lfilter`` per mode. Rigid-body modes (common null vectors of K and C, such as
the harvester's free pitch about the wheel axle) are split off M-orthogonally and integrated in
closed form, since they make the state matrix defective.
"""

from __future__ import annotations

import importlib.util
import os
from dataclasses import dataclass

import numpy as np
from scipy import signal

from harvib.base.errors import HarvibError

_RIGID_TOL = 1e-9
BLOCK_SAMPLES = 4096  # rows of states the compiled engine holds at once (1.2 MB for the paper model)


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
    m = B0.shape[1]
    if N.shape[1]:
        MN = M @ N
        P = np.linalg.svd(MN.T)[2][N.shape[1] :].T  # orthonormal basis of the null space of (M N)^T
        rigid = np.linalg.solve(N.T @ MN, N.T @ np.hstack([B0, B1]))
        Mr_inv_B0, Mr_inv_B1 = rigid[:, :m], rigid[:, m:]
    else:
        P = np.eye(M.shape[0])
        Mr_inv_B0 = np.zeros((0, m))
        Mr_inv_B1 = np.zeros((0, m))
    f = P.shape[1]
    Mf = P.T @ M @ P
    flex = np.linalg.solve(Mf, np.hstack([P.T @ K @ P, P.T @ C @ P, P.T @ B0, P.T @ B1]))  # one factorisation
    Mf_inv_K, Mf_inv_C = flex[:, :f], flex[:, f : 2 * f]
    Mf_inv_B0, D1 = flex[:, 2 * f : 2 * f + m], flex[:, 2 * f + m :]
    A = np.zeros((2 * f, 2 * f))
    A[:f, f:] = np.eye(f)
    A[f:, :f], A[f:, f:] = -Mf_inv_K, -Mf_inv_C
    B = np.vstack([D1, Mf_inv_B0 - Mf_inv_C @ D1])
    return SplitSystem(
        N=N,
        P=P,
        Mr_inv_B0=Mr_inv_B0,
        Mr_inv_B1=Mr_inv_B1,
        A=A,
        B=B,
        D1=D1,
        Mf_inv_K=Mf_inv_K,
        Mf_inv_C=Mf_inv_C,
        Mf_inv_B0=Mf_inv_B0,
    )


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


class ModalSolver:
    """A system prepared once (split, eigen-decomposition, FOH gains, output maps) for step ``h``.

    ``run(u)`` returns displacement, velocity and acceleration at the samples, each
    (n_samples, n_dof), from rest. Only one mode of each complex-conjugate pair is filtered.
    The states of every sample form one row of W, and the outputs are the product O @ W^T.
    """

    def __init__(self, M, C, K, B0, B1, h: float, *, split: SplitSystem | None = None, eig=None):
        sp = split_system(M, C, K, B0, B1) if split is None else split
        self.split, self.h = sp, float(h)
        lam, V = np.linalg.eig(sp.A) if eig is None else eig  # eig: (lam, V) of sp.A computed already
        keep = lam.imag >= -1e-12 * np.maximum(np.abs(lam), 1.0)
        # drop the lower member of each conjugate pair; a real pole keeps weight 1
        pair = np.abs(lam.imag) > 1e-12 * np.maximum(np.abs(lam), 1.0)
        Bm = np.linalg.solve(V, sp.B.astype(complex))
        self.lam = lam[keep]
        weight = np.where(pair[keep], 2.0, 1.0)
        self.Bm = Bm[keep]
        e, g0, g1 = foh_gains(self.lam, h)
        self.e, self.b0, self.b1 = e, g1 / h, g0 - g1 / h
        f = sp.P.shape[1]
        Vy, Vw = V[:f, keep] * weight, V[f:, keep] * weight
        n, m, r = M.shape[0], sp.B.shape[1], sp.n_rigid
        # One output map for a row W = [Re z, Im z, u, u', rho, rho', rho''] (Re(O z) = [Re O, -Im O] [Re z; Im z]).
        Ox, Ov = sp.P @ Vy, sp.P @ Vw
        Oa = sp.P @ (-sp.Mf_inv_K @ Vy - sp.Mf_inv_C @ Vw)
        Dv = sp.P @ sp.D1
        Da = sp.P @ (sp.Mf_inv_B0 - sp.Mf_inv_C @ sp.D1)
        kk = self.lam.size
        c_u, c_r = 2 * kk, 2 * kk + 2 * m
        self.O = np.zeros((3 * n, c_r + 3 * r))
        for row, (Oz, D_u, D_du) in enumerate(((Ox, None, None), (Ov, Dv, None), (Oa, Da, Dv))):
            rows = slice(row * n, (row + 1) * n)
            self.O[rows, :kk], self.O[rows, kk:c_u] = Oz.real, -Oz.imag
            if D_u is not None:
                self.O[rows, c_u : c_u + m] = D_u
            if D_du is not None:
                self.O[rows, c_u + m : c_r] = D_du
            self.O[rows, c_r + row * r : c_r + (row + 1) * r] = sp.N
        self.modal_input_map = np.hstack([self.Bm.real.T, self.Bm.imag.T])  # (m, 2k)
        # C-ordered copies for the compiled loop (one compiled signature for every system)
        self._rigid_b0 = np.ascontiguousarray(sp.Mr_inv_B0)
        self._rigid_b1 = np.ascontiguousarray(sp.Mr_inv_B1)
        self.n, self.m, self.r = n, m, r

    def run(self, u: np.ndarray, engine: str | None = None):
        """Displacement, velocity, acceleration at the samples of ``u`` (n_samples, m), from rest.

        ``engine``: "compiled" (numba loop, ``toolkit.modal_kernel``), "scipy" (one ``lfilter`` per
        mode) or None for the default (``default_engine()``). Both fill the same state rows.
        """
        u = self._check_input(u)
        if _resolve_engine(engine) == "compiled":
            return self._run_compiled(u)
        return self._split_outputs(self.O @ self._states_scipy(u))

    def _check_input(self, u) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        if u.ndim == 1:
            u = u[:, None]
        if u.ndim != 2 or u.shape[1] != self.m:
            raise ValueError(f"input u has shape {u.shape}: expected (n_samples, {self.m})")
        return np.ascontiguousarray(u)

    def _split_outputs(self, out):
        """x, v, a as (n_samples, n) views of ``out`` (3 n, n_samples): pandas wraps them uncopied."""
        n = self.n
        return out[:n].T, out[n : 2 * n].T, out[2 * n :].T

    def _state_blocks(self, u, block: int = BLOCK_SAMPLES):
        """(first sample, W rows) of consecutive blocks of samples, filled by the compiled loop (one buffer reused)."""
        from toolkit.modal_kernel import fill_states  # loads numba on first use

        k, m, r = self.lam.size, self.m, self.r
        n_t = u.shape[0]
        W = np.empty((min(block, n_t), 2 * k + 2 * m + 3 * r))
        z, p_prev = np.zeros(k, dtype=complex), np.zeros(k, dtype=complex)
        u_prev, rigid = np.zeros(m), np.zeros((4, r))
        for start in range(0, n_t, block):
            ub = u[start : start + block]
            Wb = W[: ub.shape[0]]
            fill_states(
                ub @ self.modal_input_map,
                ub,
                self.e,
                self.b0,
                self.b1,
                self._rigid_b0,
                self._rigid_b1,
                self.h,
                start == 0,
                z,
                p_prev,
                u_prev,
                rigid,
                Wb,
            )
            yield start, Wb

    def _run_compiled(self, u, block: int = BLOCK_SAMPLES):
        """Blocks of samples: states by the compiled loop, then outputs by one matrix product each."""
        out = np.empty((3 * self.n, u.shape[0]))
        for start, Wb in self._state_blocks(u, block):
            np.matmul(self.O, Wb.T, out=out[:, start : start + Wb.shape[0]])
        return self._split_outputs(out)

    def rms(self, u: np.ndarray, engine: str | None = None) -> np.ndarray:
        """RMS over the samples of displacement, velocity and acceleration, (3, n_dof), without the outputs.

        With the states of sample t a row W_t and an output o = O_j W_t, mean(o^2) = O_j G O_j^T / n for the
        Gram matrix G = W^T W (d x d, d = 2k + 2m + 3r, 39 for the paper model): one product of the states
        with themselves instead of the 3 n_dof rows of outputs (108 for the paper model).
        """
        u = self._check_input(u)
        if _resolve_engine(engine) == "compiled":
            d = self.O.shape[1]
            G = np.zeros((d, d))
            for _, Wb in self._state_blocks(u):
                G += Wb.T @ Wb
        else:
            Wt = self._states_scipy(u)
            G = Wt @ Wt.T
        ms = np.einsum("ij,jk,ik->i", self.O, G, self.O) / max(u.shape[0], 1)
        return np.sqrt(np.maximum(ms, 0.0)).reshape(3, self.n)

    def _states_scipy(self, u):
        """The transpose of the compiled engine's W, with one ``lfilter`` per mode."""
        h, m, r, k = self.h, self.m, self.r, self.lam.size
        Wt = np.empty((2 * k + 2 * m + 3 * r, u.shape[0]))
        if not u.shape[0]:
            return Wt
        R = self.modal_input_map.T @ u.T  # modal inputs, one row each for Re p and Im p
        for i in range(k):
            p = R[i] + 1j * R[k + i]
            zi = np.array([-self.b0[i] * p[0]])  # makes z[0] = 0 (rest)
            z, _ = signal.lfilter([self.b0[i], self.b1[i]], [1.0, -self.e[i]], p, zi=zi)
            Wt[i], Wt[k + i] = z.real, z.imag
        U = Wt[2 * k : 2 * k + m]
        U[:] = u.T
        dU = Wt[2 * k + m : 2 * k + 2 * m]
        dU[:, 0] = 0.0
        np.subtract(U[:, 1:], U[:, :-1], out=dU[:, 1:])
        dU[:, 1:] /= h
        if r:
            self._rigid(U, Wt[2 * k + 2 * m :])
        return Wt

    def _rigid(self, U, out):
        """rho'' = Mr^-1 (N^T B0 u + N^T B1 u'): exact double integral of a piecewise-linear force.

        Fills ``out`` = [rho; rho'; rho''] (3 r rows)."""
        sp, h, r = self.split, self.h, self.r
        pos, vel, acc = out[:r], out[r : 2 * r], out[2 * r :]
        acc[:] = sp.Mr_inv_B0 @ U  # linear between samples
        jump = sp.Mr_inv_B1 @ U  # velocity from the u' term (zero for the paper's road)
        vel[:, 0] = 0.0
        np.cumsum(h * 0.5 * (acc[:, 1:] + acc[:, :-1]), axis=1, out=vel[:, 1:])
        pos[:, 0] = 0.0
        dpos = (
            h * vel[:, :-1]
            + h**2 * (2 * acc[:, :-1] + acc[:, 1:]) / 6
            + h * 0.5 * (jump[:, 1:] + jump[:, :-1])
        )
        np.cumsum(dpos, axis=1, out=pos[:, 1:])
        vel += jump
        acc[:, 1:] += sp.Mr_inv_B1 @ np.diff(U, axis=1) / h


ENGINES = ("compiled", "scipy")


def default_engine() -> str:
    """The engine ``ModalSolver.run`` uses: $HARVIB_SOLVER_ENGINE if set, else compiled when numba is
    installed, else scipy."""
    choice = os.environ.get("HARVIB_SOLVER_ENGINE", "").strip().lower()
    if choice:
        if choice not in ENGINES:
            raise HarvibError(
                f"environment variable HARVIB_SOLVER_ENGINE={choice!r}: expected one of {', '.join(ENGINES)}"
            )
        return choice
    return "compiled" if numba_installed() else "scipy"


def numba_installed() -> bool:
    """True when the compiled engine can run; numba itself is imported only when it does."""
    return importlib.util.find_spec("numba") is not None


def _resolve_engine(engine: str | None) -> str:
    engine = engine or default_engine()
    if engine not in ENGINES:
        raise ValueError(f"engine {engine!r}: expected one of {', '.join(ENGINES)}")
    if engine == "compiled" and not numba_installed():
        raise ValueError("engine 'compiled' needs numba, which is not installed (use engine='scipy')")
    return engine


def solve(M, C, K, B0, B1, u: np.ndarray, h: float, engine: str | None = None):
    """Displacement, velocity, acceleration (each (n_samples, n_dof)) from rest.

    ``u`` is (n_samples, m), sampled at step ``h``; see the module docstring for the hold.
    """
    return ModalSolver(M, C, K, B0, B1, h).run(u, engine)


def solvers_batch(systems, h: float) -> list[ModalSolver]:
    """A :class:`ModalSolver` for each ``(M, C, K, B0, B1)`` of ``systems``, the eigen-decompositions of all
    state matrices of one size done as one stacked ``numpy.linalg.eig`` call (the same LAPACK routine per
    matrix as one at a time, so the same numbers)."""
    splits = [split_system(*sys_) for sys_ in systems]
    out: list[ModalSolver | None] = [None] * len(splits)
    by_size: dict[int, list[int]] = {}
    for i, sp in enumerate(splits):
        by_size.setdefault(sp.A.shape[0], []).append(i)
    for idx in by_size.values():
        lam, V = np.linalg.eig(np.stack([splits[i].A for i in idx]))
        for j, i in enumerate(idx):
            M, C, K, B0, B1 = systems[i]
            out[i] = ModalSolver(M, C, K, B0, B1, h, split=splits[i], eig=(lam[j], V[j]))
    return out


def _batch_threads(threads: int | None) -> int:
    """The threads of a batch: ``threads``, else the usable cores (at most 4)."""
    if threads is not None:
        return threads
    try:
        return min(4, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return min(4, os.cpu_count() or 1)


def _map_sets(one, solvers: list, threads: int | None) -> list:
    """``one(solver)`` for each solver, in order, in threads of one BLAS thread each: the compiled loop releases
    the GIL (``nogil``) and so do the matrix products, so sets run side by side (BLAS's own threads against
    these, on a loaded machine, made a set 15x slower)."""
    from concurrent.futures import ThreadPoolExecutor

    from threadpoolctl import threadpool_limits

    threads = _batch_threads(threads)
    with threadpool_limits(limits=1, user_api="blas"):
        if threads <= 1 or len(solvers) < 2:
            return [one(s) for s in solvers]
        with ThreadPoolExecutor(max_workers=threads, thread_name_prefix="harvib-batch") as pool:
            return list(pool.map(one, solvers))


def solve_batch(
    systems, u: np.ndarray, h: float, engine: str | None = None, *, threads: int | None = None, reduce=None
) -> list:
    """:func:`solve` for each ``(M, C, K, B0, B1)`` of ``systems`` on the same input ``u``, in order.

    The eigen-decompositions are stacked (:func:`solvers_batch`) and the runs go to ``threads`` threads
    (:func:`_map_sets`). ``reduce(x, v, a)``, if given, is applied in the thread to each result and its
    value returned instead; the outputs of a set are (n_samples, n_dof) arrays each, so a batch of full
    outputs costs memory linearly. For RMS values, :func:`rms_batch` never forms the outputs.
    """
    u = np.ascontiguousarray(np.asarray(u, dtype=float))
    solvers = solvers_batch(list(systems), h)
    engine = _resolve_engine(engine)

    def one(solver: ModalSolver):
        x, v, a = solver.run(u, engine)
        return (x, v, a) if reduce is None else reduce(x, v, a)

    return _map_sets(one, solvers, threads)


def rms_batch(
    systems, u: np.ndarray, h: float, engine: str | None = None, *, threads: int | None = None
) -> np.ndarray:
    """RMS of displacement, velocity and acceleration of each DOF for each system, (n_sets, 3, n_dof): what
    ``np.sqrt(np.mean(out**2, axis=0))`` of :func:`solve`'s outputs gives, from each set's Gram matrix of
    states, eigen-decompositions stacked (:func:`solvers_batch`).

    With the compiled engine the Gram matrices come from a few sums per set (``toolkit.lti_gram``: the Stein
    identity of the modal recursion, all sets' modes in one pass over the samples, sets of one shape together,
    ``threads`` groups side by side); with the scipy engine, and for a set with a mode too close to |e| = 1 for
    that identity, each set's states are formed (:meth:`ModalSolver.rms`, :func:`_rms_batch_per_set`)."""
    from toolkit import lti_gram

    u = np.ascontiguousarray(np.asarray(u, dtype=float))
    if u.ndim == 1:
        u = u[:, None]
    solvers = solvers_batch(list(systems), h)
    engine = _resolve_engine(engine)
    if not solvers:
        return np.zeros((0, 3, 0))
    for s in solvers:
        s._check_input(u)
    out = np.empty((len(solvers), 3, solvers[0].n))
    direct = [engine != "compiled" or u.shape[0] < 2 or not lti_gram.stein_ready(s) for s in solvers]
    if any(direct):
        idx = [i for i, d in enumerate(direct) if d]
        out[idx] = _rms_of_solvers([solvers[i] for i in idx], u, engine, threads)
    groups: dict[tuple, list[int]] = {}
    for i, s in enumerate(solvers):
        if not direct[i]:
            groups.setdefault((s.lam.size, s.m, s.r), []).append(i)
    n_threads = _batch_threads(threads)
    parts = []  # the sets of one shape, in at most one chunk per thread (at least 8 sets a chunk)
    for idx in groups.values():
        n_chunks = max(1, min(n_threads, len(idx) // 8))
        parts += [c.tolist() for c in np.array_split(np.array(idx), n_chunks)]
    grams = _map_sets(lambda ix: lti_gram.gram_batch([solvers[i] for i in ix], u), parts, threads)
    for ix, G in zip(parts, grams, strict=True):
        out_map = np.stack([solvers[i].O for i in ix])
        ms = np.einsum("sij,sjk,sik->si", out_map, G, out_map) / u.shape[0]
        out[ix] = np.sqrt(np.maximum(ms, 0.0)).reshape(len(ix), 3, -1)
    return out


def _rms_of_solvers(solvers, u, engine, threads) -> np.ndarray:
    out = _map_sets(lambda s: s.rms(u, engine), solvers, threads)
    return np.array(out) if out else np.zeros((0, 3, 0))


def _rms_batch_per_set(
    systems, u: np.ndarray, h: float, engine: str | None = None, *, threads: int | None = None
) -> np.ndarray:
    """The earlier :func:`rms_batch`: each set's states formed and multiplied by themselves (d x d Gram per
    set), sets in threads. Kept for the benchmark (old path beside the new) and as the cross-check in tests."""
    u = np.ascontiguousarray(np.asarray(u, dtype=float))
    return _rms_of_solvers(solvers_batch(list(systems), h), u, _resolve_engine(engine), threads)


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
