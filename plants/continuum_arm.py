"""Continuum-arm model of Liu, Meng, Wang (Actuators 2024, 13, 452), eq. (1)-(2).

    x' = A x + B u + D f,     f = psi(x) + c0 u + phi(t)        (1)
    y  = L x                                                    (2)

Shapes: x (n,), u (l,), phi (l,), y (m,); A (n,n), B (n,l), D (n,l), L (m,n). The model is
dimensionless (the paper gives no units). psi is the paper's simulation nonlinearity
psi(x) = psi_gain * sum_i (x_i + sin x_i) (section 5.1), one value per input channel; psi_gain = 0
gives a purely linear plant (the section 5.2 motor reuses this class).

The measurement noise xi (z = y + xi) and the disturbance phi are NOT generated here: they are
scenario signals from source FMUs. phi enters through ``step``.

Integration: classical RK4 with the inputs (u, phi) held over the call, split into equal substeps of
at most ``max_substep`` (1e-3 s by default). The plant alone is not stiff (eig(A) = -1 triple,
|d psi/dx| <= 2 sqrt(3)); the stiff pole -(c0 + k)/mu of the closed loop lives in the coupling and is
resolved by the communication step, not here.
"""
from __future__ import annotations

import math
from operator import mul

import numpy as np

from dobsim.plants.integrate import rk4

# Section 5.1 example (spec section 3)
A_EXAMPLE = np.array([[-3.0, 1.0, 0.0], [-3.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
B_EXAMPLE = np.array([[0.0], [1.0], [3.0]])
D_EXAMPLE = np.array([[0.2], [2.0], [1.0]])
L_EXAMPLE = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
X0_EXAMPLE = np.array([1.0, 1.0, 1.0])


def psi_sum(x, gain=1.0):
    """psi(x) = gain * sum_i (x_i + sin x_i); |psi| <= 2 sqrt(3) |x| for gain = 1 and n = 3."""
    return gain * float(np.sum(x + np.sin(x)))


def as_matrix(M, rows, name):
    """M as a 2-D float array with ``rows`` rows (a vector becomes one column)."""
    M = np.asarray(M, dtype=float)
    if M.ndim == 1:
        M = M.reshape(-1, 1)
    if M.ndim != 2 or M.shape[0] != rows:
        raise ValueError(f"{name} must have {rows} rows, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{name} must be finite")
    return M


class UncertainLinearPlant:
    """x' = A x + B u + D (psi(x) + c0 u + phi), y = L x  (eq. (1)-(2)); RK4 with held inputs."""

    def __init__(self, A, B, D, L, c0=0.0, x0=None, psi_gain=1.0, max_substep=1e-3):
        A = np.asarray(A, dtype=float)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise ValueError(f"A must be square, got shape {A.shape}")
        n = A.shape[0]
        self.A = as_matrix(A, n, "A")
        self.B = as_matrix(B, n, "B")
        self.D = as_matrix(D, n, "D")
        if self.D.shape != self.B.shape:
            raise ValueError(f"D must have the shape of B {self.B.shape}, got {self.D.shape}")
        L = np.asarray(L, dtype=float)
        if L.ndim != 2 or L.shape[1] != n:
            raise ValueError(f"L must have {n} columns, got shape {L.shape}")
        self.L = L
        if not math.isfinite(c0):
            raise ValueError(f"c0 must be finite, got {c0}")
        if not max_substep > 0:
            raise ValueError(f"max_substep must be > 0, got {max_substep}")
        self.c0, self.psi_gain, self.max_substep = float(c0), float(psi_gain), float(max_substep)
        self.n, self.l, self.m = n, self.B.shape[1], L.shape[0]
        self._A_rows = self.A.tolist()
        self.x = np.zeros(n) if x0 is None else np.array(x0, dtype=float).reshape(n)

    @property
    def y(self):
        """True output y = L x (m,)."""
        return self.L @ self.x

    def f(self, x, u, phi):
        """Lumped disturbance f = psi(x) + c0 u + phi (l,)."""
        return psi_sum(x, self.psi_gain) + self.c0 * u + phi

    def derivative(self, x, u, phi):
        """x' of eq. (1) for state x (n,), control u (l,), disturbance phi (l,)."""
        return self.A @ x + self.B @ u + self.D @ self.f(x, u, phi)

    def step(self, u, phi, h):
        """Advance x from t to t + h [s] with u and phi held (RK4 substeps <= max_substep)."""
        u = np.asarray(u, dtype=float).reshape(self.l)
        phi = np.asarray(phi, dtype=float).reshape(self.l)
        nsub = max(1, math.ceil(h / self.max_substep - 1e-9))
        # x' = A x + c + Dg s(x), s(x) = sum(x + sin x); the held part c is computed once per call.
        # Plain Python floats: for n = 3 they are several times faster than numpy's small-array calls.
        A, g = self._A_rows, self.psi_gain
        Dg = (self.D.sum(axis=1) * g).tolist()   # psi is the same in every channel
        c = (self.B @ u + self.D @ (self.c0 * u + phi)).tolist()

        def deriv(x):
            s = sum(x) + sum(map(math.sin, x)) if g else 0.0
            return [sum(map(mul, r, x)) + ci + di * s for r, ci, di in zip(A, c, Dg)]

        self.x = np.array(rk4(deriv, self.x.tolist(), h, nsub))
        return self.x


def continuum_arm(c0=0.0, x0=X0_EXAMPLE, psi_gain=1.0, max_substep=1e-3):
    """The section 5.1 simulation example (spec section 3)."""
    return UncertainLinearPlant(A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE, c0, x0, psi_gain, max_substep)
