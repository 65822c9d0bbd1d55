"""Critic-only online adaptive dynamic programming (OADP) tracking controller,
Trinh, Vu & Nguyen (2021), eqs. (2)-(19), (25)-(26); spec oadp-dob-2dof-arm.md sections 2-4.

Error coordinates (eqs. 2-3), per joint [rad, rad/s]:
    e1 = q_d - q,   s = e1' + lambda1 e1,   x = (e1, s) in R^4
    x' = f(x) + g_u tau + g_d d,  f = (-lambda1 e1 + s, -M^-1 V_m s),  g_u = (0, -M^-1),  g_d = -g_u

Critic V_hat = W^T Phi(x, t) with the 8-term basis (spec B2), q2 = q_d2(t) - x2:
    Phi = (x1^2, x1 x2, x2^2, x3^2, x3 x4, x4^2, x3^2 cos q2, x3 x4 cos q2)
which holds V* = e1^T P e1 + s^T M(q) s exactly at W* = (4, -8, 6, 5, 2, 1, 2, 2).

Per sample k (spec section 4):
    u_r   = -1/2 R^-1 g_u^T Phi_x^T W                                         (eq. 19)
    tau   = u_r + d_hat + n        (u = u_r - gamma d_hat, gamma = -1; n probing)  (eq. 26)
    sigma = Phi_x (f + g_u u_r) + dPhi/dt                        (eq. 18 + time term, B4)
    e_H   = sigma^T W + x^T Q x + u_r^T R u_r
    W'    = -alpha1 sigma e_H / (sigma^T sigma + 1)^2  [+ W_RB if x^T (f + g_u u_r) > 0]  (eq. 18)
    W_RB  = 1/2 alpha2 Phi_x g_u R^-1 g_u^T x
    W_{k+1} = W_k + dt W'                                                    (forward Euler)

Shapes: q, q', q_d, q_d', d_hat, n, tau (2,); x (4,); W (8,); Phi_x (8, 4).
"""
from __future__ import annotations

import math

import numpy as np

from dobsim.plants.planar_arm2 import A_NOMINAL, check_parameters

LAMBDA1 = ((15.6, 10.6), (10.6, 10.4))
Q_COST = ((40.0, 2.0, -4.0, 4.0), (2.0, 40.0, 4.0, -6.0), (-4.0, 4.0, 4.0, 0.0), (4.0, -6.0, 0.0, 4.0))
R_COST = ((0.25, 0.0), (0.0, 0.25))
P_OPT = ((4.0, -4.0), (-4.0, 6.0))                   # V* = e1^T P e1 + s^T M s (spec section 3)
W_STAR = (4.0, -8.0, 6.0, 5.0, 2.0, 1.0, 2.0, 2.0)   # spec section 4
N_WEIGHTS = 8


def error_state(q, qdot, qd, qd_dot, lam1=LAMBDA1):
    """(e1, s) of eqs. (2)-(3), shapes (..., 2)."""
    e1 = np.asarray(qd, dtype=float) - q
    e1dot = np.asarray(qd_dot, dtype=float) - qdot
    return e1, e1dot + e1 @ np.asarray(lam1, dtype=float).T


def basis(x, q2):
    """Phi(x, t) (8,) for x (4,) and q2 = q_d2(t) - x2 [rad]."""
    x1, x2, x3, x4 = x
    c = np.cos(q2)
    return np.array([x1 * x1, x1 * x2, x2 * x2, x3 * x3, x3 * x4, x4 * x4, x3 * x3 * c, x3 * x4 * c])


def basis_jacobian(x, q2):
    """Phi_x = dPhi/dx (8, 4); d cos(q2)/dx2 = sin(q2) because q2 = q_d2 - x2."""
    x1, x2, x3, x4 = x
    c, sn = np.cos(q2), np.sin(q2)
    return np.array([
        [2 * x1, 0.0, 0.0, 0.0],
        [x2, x1, 0.0, 0.0],
        [0.0, 2 * x2, 0.0, 0.0],
        [0.0, 0.0, 2 * x3, 0.0],
        [0.0, 0.0, x4, x3],
        [0.0, 0.0, 0.0, 2 * x4],
        [0.0, x3 * x3 * sn, 2 * x3 * c, 0.0],
        [0.0, x3 * x4 * sn, x4 * c, x3 * c],
    ])


def basis_time_derivative(x, q2, qd2_dot):
    """Explicit dPhi/dt (8,) through q_d2(t) (spec B4): only Phi7, Phi8 depend on t."""
    _, _, x3, x4 = x
    k = -np.sin(q2) * qd2_dot
    return np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k * x3 * x3, k * x3 * x4])


class CriticModel:
    """What both learning controllers compute from one measurement: x, Phi_x, dPhi/dt, f, g_u.

    Uses the controller's nominal arm model a_hat (spec B8: equal to the plant's by default).
    """

    def __init__(self, lam1=LAMBDA1, Q=Q_COST, R=R_COST, a_hat=A_NOMINAL, time_term=True):
        self.lam1 = np.array(lam1, dtype=float)
        self.Q = np.array(Q, dtype=float)
        self.R = np.array(R, dtype=float)
        if self.lam1.shape != (2, 2) or not np.all(np.isfinite(self.lam1)):
            raise ValueError(f"lam1 must be a finite 2x2 matrix, got {self.lam1!r}")
        if self.Q.shape != (4, 4) or not np.allclose(self.Q, self.Q.T) or np.linalg.eigvalsh(self.Q).min() <= 0:
            raise ValueError(f"Q must be a symmetric positive definite 4x4 matrix, got {self.Q!r}")
        if self.R.shape != (2, 2) or not np.allclose(self.R, self.R.T) or np.linalg.eigvalsh(self.R).min() <= 0:
            raise ValueError(f"R must be a symmetric positive definite 2x2 matrix, got {self.R!r}")
        self.Rinv = np.linalg.inv(self.R)
        self.a_hat = tuple(check_parameters(a_hat))
        self.time_term = bool(time_term)
        self.lam1_t = tuple(tuple(float(v) for v in row) for row in self.lam1)
        self.Q_t, self.R_t, self.Rinv_t = (tuple(tuple(float(v) for v in row) for row in mat)
                                           for mat in (self.Q, self.R, self.Rinv))
        self._zeros8 = np.zeros(N_WEIGHTS)

    def evaluate(self, q, qdot, qd, qd_dot):
        """Per-sample quantities as a dict (x, s, q2, Minv, f, g_u, Phi_x, dPhi_dt).

        Scalar arithmetic for the 2x2 algebra: this runs once per 1 ms sample, where numpy's
        per-call overhead on 2-vectors would dominate (same formulas as error_state, inertia,
        coriolis and basis_jacobian, which the tests compare against).
        """
        (l11, l12), (l21, l22) = self.lam1_t
        a1, a2, a3 = self.a_hat[:3]
        q1, q2 = float(q[0]), float(q[1])
        w1, w2 = float(qdot[0]), float(qdot[1])
        x1, x2 = float(qd[0]) - q1, float(qd[1]) - q2                     # e1
        le1, le2 = l11 * x1 + l12 * x2, l21 * x1 + l22 * x2                 # lambda1 e1
        x3 = float(qd_dot[0]) - w1 + le1                                    # s
        x4 = float(qd_dot[1]) - w2 + le2
        c, sn = math.cos(q2), math.sin(q2)
        m11, m12 = a1 + 2 * a2 * c, a3 + a2 * c
        det = m11 * a3 - m12 * m12
        i11, i12, i22 = a3 / det, -m12 / det, m11 / det                     # M^-1 (symmetric)
        as2 = a2 * sn
        vs1 = -as2 * w2 * x3 - as2 * (w1 + w2) * x4                        # V_m s
        vs2 = as2 * w1 * x3
        f = np.array([-le1 + x3, -le2 + x4, -(i11 * vs1 + i12 * vs2), -(i12 * vs1 + i22 * vs2)])
        Minv = np.array([[i11, i12], [i12, i22]])
        g_u = np.array([[0.0, 0.0], [0.0, 0.0], [-i11, -i12], [-i12, -i22]])
        x = np.array([x1, x2, x3, x4])
        Phi_x = np.array([
            [2 * x1, 0.0, 0.0, 0.0],
            [x2, x1, 0.0, 0.0],
            [0.0, 2 * x2, 0.0, 0.0],
            [0.0, 0.0, 2 * x3, 0.0],
            [0.0, 0.0, x4, x3],
            [0.0, 0.0, 0.0, 2 * x4],
            [0.0, x3 * x3 * sn, 2 * x3 * c, 0.0],
            [0.0, x3 * x4 * sn, x4 * c, x3 * c],
        ])
        if self.time_term:
            k = -sn * float(qd_dot[1])
            dphi_dt = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k * x3 * x3, k * x3 * x4])
        else:
            dphi_dt = self._zeros8
        return dict(x=x, s=x[2:], q2=q2, Minv=Minv, f=f, g_u=g_u, Phi_x=Phi_x, dPhi_dt=dphi_dt)

    def policy(self, ev, W):
        """u = -1/2 R^-1 g_u^T Phi_x^T W (eq. 19) [N m], shape (2,)."""
        return -0.5 * self.Rinv @ (ev["g_u"].T @ (ev["Phi_x"].T @ W))

    def residual(self, ev, W, u):
        """sigma = Phi_x (f + g_u u) + dPhi/dt and the Hamiltonian residual e_H (eq. 18)."""
        sigma = ev["Phi_x"] @ (ev["f"] + ev["g_u"] @ u) + ev["dPhi_dt"]
        x = ev["x"]
        e_h = float(sigma @ W + x @ self.Q @ x + u @ self.R @ u)
        return sigma, e_h


def initial_weights(seed, n=N_WEIGHTS):
    """W(0) uniform in [0, 1) from numpy.random.default_rng(seed) (spec section 4, step 6)."""
    return np.random.default_rng(int(seed)).uniform(0.0, 1.0, n)


class OADP:
    """Critic-only OADP controller, discrete at the sample time given to ``advance``.

    Protocol per sample k: ``smp = evaluate(q, q', q_d, q_d', d_hat, n)`` (pure: tau = smp["tau"]),
    then ``advance(smp, h)`` (forward-Euler update of W from that sample).
    """

    def __init__(self, W0, alpha1=800.0, alpha2=5e-3, robustifying=True, model=None):
        self.W = np.array(W0, dtype=float)
        if self.W.shape != (N_WEIGHTS,) or not np.all(np.isfinite(self.W)):
            raise ValueError(f"W0 must be {N_WEIGHTS} finite numbers, got {W0!r}")
        if not (alpha1 >= 0 and alpha2 >= 0):
            raise ValueError(f"learning rates alpha1, alpha2 must be >= 0, got {alpha1}, {alpha2}")
        self.alpha1, self.alpha2, self.robustifying = float(alpha1), float(alpha2), bool(robustifying)
        self.model = model or CriticModel()

    def evaluate(self, q, qdot, qd, qd_dot, d_hat, n):
        """One sample: u_r (eq. 19), tau = u_r + d_hat + n (eq. 26) [N m], sigma and e_H (eq. 18).

        The same formulas as ``CriticModel`` (policy, residual) with the sparsity of Phi_x and
        g_u = (0, -M^-1) written out in plain floats: this runs every 1 ms sample, and the matrix
        form costs ~4x more in numpy call overhead. tests/test_oadp_unit.py checks both agree.
        """
        m = self.model
        (l11, l12), (l21, l22) = m.lam1_t
        a1, a2, a3 = m.a_hat[:3]
        W1, W2, W3, W4, W5, W6, W7, W8 = self.W.tolist()
        q1, q2 = float(q[0]), float(q[1])
        w1, w2 = float(qdot[0]), float(qdot[1])
        x1, x2 = float(qd[0]) - q1, float(qd[1]) - q2                     # e1
        le1, le2 = l11 * x1 + l12 * x2, l21 * x1 + l22 * x2
        x3, x4 = float(qd_dot[0]) - w1 + le1, float(qd_dot[1]) - w2 + le2  # s
        c, sn = math.cos(q2), math.sin(q2)
        m11, m12 = a1 + 2 * a2 * c, a3 + a2 * c
        det = m11 * a3 - m12 * m12
        i11, i12, i22 = a3 / det, -m12 / det, m11 / det                     # M^-1
        as2 = a2 * sn
        vs1, vs2 = -as2 * w2 * x3 - as2 * (w1 + w2) * x4, as2 * w1 * x3     # V_m s
        f1, f2 = -le1 + x3, -le2 + x4
        f3, f4 = -(i11 * vs1 + i12 * vs2), -(i12 * vs1 + i22 * vs2)
        # dV/ds = (Phi_x^T W)[2:], u_r = -1/2 R^-1 g_u^T Phi_x^T W = 1/2 R^-1 M^-1 dV/ds
        g3 = 2 * x3 * W4 + x4 * W5 + 2 * x3 * c * W7 + x4 * c * W8
        g4 = x3 * W5 + 2 * x4 * W6 + x3 * c * W8
        p1, p2 = 0.5 * (i11 * g3 + i12 * g4), 0.5 * (i12 * g3 + i22 * g4)
        (r11, r12), (r21, r22) = m.Rinv_t
        u1, u2 = r11 * p1 + r12 * p2, r21 * p1 + r22 * p2
        # model velocity y = f + g_u u_r; sigma = Phi_x y + dPhi/dt
        y1, y2 = f1, f2
        y3, y4 = f3 - (i11 * u1 + i12 * u2), f4 - (i12 * u1 + i22 * u2)
        k = -sn * float(qd_dot[1]) if m.time_term else 0.0
        sigma = (2 * x1 * y1, x2 * y1 + x1 * y2, 2 * x2 * y2, 2 * x3 * y3, x4 * y3 + x3 * y4, 2 * x4 * y4,
                 x3 * x3 * (sn * y2 + k) + 2 * x3 * c * y3,
                 x3 * x4 * (sn * y2 + k) + x4 * c * y3 + x3 * c * y4)
        x = (x1, x2, x3, x4)
        Q = m.Q_t
        xQx = sum(x[i] * Q[i][j] * x[j] for i in range(4) for j in range(4))
        (R11, R12), (R21, R22) = m.R_t
        uRu = u1 * (R11 * u1 + R12 * u2) + u2 * (R21 * u1 + R22 * u2)
        e_h = (sigma[0] * W1 + sigma[1] * W2 + sigma[2] * W3 + sigma[3] * W4 + sigma[4] * W5
               + sigma[5] * W6 + sigma[6] * W7 + sigma[7] * W8 + xQx + uRu)
        u_r = np.array([u1, u2])
        return dict(x=x, c=c, Minv=(i11, i12, i22), u_r=u_r, sigma=sigma, e_h=e_h,
                    descent=x1 * y1 + x2 * y2 + x3 * y3 + x4 * y4,               # x^T (f + g_u u_r)
                    tau=np.array([u1 + float(d_hat[0]) + float(n[0]), u2 + float(d_hat[1]) + float(n[1])]))

    def weight_rate(self, smp):
        """W' of eq. (18) with the modified Levenberg-Marquardt normalisation and W_RB, (8,)."""
        sigma = np.array(smp["sigma"])
        w_dot = (-self.alpha1 * smp["e_h"] / (float(sigma @ sigma) + 1.0) ** 2) * sigma
        if self.robustifying and smp["descent"] > 0:
            # W_RB = 1/2 alpha2 Phi_x g_u R^-1 g_u^T x, g_u R^-1 g_u^T x = (0, 0, M^-1 R^-1 M^-1 s)
            x1, x2, x3, x4 = smp["x"]
            c = smp["c"]
            i11, i12, i22 = smp["Minv"]
            (r11, r12), (r21, r22) = self.model.Rinv_t
            m1, m2 = i11 * x3 + i12 * x4, i12 * x3 + i22 * x4
            v1, v2 = r11 * m1 + r12 * m2, r21 * m1 + r22 * m2
            z3, z4 = i11 * v1 + i12 * v2, i12 * v1 + i22 * v2
            k = 0.5 * self.alpha2
            w_dot += k * np.array([0.0, 0.0, 0.0, 2 * x3 * z3, x4 * z3 + x3 * z4, 2 * x4 * z4,
                                   2 * x3 * c * z3, x4 * c * z3 + x3 * c * z4])
        return w_dot

    def advance(self, smp, h):
        """W_{k+1} = W_k + h W'_k from sample k."""
        self.W = self.W + h * self.weight_rate(smp)
        if not math.isfinite(self.W.sum()):  # NaN/inf propagate into the sum
            raise ArithmeticError(f"critic weights became non-finite: {self.W}")
