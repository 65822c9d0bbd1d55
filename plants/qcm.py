"""Quasi continuum manipulator (QCM) stand-in plants, spec qcm-ekf-dob.md section 3.

Planar serial chain, one lumped rigid body per DOF (Müller, Veil, Sawodny, IFAC 2020, eq. (1)):

    M(q) q'' + C(q, q') q' + N(q) + D q' + F_c tanh(q'/v_s) = tau_act + tau_ext(t, q)
    T_a tau_act' = tau - tau_act                                   (actuator lag)

Joint i of the chain rotates body i by theta_i = s_i q_i with s_i = 1 for a swivel drive
(q in rad) and s_i = L_i = l_i for a continuum actuator (q the curvature in 1/m, theta = kappa L).
Generalised forces are in N.m per unit of q (N.m for swivel drives, N.m.m for curvatures).

Coordinates may be ordered differently from the chain: coordinate i drives chain joint perm[i]
(robot B: q = (SD1, SD2, SD3, CA1..CA4), perm = (0, 2, 4, 1, 3, 5, 6)). All public methods take
and return arrays in coordinate order; the kinematics run in chain order.

The same class gives the controller's nominal model: ``QcmModel(nominal_parameters(...))`` with
the nominal mass factors, no friction, no Coriolis (the controller only ever evaluates M, N and
their derivatives). ``QcmPlant`` adds the true robot's friction, Coriolis, lag and tip load.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

SWIVEL, CONTINUUM = 0, 1


def _cross(a, b):
    """2-D cross product a x b = a_x b_y - a_y b_x over the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass(frozen=True)
class QcmParameters:
    """Geometry and dynamics of a QCM, all arrays in CHAIN order (length n).

    kind: SWIVEL (0) or CONTINUUM (1) per joint; l [m] body length (= segment length L of a
    continuum actuator); m [kg] mass; inertia [kg m^2] about the COM (default m l^2 / 12);
    k_theta [N m/rad] bending stiffness (K in q units = k_theta s^2); g [m/s^2] along -y;
    perm: coordinate i -> chain joint perm[i]. Friction in joint-angle units: D_theta
    [N m s/rad], Fc_theta [N m], vs_theta [rad/s]; Ta [s] actuator lag.
    """
    kind: np.ndarray
    l: np.ndarray
    m: np.ndarray
    k_theta: np.ndarray
    g: float = 0.0
    inertia: np.ndarray | None = None
    perm: np.ndarray | None = None
    D_theta: np.ndarray | None = None
    Fc_theta: np.ndarray | None = None
    vs_theta: float = 0.2
    Ta: float = 0.0

    def __post_init__(self):
        n = len(np.atleast_1d(self.kind))
        arr = lambda v, name, default=0.0: _vector(default if v is None else v, n, name)
        object.__setattr__(self, "kind", arr(self.kind, "kind"))
        if not np.all(np.isin(self.kind, (SWIVEL, CONTINUUM))):
            raise ValueError(f"kind must be 0 (swivel drive) or 1 (continuum actuator), got {self.kind}")
        for name in ("l", "m"):
            v = arr(getattr(self, name), name)
            if np.any(v <= 0):
                raise ValueError(f"{name} must be > 0 for every segment, got {v}")
            object.__setattr__(self, name, v)
        inertia = self.m * self.l ** 2 / 12.0 if self.inertia is None else arr(self.inertia, "inertia")
        object.__setattr__(self, "inertia", inertia)
        for name in ("k_theta", "D_theta", "Fc_theta"):
            v = arr(getattr(self, name), name)
            if np.any(v < 0):
                raise ValueError(f"{name} must be >= 0, got {v}")
            object.__setattr__(self, name, v)
        perm = np.arange(n) if self.perm is None else np.asarray(self.perm, dtype=int).ravel()
        if sorted(perm.tolist()) != list(range(n)):
            raise ValueError(f"perm must be a permutation of 0..{n - 1}, got {perm}")
        object.__setattr__(self, "perm", perm)
        if self.vs_theta <= 0:
            raise ValueError(f"vs_theta must be > 0, got {self.vs_theta}")
        if self.Ta < 0:
            raise ValueError(f"actuator lag Ta must be >= 0, got {self.Ta}")

    @property
    def n(self):
        return len(self.kind)

    @property
    def s(self):
        """theta = s q per chain joint: 1 (swivel) or l (continuum)."""
        return np.where(self.kind == CONTINUUM, self.l, 1.0)


def _vector(v, n, name):
    v = np.asarray(v, dtype=float)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,):
        raise ValueError(f"{name} must have {n} entries (one per segment), got shape {v.shape}")
    return v.copy()


def nominal_parameters(true, mass_factor, stiffness_factor=1.15, g=None):
    """The controller's nominal model (spec 3.1/3.2): masses and inertias scaled per segment
    (chain order), stiffness scaled, no friction, no lag; gravity as the truth unless given."""
    f = _vector(mass_factor, true.n, "mass_factor")
    return replace(true, m=true.m * f, inertia=true.inertia * f, k_theta=true.k_theta * stiffness_factor,
                   g=true.g if g is None else g, D_theta=np.zeros(true.n), Fc_theta=np.zeros(true.n), Ta=0.0)


class QcmModel:
    """Closed-form M(q), N(q), dM/dq, dN/dq, C(q,q')q' and the tip Jacobian (spec section 3).

    Shapes: q, qd (n,); M (n, n); dM (n, n, n) with dM[:, :, r] = dM/dq_r; N (n,);
    dN (n, n) with dN[k, r] = dN_k/dq_r; J_tip (2, n).
    """

    def __init__(self, params: QcmParameters):
        self.par = params
        p = params
        self.n = p.n
        self.s = p.s
        self.c = p.l / 2.0
        self.K = p.k_theta * self.s ** 2          # stiffness in q units (chain order)
        n = self.n
        self.lower = np.tril(np.ones((n, n)))     # [j, k] = 1 for k <= j (a_j of spec)
        self.Mrot = (self.lower.T * p.inertia) @ self.lower   # sum_j I_j a_j a_j^T
        k, r = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        self.kr_max = np.maximum(k, r)            # max(k, r) index grid
        self.perm = p.perm

    # --- kinematics (chain order) -----------------------------------------------------
    def _kinematics(self, q_chain):
        """u (n, 2) body directions, S (n+1, 2) joint positions (S[n] = tip), P (n, n, 2)."""
        p = self.par
        phi = np.cumsum(self.s * q_chain)
        u = np.stack([np.cos(phi), np.sin(phi)], axis=1)
        S = np.vstack([np.zeros(2), np.cumsum(p.l[:, None] * u, axis=0)])
        r = S[:-1] + self.c[:, None] * u
        P = (r[:, None, :] - S[None, :-1, :]) * self.lower[:, :, None]   # P[j, k] = r_j - S_k, k <= j
        return u, S, P

    def _chain(self, q):
        qc = np.empty(self.n)
        qc[self.perm] = np.asarray(q, dtype=float)
        return qc

    def _coord(self, A, axes):
        """Chain -> coordinate order along the given axes."""
        for ax in axes:
            A = np.take(A, self.perm, axis=ax)
        return A

    # --- model terms --------------------------------------------------------------------
    def mass_matrix(self, q):
        """M(q) = S M_theta S, M_theta = sum_j m_j J_j^T J_j + sum_j I_j a_j a_j^T."""
        _, _, P = self._kinematics(self._chain(q))
        Mth = np.einsum("j,jka,jla->kl", self.par.m, P, P) + self.Mrot
        return self._coord(self.s[:, None] * Mth * self.s[None, :], (0, 1))

    def gravity_stiffness(self, q):
        """N(q) = S g sum_j m_j (P_jk)_x + K q (q_ref = 0)."""
        qc = self._chain(q)
        _, _, P = self._kinematics(qc)
        N = self.s * self.par.g * np.einsum("j,jk->k", self.par.m, P[:, :, 0]) + self.K * qc
        return N[self.perm]

    def terms(self, q, derivatives=True):
        """(M, N) or (M, N, dM, dN) at q, sharing one kinematics evaluation.

        dM_theta[k,l]/dtheta_r = sum_j m_j (P_{j,max(k,r)} x P_jl + P_{j,max(l,r)} x P_jk),
        dM/dq_r = s_r S dM_theta/dtheta_r S;
        dN_k/dq_r = -g s_k s_r sum_j m_j (P_{j,max(k,r)})_y + K_kr.
        """
        qc = self._chain(q)
        _, _, P = self._kinematics(qc)
        m, s, g = self.par.m, self.s, self.par.g
        Mth = np.einsum("j,jka,jla->kl", m, P, P) + self.Mrot
        M = s[:, None] * Mth * s[None, :]
        N = s * g * (m @ P[:, :, 0]) + self.K * qc
        if not derivatives:
            return self._coord(M, (0, 1)), N[self.perm]
        Pmax = P[:, self.kr_max]                          # (j, k, r, 2) = P_{j, max(k, r)}
        # A[k, r, l] = sum_j m_j P_{j,max(k,r)} x P_{j,l}
        A = (np.einsum("j,jkr,jl->krl", m, Pmax[..., 0], P[..., 1])
             - np.einsum("j,jkr,jl->krl", m, Pmax[..., 1], P[..., 0]))
        dMth = A.transpose(0, 2, 1) + A.transpose(2, 0, 1)   # [k, l, r]
        dM = dMth * (s[:, None, None] * s[None, :, None] * s[None, None, :])
        dN = -g * s[:, None] * s[None, :] * np.einsum("j,jkr->kr", m, Pmax[..., 1]) + np.diag(self.K)
        return (self._coord(M, (0, 1)), N[self.perm], self._coord(dM, (0, 1, 2)), self._coord(dN, (0, 1)))

    def coriolis(self, q, qd):
        """C(q, q') q' = S sum_j m_j J_j^T alpha_j, alpha_j = -sum_{i<j} l_i w_i^2 u_i - c_j w_j^2 u_j,
        w = cumsum(S q') (the velocity-product part of the COM accelerations)."""
        qc, qdc = self._chain(q), self._chain(qd)
        u, _, P = self._kinematics(qc)
        w2 = np.cumsum(self.s * qdc) ** 2
        lw = (self.par.l * w2)[:, None] * u
        alpha = -(np.cumsum(lw, axis=0) - lw) - (self.c * w2)[:, None] * u
        # J_j^T alpha_j [k] = (R90 P_jk) . alpha_j = P_jk x alpha_j
        Cqd = self.s * np.einsum("j,jk->k", self.par.m, _cross(P, alpha[:, None, :]))
        return Cqd[self.perm]

    def tip_jacobian(self, q):
        """J_tip[:, k] = s_k R90 (S_tip - S_k), coordinate order, shape (2, n)."""
        _, S, _ = self._kinematics(self._chain(q))
        d = S[-1] - S[:-1]
        J = self.s * np.stack([-d[:, 1], d[:, 0]])
        return J[:, self.perm]

    def tip_position(self, q):
        return self._kinematics(self._chain(q))[1][-1]


class QcmPlant:
    """The true robot: state (q, q', tau_act), RK4 with ``substeps`` equal sub-steps per step.

    Friction in q units: D_q = s^2 D_theta, F_c,q = s F_c,theta, v_s,q = v_s,theta / s.
    tau_act(0) equals the first command (set on the first ``step``).
    """

    def __init__(self, params: QcmParameters, q0=None, qd0=None, substeps=2):
        self.model = QcmModel(params)
        p, n = params, params.n
        if int(substeps) < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps}")
        self.substeps = int(substeps)
        s = p.s
        self.D = (s ** 2 * p.D_theta)[p.perm]
        self.Fc = (s * p.Fc_theta)[p.perm]
        self.vs = (p.vs_theta / s)[p.perm]
        self.Ta = p.Ta
        self.q = np.zeros(n) if q0 is None else _vector(q0, n, "q0")
        self.qd = np.zeros(n) if qd0 is None else _vector(qd0, n, "qd0")
        self.tau_act = np.zeros(n)
        self.started = False

    def acceleration(self, q, qd, tau_act, F_tip):
        """q'' from eq. (1) with friction and tip load tau_ext = J_tip^T F_tip."""
        mdl = self.model
        M, N = mdl.terms(q, derivatives=False)
        rhs = (tau_act + mdl.tip_jacobian(q).T @ F_tip - mdl.coriolis(q, qd) - N
               - self.D * qd - self.Fc * np.tanh(qd / self.vs))
        return np.linalg.solve(M, rhs)

    def _rhs(self, x, tau, F_tip):
        n = self.model.n
        q, qd, ta = x[:n], x[n:2 * n], x[2 * n:]
        dta = (tau - ta) / self.Ta if self.Ta > 0 else np.zeros(n)
        return np.concatenate([qd, self.acceleration(q, qd, ta, F_tip), dta])

    def step(self, tau, F_tip, h):
        """Advance by h [s] with tau (n,) and F_tip (2,) [N] held."""
        tau = np.asarray(tau, dtype=float)
        F_tip = np.asarray(F_tip, dtype=float)
        if not self.started or self.Ta == 0:
            self.tau_act = tau.copy()
            self.started = True
        x = np.concatenate([self.q, self.qd, self.tau_act])
        dt = h / self.substeps
        for _ in range(self.substeps):
            k1 = self._rhs(x, tau, F_tip)
            k2 = self._rhs(x + 0.5 * dt * k1, tau, F_tip)
            k3 = self._rhs(x + 0.5 * dt * k2, tau, F_tip)
            k4 = self._rhs(x + dt * k3, tau, F_tip)
            x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(x)):
            raise ArithmeticError("QCM plant state became non-finite")
        n = self.model.n
        self.q, self.qd, self.tau_act = x[:n], x[n:2 * n], x[2 * n:]
        return self.q


# --- the two benchmark robots (spec 3.1, 3.2) ---------------------------------------------

def robot_a(Ta=0.010):
    """Robot A: SCARA-like QCM, 4 continuum segments, horizontal (g = 0)."""
    return QcmParameters(kind=[CONTINUUM] * 4, l=[0.12] * 4, m=[0.35, 0.30, 0.25, 0.20],
                         k_theta=[0.50, 0.30, 0.15, 0.08], g=0.0,
                         Fc_theta=[0.03, 0.02, 0.012, 0.006], D_theta=[0.02, 0.012, 0.008, 0.004],
                         vs_theta=0.2, Ta=Ta)


ROBOT_A_MASS_FACTOR = (0.75, 1.20, 0.80, 1.30)


def robot_a_nominal():
    return nominal_parameters(robot_a(), ROBOT_A_MASS_FACTOR, 1.15, g=0.0)


ROBOT_B_PERM = (0, 2, 4, 1, 3, 5, 6)
ROBOT_B_KIND = (SWIVEL, CONTINUUM, SWIVEL, CONTINUUM, SWIVEL, CONTINUUM, CONTINUUM)  # chain order
ROBOT_B_MASS_FACTOR = (1.25, 0.80, 0.75, 1.20, 1.30, 0.80, 1.20)


def robot_b(Ta=0.010):
    """Robot B: Bionic-Soft-Arm stand-in, chain SD1 CA1 SD2 CA2 SD3 CA3 CA4, vertical (g = 9.81)."""
    kind = np.array(ROBOT_B_KIND)
    return QcmParameters(kind=kind, l=[0.10, 0.12, 0.08, 0.12, 0.08, 0.11, 0.10],
                         m=[0.50, 0.35, 0.40, 0.30, 0.30, 0.22, 0.18],
                         k_theta=[0, 0.60, 0, 0.40, 0, 0.25, 0.15], g=9.81, perm=ROBOT_B_PERM,
                         Fc_theta=np.where(kind == SWIVEL, 0.08, 0.012),
                         D_theta=np.where(kind == SWIVEL, 0.03, 0.006), vs_theta=0.2, Ta=Ta)


def robot_b_nominal():
    return nominal_parameters(robot_b(), ROBOT_B_MASS_FACTOR, 1.15)


def noise_sigma(params):
    """Measurement noise std per coordinate: 0.01 1/m (curvature), 2e-4 rad (swivel angle)."""
    kind = params.kind[params.perm]
    return np.where(kind == CONTINUUM, 0.01, 2e-4)
