"""Anti-interference controller of Liu, Meng, Wang (Actuators 2024, 13, 452).

Noise estimator (13) + output estimate (16) + auxiliary-loop disturbance compensation (22), for the
plant x' = A x + B u + D (psi(x) + c0 u + phi), y = L x, z = y + xi, where the i-th noise component
xi_i is the small one (spec sections 1-2). Shapes: z (m,), u (l,), w (m-1,), s (l,).

Offline (``derive``), from (A, B, D, L, i), 1-based i:

    It = I_m without row i,  Et = It^T,  At = It L A L^+ Et,  At1 = It L A L^+,
    M = L A L^+,  (LD)^+,  k from (LD)^+ L B = k I_l

Online, with states w (estimator integral, w(0) = 0) and s = (LD)^+ M q (q = integral of y_hat):

    xi_hat = w + It z + gamma                                (13)
    y_hat  = z - Et xi_hat                                   (16)
    u      = -(1/mu) [ (LD)^+ (y_hat - theta) - s ]          (22)
    w'     = At xi_hat - At1 z,     s' = (LD)^+ M y_hat

Integrating s instead of q drops the component of q that never reaches u (it would drift: an
exact zero eigenvalue of the closed loop). Between samples z is held; w and s obey a linear ODE
with constant input, so ``step`` advances them exactly (zero-order-hold matrix exponential).
u depends on the current z with gain ~1/mu: direct feedthrough.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from dobsim.plants.continuum_arm import as_matrix
from dobsim.plants.integrate import hold_discretisation


class AssumptionError(ValueError):
    """A standing assumption of the paper does not hold for the given matrices."""


@dataclass(frozen=True)
class Design:
    """Constant matrices the controller derives offline (spec section 2)."""
    n: int
    m: int
    l: int
    i: int          # 1-based index of the small noise component
    Lp: np.ndarray  # L^+ (n, m)
    M: np.ndarray   # L A L^+ (m, m)
    It: np.ndarray  # (m-1, m)
    Et: np.ndarray  # (m, m-1)
    Ei: np.ndarray  # (m, 1)
    At: np.ndarray  # (m-1, m-1)
    At1: np.ndarray  # (m-1, m)
    LDp: np.ndarray  # (LD)^+ (l, m)
    k: float


def derive(A, B, D, L, i, tol=1e-8, check=True):
    """Derived constants of spec section 2; with check=True refuse broken assumptions.

    Raises AssumptionError naming the assumption: A Hurwitz, (LD)^+ L D = I_l,
    (LD)^+ L B = k I_l for a scalar k, At = It L A L^+ Et Hurwitz; ValueError for bad shapes or i.
    """
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square, got shape {A.shape}")
    n = A.shape[0]
    B, D = as_matrix(B, n, "B"), as_matrix(D, n, "D")
    L = np.asarray(L, dtype=float)
    if L.ndim != 2 or L.shape[1] != n:
        raise ValueError(f"L must be (m, {n}), got shape {L.shape}")
    m, l = L.shape[0], B.shape[1]
    if D.shape != B.shape:
        raise ValueError(f"D must have the shape of B {B.shape}, got {D.shape}")
    if m < 2:
        raise ValueError(f"the noise estimator needs m >= 2 outputs, got m = {m}")
    if int(i) != i or not 1 <= i <= m:
        raise ValueError(f"small-noise index i must be an integer in 1..{m} (1-based), got {i}")
    i = int(i)
    Lp = np.linalg.pinv(L)
    M = L @ A @ Lp
    Im = np.eye(m)
    It = np.delete(Im, i - 1, axis=0)
    Et = It.T
    Ei = Im[:, [i - 1]]
    At = It @ M @ Et
    At1 = It @ M
    LD = L @ D
    LDp = np.linalg.pinv(LD)
    kI = LDp @ L @ B
    k = float(np.trace(kI) / l)
    if check:
        if np.max(np.linalg.eigvals(A).real) >= 0:
            raise AssumptionError(f"assumption 'A is Hurwitz' fails: eig(A) = {np.linalg.eigvals(A)}")
        if not np.allclose(LDp @ LD, np.eye(l), atol=tol):
            raise AssumptionError(f"assumption '(LD)^+ L D = I_l' fails (L D must have full column rank "
                                  f"l = {l}): (LD)^+ L D = {LDp @ LD}")
        if not np.allclose(kI, k * np.eye(l), atol=tol):
            raise AssumptionError(f"assumption '(LD)^+ L B = k I_l' fails: (LD)^+ L B = {kI}")
        eig_At = np.linalg.eigvals(At)
        if np.max(eig_At.real) >= 0:
            raise AssumptionError(f"assumption 'At = It L A L^+ Et is Hurwitz' (estimator error dynamics, "
                                  f"i = {i}) fails: eig(At) = {eig_At}")
    return Design(n, m, l, i, Lp, M, It, Et, Ei, At, At1, LDp, k)


class AntiInterferenceController:
    """Estimator (13) + control law (22). ``output(z)`` gives u; ``step(z, h)`` advances w, s."""

    def __init__(self, A, B, D, L, i, mu, gamma=None, theta=None, tol=1e-8):
        self.design = d = derive(A, B, D, L, i, tol)
        if not (np.isfinite(mu) and mu > 0):
            raise ValueError(f"mu must be > 0 (auxiliary-loop time constant), got {mu}")
        self.mu = float(mu)
        self.gamma = np.zeros(d.m - 1) if gamma is None else np.array(gamma, dtype=float).reshape(d.m - 1)
        self.theta = np.zeros(d.m) if theta is None else np.array(theta, dtype=float).reshape(d.m)
        self.w = np.zeros(d.m - 1)
        self.s = np.zeros(d.l)
        N = d.LDp @ d.M  # s' = N y_hat
        self._N = N
        # [w; s]' = F [w; s] + G z + g0 (z held) -- see module docstring
        r = d.m - 1
        self._F = np.zeros((r + d.l, r + d.l))
        self._F[:r, :r] = d.At
        self._F[r:, :r] = -N @ d.Et
        self._G = np.vstack([d.At @ d.It - d.At1, N @ (np.eye(d.m) - d.Et @ d.It)])
        self._g0 = np.concatenate([d.At @ self.gamma, -N @ d.Et @ self.gamma])
        self._h = None

    def xi_hat(self, z):
        """Estimate of the m-1 large noise components, eq. (13)."""
        return self.w + self.design.It @ z + self.gamma

    def y_hat(self, z):
        """Estimate of y, eq. (16)."""
        return z - self.design.Et @ self.xi_hat(z)

    def output(self, z):
        """u (l,) from the current measurement z (m,), eq. (22)."""
        z = np.asarray(z, dtype=float)
        d = self.design
        return -(d.LDp @ (self.y_hat(z) - self.theta) - self.s) / self.mu

    def step(self, z, h):
        """Advance w, s from t to t + h [s] with z held (exact ZOH)."""
        if h != self._h:
            self._Phi, self._Gam = hold_discretisation(self._F, np.eye(self._F.shape[0]), h, expm)
            self._h = h
        X = np.concatenate([self.w, self.s])
        X = self._Phi @ X + self._Gam @ (self._G @ np.asarray(z, dtype=float) + self._g0)
        r = self.design.m - 1
        self.w, self.s = X[:r], X[r:]
