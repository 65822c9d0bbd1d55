"""LMI conditions of Theorems 1 and 2 of Liu et al. 2024 (eq. (24)-(26)), spec section 5.

For given beta > 0 and mu > 0, find P = P^T > 0, tau1, tau2, rho > 0 with

    Psi(c0) = [ Ae'P + P Ae + 2 beta P + tau1 a1^2 C1'C1 + tau2 a2^2 C2'C2, P Ge, P Fe, P Be ;
                *, -tau1 I_l, 0, 0 ;  *, *, -tau2 I_l, 0 ;  *, *, *, -rho I ]  < 0

at c0 = c_min and c0 = c_max (Theorem 2; Psi is affine in c0). Closed-loop coordinates
x_e = [x; x'; e; e'] (2(n+m-1),), d = [phi; phi'; xi_i; xi_i'] (2l+2,). Ultimate bound
delta = sqrt(rho dmax^2 / (2 beta lambda_min(P))) (spec A6: square root, |phi| included).

Numerics (spec section 5): the congruence x_e = T xbar, xbar = [x; sqrt(mu)(x' - A x); e;
sqrt(mu)(e' - At e)], and the margin form (maximise s subject to trace(Pbar) = N, Pbar >= s I,
Psi(c)/kappa(c) <= -s I, kappa(c) = max |entry of T^-1 Ae(c) T|). Strictly feasible iff s* > 0; each
feasible answer is confirmed by the eigenvalues of Psi at the returned point. Solver: Clarabel via
cvxpy.

CLI: ``dobsim synth liu2024`` (studies/liu2024/synth.py).
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np

from dobsim.controllers.liu2024 import derive
from dobsim.plants.continuum_arm import A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE

ALPHA_PAPER = 2.0 * math.sqrt(3.0)       # tight bound for psi = sum(x_i + sin x_i) (spec A4)
C0_PAPER = (0.0, 4.25)                   # spec A3
DMAX2_EXAMPLE = 1.7 ** 2 + 1.65 ** 2 + 0.01 ** 2 + 0.008 ** 2   # |phi|, |phi'|, |xi2|, |xi2'| bounds
MU_GRID = np.logspace(-6, 0, 25)


@dataclass
class ClosedLoop:
    """x_e' = Ae x_e + Ge psi + Fe psi' + Be d, with C1 x_e = x, C2 x_e = x' (spec section 5)."""
    Ae: np.ndarray
    Ge: np.ndarray
    Fe: np.ndarray
    Be: np.ndarray
    C1: np.ndarray
    C2: np.ndarray


def closed_loop(A, B, D, L, i, c0, mu):
    """Block matrices A21..B44 of spec section 5 at one c0 (no assumption checks beyond shapes)."""
    d = derive(A, B, D, L, i, check=False)
    A = np.asarray(A, float)
    B, D, L = np.asarray(B, float).reshape(d.n, d.l), np.asarray(D, float).reshape(d.n, d.l), np.asarray(L, float)
    n, l, r = d.n, d.l, d.m - 1
    k, P, Et, Ei, At, M = d.k, d.LDp, d.Et, d.Ei, d.At, d.M
    Pn = np.eye(n) - d.Lp @ L
    At2 = d.It @ L @ A @ Pn
    At3 = d.It @ M @ Ei
    Bt, Dt = d.It @ L @ B, d.It @ L @ D
    a = c0 + k
    Bc, Btc = B + c0 * D, Bt + c0 * Dt
    LAPn = L @ A @ Pn
    A21 = (a * A - Bc @ P @ LAPn) / mu
    A22 = (-a * np.eye(n) + mu * A) / mu
    A23 = Bc @ P @ M @ Et / mu
    A24 = -Bc @ P @ Et / mu
    A41 = (-a * At2 + Btc @ P @ LAPn) / mu
    A42 = -At2
    A43 = (a * At - Btc @ P @ M @ Et) / mu
    A44 = (-a * np.eye(r) + mu * At + Btc @ P @ Et) / mu
    G21, F21 = (k * D - B) / mu, D
    G41, F41 = (Bt - k * Dt) / mu, -Dt
    B2 = np.hstack([G21, D, Bc @ P @ M @ Ei / mu, -Bc @ P @ Ei / mu])
    B4 = np.hstack([G41, -Dt, (a * At3 - Btc @ P @ M @ Ei) / mu, (mu * At3 + Btc @ P @ Ei) / mu])
    Zn, Znr, Zrn, Zr = np.zeros((n, n)), np.zeros((n, r)), np.zeros((r, n)), np.zeros((r, r))
    Ae = np.block([[Zn, np.eye(n), Znr, Znr], [A21, A22, A23, A24],
                   [Zrn, Zrn, Zr, np.eye(r)], [A41, A42, A43, A44]])
    Ge = np.vstack([np.zeros((n, l)), G21, np.zeros((r, l)), G41])
    Fe = np.vstack([np.zeros((n, l)), F21, np.zeros((r, l)), F41])
    Be = np.vstack([np.zeros((n, B2.shape[1])), B2, np.zeros((r, B2.shape[1])), B4])
    C1 = np.hstack([np.eye(n), Zn, Znr, Znr])
    C2 = np.hstack([Zn, np.eye(n), Znr, Znr])
    return ClosedLoop(Ae, Ge, Fe, Be, C1, C2)


def congruence(A, At, mu):
    """T with x_e = T xbar (spec section 5, numerics 1)."""
    n, r = A.shape[0], At.shape[0]
    sq = 1.0 / math.sqrt(mu)
    T = np.zeros((2 * (n + r), 2 * (n + r)))
    T[:n, :n] = np.eye(n)
    T[n:2 * n, :n], T[n:2 * n, n:2 * n] = A, sq * np.eye(n)
    T[2 * n:2 * n + r, 2 * n:2 * n + r] = np.eye(r)
    T[2 * n + r:, 2 * n:2 * n + r], T[2 * n + r:, 2 * n + r:] = At, sq * np.eye(r)
    return T


def scaled_loop(A, B, D, L, i, c0, mu):
    """The closed loop in xbar coordinates, and kappa = max |entry of T^-1 Ae T|."""
    cl = closed_loop(A, B, D, L, i, c0, mu)
    d = derive(A, B, D, L, i, check=False)
    T = congruence(np.asarray(A, float), d.At, mu)
    Ti = np.linalg.inv(T)
    bar = ClosedLoop(Ti @ cl.Ae @ T, Ti @ cl.Ge, Ti @ cl.Fe, Ti @ cl.Be, cl.C1 @ T, cl.C2 @ T)
    return bar, T, float(np.max(np.abs(bar.Ae)))


def psi_matrix(cl, P, tau1, tau2, rho, alpha1, alpha2, beta):
    """Psi of eq. (24) as a numpy array (any coordinates)."""
    l, q = cl.Ge.shape[1], cl.Be.shape[1]
    top = (cl.Ae.T @ P + P @ cl.Ae + 2 * beta * P + tau1 * alpha1 ** 2 * cl.C1.T @ cl.C1
           + tau2 * alpha2 ** 2 * cl.C2.T @ cl.C2)
    Z = lambda a, b: np.zeros((a, b))
    return np.block([[top, P @ cl.Ge, P @ cl.Fe, P @ cl.Be],
                     [(P @ cl.Ge).T, -tau1 * np.eye(l), Z(l, l), Z(l, q)],
                     [(P @ cl.Fe).T, Z(l, l), -tau2 * np.eye(l), Z(l, q)],
                     [(P @ cl.Be).T, Z(q, l), Z(q, l), -rho * np.eye(q)]])


def _psi_expr(cp, cl, P, tau1, tau2, rho, alpha1, alpha2, beta):
    l, q = cl.Ge.shape[1], cl.Be.shape[1]
    top = (cl.Ae.T @ P + P @ cl.Ae + 2 * beta * P + tau1 * alpha1 ** 2 * (cl.C1.T @ cl.C1)
           + tau2 * alpha2 ** 2 * (cl.C2.T @ cl.C2))
    Z = lambda a, b: np.zeros((a, b))
    PG, PF, PB = P @ cl.Ge, P @ cl.Fe, P @ cl.Be
    X = cp.bmat([[top, PG, PF, PB],
                 [PG.T, -tau1 * np.eye(l), Z(l, l), Z(l, q)],
                 [PF.T, Z(l, l), -tau2 * np.eye(l), Z(l, q)],
                 [PB.T, Z(q, l), Z(q, l), -rho * np.eye(q)]])
    return (X + X.T) / 2


@dataclass
class LmiResult:
    mu: float
    feasible: bool
    margin: float           # s* of the margin form (> 0 iff strictly feasible)
    max_eig_psi: float      # max over vertices of the max eigenvalue of Psi/kappa at the returned point
    min_eig_P: float
    status: str
    seconds: float
    P: np.ndarray | None = None   # in x_e coordinates
    tau1: float = math.nan
    tau2: float = math.nan
    rho: float = math.nan


def check_lmi(mu, beta=0.1, alpha1=ALPHA_PAPER, alpha2=None, c0_set=C0_PAPER, plant=None, i=2,
              eig_rtol=1e-12):
    """Margin-form feasibility of Theorem 2 at one mu; confirmed by eig(Psi) at the answer."""
    import cvxpy as cp
    alpha2 = alpha1 if alpha2 is None else alpha2
    A, B, D, L = plant or (A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE)
    if not (mu > 0 and beta > 0):
        raise ValueError(f"mu and beta must be > 0, got mu={mu}, beta={beta}")
    d = derive(A, B, D, L, i)
    for c in c0_set:
        if not c + d.k > 0:
            raise ValueError(f"assumption 'c_min + k > 0' fails: c0 = {c}, k = {d.k}")
    t0 = time.perf_counter()
    loops = [scaled_loop(A, B, D, L, i, c, mu) for c in c0_set]
    N = loops[0][0].Ae.shape[0]
    Pb = cp.Variable((N, N), symmetric=True)
    tau1, tau2, rho, s = cp.Variable(nonneg=True), cp.Variable(nonneg=True), cp.Variable(nonneg=True), cp.Variable()
    cons = [cp.trace(Pb) == N, Pb - s * np.eye(N) >> 0]
    for bar, _, kappa in loops:
        X = _psi_expr(cp, bar, Pb, tau1, tau2, rho, alpha1, alpha2, beta) / kappa
        cons.append(X + s * np.eye(X.shape[0]) << 0)
    prob = cp.Problem(cp.Maximize(s), cons)
    try:
        with warnings.catch_warnings():   # 'inaccurate' is reported in the status column instead
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=cp.CLARABEL)
        status = prob.status
    except cp.error.SolverError:
        status = "solver_error"
    secs = time.perf_counter() - t0
    if Pb.value is None or s.value is None:
        return LmiResult(mu, False, math.nan, math.nan, math.nan, status, secs)
    Pv = (Pb.value + Pb.value.T) / 2
    t1, t2, rh = float(tau1.value), float(tau2.value), float(rho.value)
    # independent confirmation: Psi(c)/kappa(c) negative definite at every vertex, Pbar > 0, in floating
    # point well above eigvalsh's rounding (eig_rtol times the matrix norm)
    max_eig, confirmed = -math.inf, True
    for bar, _, kappa in loops:
        X = psi_matrix(bar, Pv, t1, t2, rh, alpha1, alpha2, beta) / kappa
        e = float(np.max(np.linalg.eigvalsh(X)))
        max_eig = max(max_eig, e)
        confirmed &= e < -eig_rtol * np.linalg.norm(X, 2)
    min_P = float(np.min(np.linalg.eigvalsh(Pv)))
    feasible = bool(float(s.value) > 0 and confirmed and min_P > 0 and min(t1, t2, rh) > 0
                    and status in ("optimal", "optimal_inaccurate"))
    Ti = np.linalg.inv(loops[0][1])
    return LmiResult(mu, feasible, float(s.value), max_eig, min_P, status, secs, Ti.T @ Pv @ Ti, t1, t2, rh)


def delta_bound(mu, beta=0.1, alpha1=ALPHA_PAPER, alpha2=None, c0_set=C0_PAPER, plant=None, i=2,
                dmax2=DMAX2_EXAMPLE):
    """delta of Theorem 1 (spec A6): minimise rho s.t. Pbar >= I, Psi/kappa <= 0; nan if it fails."""
    import cvxpy as cp
    alpha2 = alpha1 if alpha2 is None else alpha2
    A, B, D, L = plant or (A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE)
    loops = [scaled_loop(A, B, D, L, i, c, mu) for c in c0_set]
    N = loops[0][0].Ae.shape[0]
    Pb = cp.Variable((N, N), symmetric=True)
    tau1, tau2, rho = cp.Variable(nonneg=True), cp.Variable(nonneg=True), cp.Variable(nonneg=True)
    cons = [Pb >> np.eye(N)]
    cons += [_psi_expr(cp, bar, Pb, tau1, tau2, rho, alpha1, alpha2, beta) / kappa << 0 for bar, _, kappa in loops]
    prob = cp.Problem(cp.Minimize(rho), cons)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return math.nan
    if prob.status != "optimal" or Pb.value is None:
        return math.nan
    Pv = (Pb.value + Pb.value.T) / 2
    t1, t2, rh = float(tau1.value), float(tau2.value), float(rho.value)
    # confirm at the answer (non-strict form: allow a small solver tolerance)
    for bar, _, kappa in loops:
        if np.max(np.linalg.eigvalsh(psi_matrix(bar, Pv, t1, t2, rh, alpha1, alpha2, beta))) / kappa > 1e-6:
            return math.nan
    Ti = np.linalg.inv(loops[0][1])
    P = Ti.T @ Pv @ Ti
    return math.sqrt(rh * dmax2 / (2 * beta * float(np.min(np.linalg.eigvalsh((P + P.T) / 2)))))


def feasible_range(results):
    """(lowest, highest) feasible mu of a scan, or None."""
    mus = [r.mu for r in results if r.feasible]
    return (min(mus), max(mus)) if mus else None


def scan(mu_grid=MU_GRID, **kw):
    return [check_lmi(float(mu), **kw) for mu in mu_grid]
