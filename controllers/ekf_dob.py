"""EKF disturbance observer of Müller, Veil, Sawodny (IFAC 2020), eqs. (6)-(15); spec section 2.

State x = (q, q', xi) in R^{3n}, nominal model M^(q) q'' + N^(q) = tau + xi with xi a random walk:

    f(x, tau) = (q', M^-1 (tau + xi - N^), 0),  y = H x,  H = (I 0 0)            (6)-(9)
    df/dx = [[0, I, 0], [p, 0, M^-1], [0, 0, 0]],
    p[:, r] = -M^-1 (dM/dq_r a + dN/dq_r),  a = M^-1 (tau + xi - N^)             (10)-(12)
    F_k = I + dt df/dx  (explicit Euler, dt = 1 ms)                               (13)

Per sample k: predict with tau^DOB_{k-1} (model terms at q^_{k-1}), update with y_k (Joseph form,
P symmetrised), clip xi^ to +-c_max per joint. The model terms are evaluated once per sample at
the updated q^_k and reused by the next prediction (spec 10, ambiguity A3).

A1: eq. (10) prints dM^-1/dq = +M^-1 dM/dq M^-1; the derivative has a minus sign. The minus sign
is the default; ``published_sign=True`` uses the printed (+) sign.

Units: q in rad (swivel) or 1/m (curvature), xi and tau in the generalised-force units of the
nominal model. Q, R, P0 are diagonals (per step), shapes (3n,), (n,), (3n,).
"""
from __future__ import annotations

import numpy as np


class EkfDob:
    def __init__(self, model, Q, R, P0, c_max, dt=1e-3, published_sign=False):
        """model: the NOMINAL plants.qcm.QcmModel (only M^, N^ and derivatives are used)."""
        n = model.n
        self.model, self.n, self.dt = model, n, float(dt)
        self.Q = _diag(Q, 3 * n, "Q", strict=False)
        self.R = _diag(R, n, "R", strict=True)
        self.P0 = _diag(P0, 3 * n, "P0", strict=True)
        c = np.asarray(c_max, dtype=float)
        self.c_max = np.full(n, float(c)) if c.ndim == 0 else c
        if self.c_max.shape != (n,) or np.any(self.c_max <= 0):
            raise ValueError(f"c_max must be > 0 with {n} entries, got {c_max}")
        if self.dt <= 0:
            raise ValueError(f"sample time dt must be > 0, got {dt}")
        self.dm_sign = -1.0 if published_sign else 1.0   # sign of the dM/dq term in p (A1)
        self.x = None          # posterior x^_k (3n,), None before the first sample
        self.P = None          # posterior P_k (3n, 3n)
        self.x_prior = None    # prior x^-_{k+1} after predict(), None before the first sample
        self.P_prior = None
        self._terms = None     # (M, N, dM, dN) at q^_k
        self.flag = ""         # non-empty after a non-finite state

    # --- one sample ------------------------------------------------------------------------
    def prior(self, tau_prev):
        """(x^-_{k+1}, P^-_{k+1}) from the stored posterior x^_k and tau^DOB_k (eq. 13, 14); model
        terms at q^_k. Does not change the state."""
        n, dt = self.n, self.dt
        x, P = self.x, self.P
        M, N, dM, dN = self._terms
        Minv = np.linalg.inv(M)
        a = Minv @ (tau_prev + x[2 * n:] - N)
        # column r of p: -M^-1 (dM/dq_r a + dN/dq_r); sign switch for dM^-1/dq (A1)
        p = -Minv @ (self.dm_sign * np.einsum("klr,l->kr", dM, a) + dN)
        xm = x + dt * np.concatenate([x[n:2 * n], a, np.zeros(n)])
        # F = I + dt A with A = [[0, I, 0], [p, 0, Minv], [0, 0, 0]]; F P F^T by blocks of rows
        FP = P.copy()
        FP[:n] += dt * P[n:2 * n]
        FP[n:2 * n] += dt * (p @ P[:n] + Minv @ P[2 * n:])
        Pm = FP.copy()
        Pm[:, :n] += dt * FP[:, n:2 * n]
        Pm[:, n:2 * n] += dt * (FP[:, :n] @ p.T + FP[:, 2 * n:] @ Minv.T)
        Pm[np.diag_indices(3 * n)] += self.Q
        return xm, Pm

    def update(self, xm, Pm, y):
        """Posterior from the prior and y_k (eq. 15, Joseph form, symmetrised), xi^ clipped to +-c_max."""
        n = self.n
        S = Pm[:n, :n] + np.diag(self.R)
        K = np.linalg.solve(S, Pm[:n]).T                 # P^- H^T S^-1, S symmetric
        x = xm + K @ (y - xm[:n])
        # Joseph form (I - KH) P^- (I - KH)^T + K R K^T with H = (I 0 0), by blocks
        A = Pm - K @ Pm[:n]
        P = A - A[:, :n] @ K.T + (K * self.R) @ K.T
        P = 0.5 * (P + P.T)
        x[2 * n:] = np.clip(x[2 * n:], -self.c_max, self.c_max)
        return x, P

    def initial_prior(self, y):
        """x^_0 = (y_0, 0, 0), P_0 (the k = 0 prediction is skipped)."""
        return np.concatenate([np.asarray(y, dtype=float), np.zeros(2 * self.n)]), np.diag(self.P0)

    def estimate(self, y):
        """(x^_k, P_k) for measurement y_k from the stored prior, without storing it (FMU output)."""
        y = np.asarray(y, dtype=float)
        if self.x_prior is None:
            return self.update(*self.initial_prior(y), y)
        return self.update(self.x_prior, self.P_prior, y)

    def commit(self, x, P):
        """Store the posterior of sample k; evaluate M^, N^ and derivatives at q^_k (reused by the
        next prediction). A non-finite state is refused: the last estimate is kept, ``flag`` set."""
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(P))):
            self.flag = "EKF state or covariance became non-finite"
            if self.x is None:
                raise ArithmeticError(self.flag)
            return self.x
        self.x, self.P = x, P
        self._terms = self.model.terms(x[:self.n])
        return x

    def predict(self, tau_dob):
        """Store the prior of the next sample from tau^DOB_k (applied over the coming interval)."""
        self.x_prior, self.P_prior = self.prior(np.asarray(tau_dob, dtype=float))

    def sample(self, y):
        """Estimate and commit sample k from y_k; returns x^_k (3n,). Call predict(tau^DOB_k) next."""
        return self.commit(*self.estimate(y))

    @property
    def q(self):
        return self.x[:self.n]

    @property
    def qd(self):
        return self.x[self.n:2 * self.n]

    @property
    def xi(self):
        return self.x[2 * self.n:]


def _diag(v, size, name, strict):
    v = np.asarray(v, dtype=float).ravel()
    if v.size == 1:
        v = np.full(size, float(v[0]))
    if v.shape != (size,):
        raise ValueError(f"{name} must be a diagonal with {size} entries, got {v.size}")
    if np.any(v < 0) or (strict and np.any(v <= 0)) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite and {'> 0' if strict else '>= 0'}, got {v}")
    return v


def bench_tuning(kind):
    """Spec section 4 'bench' tuning for coordinate kinds (0 swivel, 1 continuum):
    returns (Q, R, P0) diagonals of length 3n, n, 3n."""
    ca = np.asarray(kind) == 1
    n = len(ca)
    Qxi = np.where(ca, 1e-6, 1e-2)
    R = np.where(ca, 1e-4, 1e-6)
    Q = np.concatenate([np.full(n, 1e-8), np.full(n, 1e-4), Qxi])
    P0 = np.concatenate([R, np.full(n, 1e-2), Qxi])
    return Q, R, P0


def paper_tuning(n):
    """The authors' constants (spec section 2 table): Scara.slx (n = 4) or BSA.slx (n = 7).
    Returns (Q, R, P0) diagonals. Their units are unknown (A4); reproduced verbatim."""
    if n == 4:
        return np.r_[np.full(8, 1000.0), np.ones(4)], np.full(4, 0.1), np.ones(12)
    if n == 7:
        Q = np.r_[0.1, 0.1, 0.1, 1, 1, 1, 0.01, 0.001, 0.001, 0.001, 1000, 1000, 1000, 0.1,
                  0.25, 0.25, 0.25, 0.025, 0.025, 0.025, 2.5]
        return Q, np.full(7, 10.0), np.ones(21)
    raise ValueError(f"the authors' tuning exists for n = 4 or 7, not {n}")
