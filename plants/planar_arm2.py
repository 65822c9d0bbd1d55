"""2-DOF planar robot arm of Trinh, Vu & Nguyen (2021), eq. (1).

    M(q) q'' + V_m(q, q') q' + G(q) + F(q') + d0(t) = tau              [rad, N m]

    M   = [[a1 + 2 a2 cos q2, a3 + a2 cos q2], [a3 + a2 cos q2, a3]]
    V_m = [[-a2 sin q2 q2', -a2 sin q2 (q1' + q2')], [a2 sin q2 q1', 0]]
    G   = [a4 cos q1 + a5 cos(q1 + q2), a5 cos(q1 + q2)]
    F   = 0 (default) or diag(Fv) q' + diag(Fc) tanh(k_tanh q')   (spec B6, "friction" variant)

a = (a1..a5) = (5, 1, 1, 1.2 g, g) with g = 9.81 m/s^2 (spec section 1). M' - 2 V_m is
skew-symmetric. The functions below take q, q' of shape (2,) or (N, 2) (time series) and
return (2, 2) / (N, 2, 2) matrices and (2,) / (N, 2) vectors.

``lumped_disturbance`` evaluates eq. (4), the disturbance the observer estimates; it needs the
reference and the controller's lambda_1, so it is a scoring function, not a plant output.
"""
from __future__ import annotations

import math

import numpy as np

from dobsim.plants.integrate import rk4

GRAVITY = 9.81
A_NOMINAL = (5.0, 1.0, 1.0, 1.2 * GRAVITY, GRAVITY)
FRICTION_FV = (2.0, 1.0)     # viscous [N m s/rad]
FRICTION_FC = (1.0, 0.5)     # Coulomb-like [N m]
FRICTION_K = 10.0            # tanh slope [s/rad]


def check_parameters(a):
    """a as a float array of shape (5,); ValueError naming the parameter otherwise."""
    a = np.asarray(a, dtype=float)
    if a.shape != (5,) or not np.all(np.isfinite(a)):
        raise ValueError(f"arm parameters a must be 5 finite numbers (a1..a5), got {a!r}")
    # M positive definite for all q2 <=> a3 > 0 and a1 a3 - (a3 + a2)^2 > 0 at cos q2 = +-1 ...
    det_min = min(a[2] * (a[0] + 2 * a[1] * c) - (a[2] + a[1] * c) ** 2 for c in (-1.0, 1.0))
    if a[2] <= 0 or det_min <= 0:
        raise ValueError(f"arm parameters a={a.tolist()} give an inertia matrix M(q) that is not "
                         "positive definite for all q2 (need a3 > 0, a3 (a1 +- 2 a2) > (a3 +- a2)^2)")
    return a


def inertia(q, a=A_NOMINAL):
    """M(q), eq. (1): shape (..., 2, 2) [kg m^2]."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:  # one sample: plain floats (the controllers' per-sample hot path)
        c2 = math.cos(q[1])
        m12 = a[2] + a[1] * c2
        return np.array([[a[0] + 2 * a[1] * c2, m12], [m12, a[2]]])
    c2 = np.cos(q[..., 1])
    m11 = a[0] + 2 * a[1] * c2
    m12 = a[2] + a[1] * c2
    m22 = np.full_like(c2, a[2])
    return np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)


def coriolis(q, qdot, a=A_NOMINAL):
    """V_m(q, q'), eq. (1): shape (..., 2, 2) [N m s/rad]."""
    q, qdot = np.asarray(q, dtype=float), np.asarray(qdot, dtype=float)
    if q.ndim == 1:
        s2 = a[1] * math.sin(q[1])
        w1, w2 = float(qdot[0]), float(qdot[1])
        return np.array([[-s2 * w2, -s2 * (w1 + w2)], [s2 * w1, 0.0]])
    s2 = a[1] * np.sin(q[..., 1])
    zero = np.zeros_like(s2)
    row1 = np.stack([-s2 * qdot[..., 1], -s2 * (qdot[..., 0] + qdot[..., 1])], -1)
    row2 = np.stack([s2 * qdot[..., 0], zero], -1)
    return np.stack([row1, row2], -2)


def gravity(q, a=A_NOMINAL):
    """G(q), eq. (1): shape (..., 2) [N m]."""
    q = np.asarray(q, dtype=float)
    c12 = np.cos(q[..., 0] + q[..., 1])
    return np.stack([a[3] * np.cos(q[..., 0]) + a[4] * c12, a[4] * c12], -1)


def friction(qdot, fv=FRICTION_FV, fc=FRICTION_FC, k=FRICTION_K):
    """F(q') = diag(fv) q' + diag(fc) tanh(k q') (spec B6 variant): shape (..., 2) [N m]."""
    qdot = np.asarray(qdot, dtype=float)
    return np.asarray(fv) * qdot + np.asarray(fc) * np.tanh(k * qdot)


def lumped_disturbance(q, qdot, qd, qd_dot, qd_ddot, d0, lam1, a=A_NOMINAL, with_friction=False,
                       fv=FRICTION_FV, fc=FRICTION_FC, k=FRICTION_K):
    """True lumped disturbance d of eq. (4), shapes (..., 2):

        d = M (q_d'' + lambda1 e1') + V_m (q_d' + lambda1 e1) + G + F + d0,  e1 = q_d - q,

    so that M s' = -V_m s - tau + d with s = e1' + lambda1 e1. Used to score d_hat.
    """
    q, qdot = np.asarray(q, dtype=float), np.asarray(qdot, dtype=float)
    e1, e1dot = np.asarray(qd) - q, np.asarray(qd_dot) - qdot
    lam1 = np.asarray(lam1, dtype=float)
    M, V = inertia(q, a), coriolis(q, qdot, a)
    acc = np.asarray(qd_ddot) + e1dot @ lam1.T
    vel = np.asarray(qd_dot) + e1 @ lam1.T
    d = (np.einsum("...ij,...j->...i", M, acc) + np.einsum("...ij,...j->...i", V, vel)
         + gravity(q, a) + np.asarray(d0))
    if with_friction:
        d = d + friction(qdot, fv, fc, k)
    return d


class PlanarArm2:
    """The arm as a sampled plant: RK4 with ``substeps`` equal sub-steps per ``step`` call.

    State x = (q1, q2, q1', q2') [rad, rad/s]; inputs tau, d0 (2,) [N m] held over the step.
    """

    def __init__(self, a=A_NOMINAL, q0=(0.5, 2.5), qdot0=(0.0, 0.0), with_friction=False,
                 fv=FRICTION_FV, fc=FRICTION_FC, k=FRICTION_K, substeps=2):
        self.a = tuple(float(v) for v in check_parameters(a))
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {substeps}")
        self.substeps = int(substeps)
        self.with_friction = bool(with_friction)
        self.fv, self.fc, self.k = tuple(map(float, fv)), tuple(map(float, fc)), float(k)
        self.x = [float(q0[0]), float(q0[1]), float(qdot0[0]), float(qdot0[1])]

    @property
    def q(self):
        return np.array(self.x[:2])

    @property
    def qdot(self):
        return np.array(self.x[2:])

    def derivative(self, x, t1, t2):
        """x' for state x with t = tau - d0 (per joint). Scalar math: this is the hot path
        (8 evaluations per 1 ms sample), where 2x2 numpy calls would cost ~10x more."""
        a1, a2, a3, a4, a5 = self.a
        q1, q2, w1, w2 = x
        c2, s2 = math.cos(q2), a2 * math.sin(q2)
        c12 = math.cos(q1 + q2)
        r1 = t1 + s2 * w2 * w1 + s2 * (w1 + w2) * w2 - a4 * math.cos(q1) - a5 * c12
        r2 = t2 - s2 * w1 * w1 - a5 * c12
        if self.with_friction:
            r1 -= self.fv[0] * w1 + self.fc[0] * math.tanh(self.k * w1)
            r2 -= self.fv[1] * w2 + self.fc[1] * math.tanh(self.k * w2)
        m11, m12 = a1 + 2 * a2 * c2, a3 + a2 * c2
        det = m11 * a3 - m12 * m12
        return (w1, w2, (a3 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det)

    def step(self, tau, d0, h):
        """Advance by h [s] with tau and d0 held (zero-order hold); returns the new state."""
        t1, t2 = float(tau[0]) - float(d0[0]), float(tau[1]) - float(d0[1])
        x = rk4(lambda x: self.derivative(x, t1, t2), list(self.x), h, self.substeps)
        if not all(math.isfinite(v) for v in x):
            raise ArithmeticError(f"arm state became non-finite: {x}")
        self.x = x
        return x
