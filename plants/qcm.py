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

from dataclasses import dataclass, replace

import numpy as np
from scipy.linalg.lapack import dposv

from dobsim.plants.integrate import rk4

SWIVEL, CONTINUUM = 0, 1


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
        self.identity_perm = bool(np.all(p.perm == np.arange(n)))
        s = self.s
        self.ss = s[:, None] * s[None, :]
        self.sss = self.ss[:, :, None] * s[None, None, :]
        self.m_col = p.m[:, None]
        self.K_diag = np.diag(self.K)

    # --- kinematics (chain order) -----------------------------------------------------
    def _kinematics(self, qc):
        """Chain-order kinematics: (cos phi, sin phi) (n,), joint positions Sx, Sy (n+1,)
        with S[n] the tip, and P_jk = r_j - S_k (zero for k > j) as Px, Py (n, n)."""
        phi = (self.s * qc).cumsum()
        cs, sn = np.cos(phi), np.sin(phi)
        n = self.n
        Sx, Sy = np.zeros(n + 1), np.zeros(n + 1)
        (self.par.l * cs).cumsum(out=Sx[1:])
        (self.par.l * sn).cumsum(out=Sy[1:])
        rx, ry = Sx[:-1] + self.c * cs, Sy[:-1] + self.c * sn
        Px = (rx[:, None] - Sx[None, :-1]) * self.lower
        Py = (ry[:, None] - Sy[None, :-1]) * self.lower
        return cs, sn, Sx, Sy, Px, Py

    def _chain(self, q):
        qc = np.empty(self.n)
        qc[self.perm] = np.asarray(q, dtype=float)
        return qc

    def _coord(self, A, axes):
        """Chain -> coordinate order along the given axes."""
        if self.identity_perm:
            return A
        for ax in axes:
            A = np.take(A, self.perm, axis=ax)
        return A

    # --- model terms, chain order -------------------------------------------------------
    def _MN(self, qc, kin):
        """M = S M_theta S, M_theta = sum_j m_j J_j^T J_j + sum_j I_j a_j a_j^T;
        N = S g sum_j m_j (P_jk)_x + K q (q_ref = 0)."""
        _, _, _, _, Px, Py = kin
        m, s = self.par.m, self.s
        mPx, mPy = m[:, None] * Px, m[:, None] * Py
        Mth = Px.T @ mPx + Py.T @ mPy + self.Mrot
        M = s[:, None] * Mth * s[None, :]
        N = s * self.par.g * mPx.sum(axis=0) + self.K * qc
        return M, N

    def _dMN(self, kin):
        """dM_theta[k,l]/dtheta_r = sum_j m_j (P_{j,max(k,r)} x P_jl + P_{j,max(l,r)} x P_jk),
        dM/dq_r = s_r S dM_theta/dtheta_r S;  dN_k/dq_r = -g s_k s_r sum_j m_j (P_{j,max(k,r)})_y + K_kr.
        Returns dM (n, n, n) [k, l, r] and dN (n, n) [k, r]."""
        _, _, _, _, Px, Py = kin
        m, n = self.par.m, self.n
        Qx = Px[:, self.kr_max].reshape(n, n * n)          # [j, (k, r)] = P_{j, max(k, r)}
        Qy = Py[:, self.kr_max].reshape(n, n * n)
        A = (Qx.T @ (m[:, None] * Py) - Qy.T @ (m[:, None] * Px)).reshape(n, n, n)   # [k, r, l]
        dMth = A.transpose(0, 2, 1) + A.transpose(2, 0, 1)   # [k, l, r]
        dM = dMth * self.sss
        dN = -self.par.g * self.ss * (m @ Qy).reshape(n, n) + self.K_diag
        return dM, dN

    def _coriolis(self, qdc, kin):
        """C(q, q') q' = S sum_j m_j J_j^T alpha_j, alpha_j = -sum_{i<j} l_i w_i^2 u_i - c_j w_j^2 u_j,
        w = cumsum(S q') (the velocity-product part of the COM accelerations)."""
        cs, sn, _, _, Px, Py = kin
        w2 = (self.s * qdc).cumsum() ** 2
        lw, cw = self.par.l * w2, self.c * w2
        lc, ls = lw * cs, lw * sn
        ax = -(lc.cumsum() - lc) - cw * cs
        ay = -(ls.cumsum() - ls) - cw * sn
        m = self.par.m
        # J_j^T alpha_j [k] = (R90 P_jk) . alpha_j = P_jk x alpha_j
        return self.s * ((m * ay) @ Px - (m * ax) @ Py)

    def _tip_jacobian(self, kin):
        """J_tip[:, k] = s_k R90 (S_tip - S_k), shape (2, n)."""
        _, _, Sx, Sy, _, _ = kin
        return np.vstack([-(Sy[-1] - Sy[:-1]) * self.s, (Sx[-1] - Sx[:-1]) * self.s])

    # --- public API, coordinate order ---------------------------------------------------
    def mass_matrix(self, q):
        qc = self._chain(q)
        return self._coord(self._MN(qc, self._kinematics(qc))[0], (0, 1))

    def gravity_stiffness(self, q):
        qc = self._chain(q)
        return self._MN(qc, self._kinematics(qc))[1][self.perm]

    def terms(self, q, derivatives=True):
        """(M, N) or (M, N, dM, dN) at q (coordinate order), sharing one kinematics evaluation."""
        qc = self._chain(q)
        kin = self._kinematics(qc)
        M, N = self._MN(qc, kin)
        if not derivatives:
            return self._coord(M, (0, 1)), N[self.perm]
        dM, dN = self._dMN(kin)
        return self._coord(M, (0, 1)), N[self.perm], self._coord(dM, (0, 1, 2)), self._coord(dN, (0, 1))

    def coriolis(self, q, qd):
        """C(q, q') q' (n,)."""
        qc = self._chain(q)
        return self._coriolis(self._chain(qd), self._kinematics(qc))[self.perm]

    def tip_jacobian(self, q):
        """J_tip (2, n), coordinate order."""
        return self._tip_jacobian(self._kinematics(self._chain(q)))[:, self.perm]

    def tip_position(self, q):
        _, _, Sx, Sy, _, _ = self._kinematics(self._chain(q))
        return np.array([Sx[-1], Sy[-1]])


class QcmPlant:
    """The true robot: state (q, q', tau_act), RK4 with ``substeps`` equal sub-steps per step.

    Friction in q units: D_q = s^2 D_theta, F_c,q = s F_c,theta, v_s,q = v_s,theta / s.
    tau_act(0) equals the first command (set on the first ``step``). The state is kept in chain
    order internally; ``q``, ``qd``, ``tau_act`` and all arguments are in coordinate order.
    """

    def __init__(self, params: QcmParameters, q0=None, qd0=None, substeps=2):
        self.model = QcmModel(params)
        p, n = params, params.n
        if int(substeps) < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps}")
        self.substeps = int(substeps)
        s = p.s
        self.D = s ** 2 * p.D_theta            # chain order
        self.Fc = s * p.Fc_theta
        self.vs = p.vs_theta / s
        self.Ta = p.Ta
        self.perm = p.perm
        mdl = self.model
        self.x = np.concatenate([mdl._chain(np.zeros(n) if q0 is None else _vector(q0, n, "q0")),
                                 mdl._chain(np.zeros(n) if qd0 is None else _vector(qd0, n, "qd0")),
                                 np.zeros(n)])
        self.started = False

    @property
    def q(self):
        return self.x[:self.model.n][self.perm]

    @property
    def qd(self):
        n = self.model.n
        return self.x[n:2 * n][self.perm]

    @property
    def tau_act(self):
        return self.x[2 * self.model.n:][self.perm]

    def _acceleration(self, qc, qdc, tac, F_tip):
        """q'' (chain order) from eq. (1) with friction and tip load tau_ext = J_tip^T F_tip.

        The terms of QcmModel (_MN, _coriolis, _tip_jacobian) fused into one pass: this is the
        inner loop of the co-simulation (8 calls per 1 ms step)."""
        # planar vectors as complex numbers: a.b = Re(conj(a) b), a x b = Im(conj(a) b)
        mdl = self.model
        l, c, s, m = mdl.par.l, mdl.c, mdl.s, mdl.par.m
        u = np.exp(1j * (s * qc).cumsum())                   # body directions u_j
        lu = l * u
        Sc = lu.cumsum()
        S = Sc - lu                                          # joint positions S_j
        P = (S + c * u)[:, None] - S                         # P_jk = r_j - S_k
        P *= mdl.lower
        PH = P.conj().T
        M = ((PH @ (mdl.m_col * P)).real + mdl.Mrot) * mdl.ss
        w2 = (s * qdc).cumsum() ** 2
        lwu = (l * w2) * u
        alpha = lwu - lwu.cumsum() - (c * w2) * u            # alpha_j
        rhs = (tac - mdl.par.g * s * (m @ P).real - mdl.K * qc
               + s * (np.conj(Sc[-1] - S) * complex(F_tip[0], F_tip[1])).imag   # J_tip^T F_tip
               - s * (PH @ (m * alpha)).imag                                   # - C(q, q') q'
               - self.D * qdc - self.Fc * np.tanh(qdc / self.vs))
        _, qdd, info = dposv(M, rhs)   # M is symmetric positive definite
        if info != 0:
            raise ArithmeticError(f"QCM plant mass matrix not positive definite (LAPACK info {info})")
        return qdd

    def acceleration(self, q, qd, tau_act, F_tip):
        """q'' in coordinate order."""
        c = self.model._chain
        return self._acceleration(c(q), c(qd), c(tau_act), np.asarray(F_tip, dtype=float))[self.perm]

    def _rhs(self, x, tauc, F_tip):
        n = self.model.n
        qc, qdc, tac = x[:n], x[n:2 * n], x[2 * n:]
        dx = np.empty(3 * n)
        dx[:n] = qdc
        dx[n:2 * n] = self._acceleration(qc, qdc, tac, F_tip)
        if self.Ta > 0:
            np.subtract(tauc, tac, out=dx[2 * n:])
            dx[2 * n:] /= self.Ta
        else:
            dx[2 * n:] = 0.0
        return dx

    def step(self, tau, F_tip, h):
        """Advance by h [s] with tau (n,) and F_tip (2,) [N] held; returns q (coordinate order)."""
        n = self.model.n
        tauc = self.model._chain(tau)
        F_tip = np.asarray(F_tip, dtype=float)
        x = self.x.copy()
        if not self.started or self.Ta == 0:
            x[2 * n:] = tauc
            self.started = True
        x = rk4(lambda x: self._rhs(x, tauc, F_tip), x, h, self.substeps)
        if not np.all(np.isfinite(x)):
            raise ArithmeticError("QCM plant state became non-finite")
        self.x = x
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


# --- flat parameter lists for the FMU wrappers ---------------------------------------------

MODEL_FIELDS = (  # name, unit, description (chain order unless stated)
    ("kind", "", "per chain joint: 0 swivel drive (q in rad), 1 continuum actuator (q = curvature in 1/m)"),
    ("l", "m", "body length l_j = segment length L_j of a continuum actuator"),
    ("m", "kg", "body mass m_j"),
    ("inertia", "kg.m2", "body inertia I_j about its centre of mass"),
    ("k_theta", "N.m/rad", "bending stiffness per joint in angle units (K = k_theta s^2 in q units)"),
    ("g", "m/s2", "gravity along -y (0: horizontal robot)"),
    ("joint", "", "coordinate i drives chain joint joint[i] (1-based)"),
)
FRICTION_FIELDS = (
    ("D_theta", "N.m.s/rad", "viscous friction per joint, angle units"),
    ("Fc_theta", "N.m", "Coulomb friction per joint, angle units"),
    ("vs_theta", "rad/s", "tanh smoothing velocity of the Coulomb friction, angle units"),
    ("Ta", "s", "actuator lag T_a of tau_act' = (tau - tau_act) / T_a (0: none)"),
)


def parameter_values(p: QcmParameters, friction=True):
    """{name: value} of MODEL_FIELDS (+ FRICTION_FIELDS) for the wrappers' Parameter defaults."""
    vals = {"kind": p.kind.tolist(), "l": p.l.tolist(), "m": p.m.tolist(), "inertia": p.inertia.tolist(),
            "k_theta": p.k_theta.tolist(), "g": float(p.g), "joint": (p.perm + 1).tolist()}
    if friction:
        vals.update(D_theta=p.D_theta.tolist(), Fc_theta=p.Fc_theta.tolist(), vs_theta=float(p.vs_theta),
                    Ta=float(p.Ta))
    return vals


def parameters_from_values(v):
    """QcmParameters from the wrappers' flat values (inverse of parameter_values); a ValueError
    names the offending parameter."""
    joint = np.asarray(v["joint"], dtype=float).ravel()
    n = joint.size
    if np.any(joint != np.round(joint)) or sorted(joint.astype(int).tolist()) != list(range(1, n + 1)):
        raise ValueError(f"joint must be a permutation of 1..{n} (chain joint of each coordinate), got {joint}")
    kind = np.asarray(v["kind"], dtype=float).ravel()
    if not np.all(np.isin(kind, (0.0, 1.0))):
        raise ValueError(f"kind must be 0 (swivel drive) or 1 (continuum actuator) per joint, got {kind}")
    extra = {k: v[k] for k in ("D_theta", "Fc_theta", "vs_theta", "Ta") if k in v}
    if "vs_theta" in extra:
        extra["vs_theta"] = float(extra["vs_theta"])
    if "Ta" in extra:
        extra["Ta"] = float(extra["Ta"])
    return QcmParameters(kind=kind.astype(int), l=v["l"], m=v["m"], inertia=v["inertia"], k_theta=v["k_theta"],
                         g=float(v["g"]), perm=joint.astype(int) - 1, **extra)
