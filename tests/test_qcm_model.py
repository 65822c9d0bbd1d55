"""QCM plant, EKF-DOB, control law, PID-like baseline and references as plain numpy (spec
qcm-ekf-dob.md sections 2-6): closed forms against finite differences, the Christoffel form and
energy conservation; bad parameters; the FMU loop's algorithms against a direct loop."""
import numpy as np
import pytest

from dobsim.controllers.ekf_dob import EkfDob, bench_tuning, paper_tuning
from dobsim.controllers.pid_like import PidLike
from dobsim.controllers.qcm_control import QcmDobControl
from dobsim.plants import qcm
from dobsim.plants import qcm_references as refs

H = 1e-6


def mixed_chain():
    """A generic chain not used by the scenarios: 5 joints, mixed kinds, permuted coordinates."""
    return qcm.QcmParameters(kind=[1, 0, 1, 1, 0], l=[0.1, 0.07, 0.13, 0.09, 0.05],
                             m=[0.4, 0.2, 0.3, 0.25, 0.1], k_theta=[0.5, 0.0, 0.3, 0.2, 0.0], g=9.81,
                             perm=[3, 0, 4, 1, 2], inertia=[1e-3, 2e-4, 5e-4, 3e-4, 1e-4])


CHAINS = {"robot_a": qcm.robot_a(), "robot_b": qcm.robot_b(), "robot_b_nominal": qcm.robot_b_nominal(),
          "mixed": mixed_chain()}


def random_state(p, rng):
    kind = p.kind[p.perm]
    return (rng.normal(size=p.n) * np.where(kind == qcm.CONTINUUM, 4.0, 0.6),
            rng.normal(size=p.n) * np.where(kind == qcm.CONTINUUM, 20.0, 2.0))


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize("name", CHAINS)
def test_closed_form_derivatives_match_central_differences(name):
    p = CHAINS[name]
    mdl, rng = qcm.QcmModel(p), np.random.default_rng(11)
    for _ in range(3):
        q, _ = random_state(p, rng)
        M, N, dM, dN = mdl.terms(q)
        E = np.eye(p.n)
        dM_fd = np.stack([(mdl.mass_matrix(q + H * e) - mdl.mass_matrix(q - H * e)) / (2 * H) for e in E], axis=2)
        dN_fd = np.stack([(mdl.gravity_stiffness(q + H * e) - mdl.gravity_stiffness(q - H * e)) / (2 * H)
                          for e in E], axis=1)
        J_fd = np.stack([(mdl.tip_position(q + H * e) - mdl.tip_position(q - H * e)) / (2 * H) for e in E], axis=1)
        assert rel(dM, dM_fd) < 1e-6
        assert rel(dN, dN_fd) < 1e-6
        assert rel(mdl.tip_jacobian(q), J_fd) < 1e-6
        assert np.allclose(M, M.T) and np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("name", CHAINS)
def test_coriolis_matches_christoffel_form(name):
    p = CHAINS[name]
    mdl, rng = qcm.QcmModel(p), np.random.default_rng(12)
    for _ in range(3):
        q, qd = random_state(p, rng)
        dM = mdl.terms(q)[2]
        # (C q')_k = sum_ij (dM_ki/dq_j - 1/2 dM_ij/dq_k) q'_i q'_j
        christoffel = np.einsum("kij,i,j->k", dM, qd, qd) - 0.5 * np.einsum("ijk,i,j->k", dM, qd, qd)
        assert rel(mdl.coriolis(q, qd), christoffel) < 1e-6


def potential(mdl, q):
    """V = g sum_j m_j r_j,y + 1/2 sum K q^2, from the COM positions (independent of N's formula)."""
    qc = mdl._chain(q)
    phi = np.cumsum(mdl.s * qc)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    S = np.vstack([np.zeros(2), np.cumsum(mdl.par.l[:, None] * u, axis=0)])[:-1]
    r = S + mdl.c[:, None] * u
    return mdl.par.g * mdl.par.m @ r[:, 1] + 0.5 * np.sum(mdl.K * qc ** 2)


@pytest.mark.parametrize("name", ["robot_b", "mixed"])
def test_N_is_the_gradient_of_the_potential(name):
    p = CHAINS[name]
    mdl, rng = qcm.QcmModel(p), np.random.default_rng(13)
    q, _ = random_state(p, rng)
    grad = np.array([(potential(mdl, q + H * e) - potential(mdl, q - H * e)) / (2 * H) for e in np.eye(p.n)])
    assert rel(mdl.gravity_stiffness(q), grad) < 1e-6


@pytest.mark.parametrize("name", ["robot_a", "robot_b", "mixed"])
def test_frictionless_plant_conserves_energy(name):
    """M, C, N together: without friction, lag or load the RK4 plant keeps E = 1/2 q'M q' + V."""
    from dataclasses import replace
    p = replace(CHAINS[name], D_theta=np.zeros(CHAINS[name].n), Fc_theta=np.zeros(CHAINS[name].n), Ta=0.0)
    rng = np.random.default_rng(14)
    q0, qd0 = random_state(p, rng)
    plant = qcm.QcmPlant(p, q0, 0.1 * qd0, substeps=4)
    mdl = plant.model
    energy = lambda: 0.5 * plant.qd @ mdl.mass_matrix(plant.q) @ plant.qd + potential(mdl, plant.q)
    E0 = energy()
    tau = mdl.gravity_stiffness(np.zeros(p.n)) * 0   # no input
    for _ in range(300):
        plant.step(tau, np.zeros(2), 1e-3)
    assert abs(energy() - E0) < 1e-6 * max(abs(E0), 1e-9) + 1e-9


def test_friction_mapping_and_actuator_lag():
    """D_q = s^2 D_theta, Fc_q = s Fc_theta, v_s,q = v_s,theta / s; tau_act(0) = first command."""
    p = qcm.robot_a()
    plant = qcm.QcmPlant(p)
    assert np.allclose(plant.D, 0.12 ** 2 * np.array([0.02, 0.012, 0.008, 0.004]))
    assert np.allclose(plant.Fc, 0.12 * np.array([0.03, 0.02, 0.012, 0.006]))
    assert np.allclose(plant.vs, 0.2 / 0.12)
    tau = np.array([1e-3, 0, 0, 0])
    plant.step(tau, np.zeros(2), 1e-3)
    assert np.allclose(plant.tau_act, tau)          # first command, held: no lag transient
    plant.step(2 * tau, np.zeros(2), 1e-3)
    assert np.allclose(plant.tau_act, tau + tau * (1 - np.exp(-0.1)), rtol=1e-6)   # T_a = 10 ms


def test_robot_b_coordinate_order_and_noise():
    p = qcm.robot_b()
    kind = p.kind[p.perm]
    assert kind.tolist() == [0, 0, 0, 1, 1, 1, 1]          # q = (SD1, SD2, SD3, CA1..CA4)
    assert qcm.noise_sigma(p).tolist() == [2e-4] * 3 + [0.01] * 4
    nom = qcm.robot_b_nominal()
    assert np.allclose(nom.m / p.m, qcm.ROBOT_B_MASS_FACTOR)
    assert np.allclose(nom.k_theta, 1.15 * p.k_theta) and not np.any(nom.Fc_theta)


def test_ekf_jacobian_matches_finite_differences_and_sign_switch():
    """p[:, r] = d a / d q_r (eq. 10-12 with the correct minus sign, A1); the published sign differs."""
    nom = qcm.robot_b_nominal()
    mdl = qcm.QcmModel(nom)
    kind = nom.kind[nom.perm]
    Q, R, P0 = bench_tuning(kind)
    rng = np.random.default_rng(15)
    q, qd = random_state(nom, rng)
    xi, tau = 0.05 * rng.normal(size=7), 0.1 * rng.normal(size=7)

    def accel(qq):
        M, N = mdl.terms(qq, derivatives=False)
        return np.linalg.solve(M, tau + xi - N)

    p_fd = np.stack([(accel(q + H * e) - accel(q - H * e)) / (2 * H) for e in np.eye(7)], axis=1)
    for published, close in ((False, True), (True, False)):
        ekf = EkfDob(mdl, Q, R, P0, 2.0, published_sign=published)
        ekf.commit(np.concatenate([q, qd, xi]), np.diag(P0))
        # F = I + dt A: the q-columns of the q'-rows of (F P F^T) with P = e_r e_r^T give p
        n, dt = 7, ekf.dt
        cols = []
        for r in range(n):
            ekf.P = np.zeros((21, 21))
            ekf.P[r, r] = 1.0
            ekf.Q = np.zeros(21)
            _, Pm = ekf.prior(tau)
            cols.append(Pm[n:2 * n, r] / dt)      # = dt p[:, r] / dt (F P)[q'_rows, r] = dt p_r
        p_ekf = np.stack(cols, axis=1)
        assert (rel(p_ekf, p_fd) < 1e-5) == close


def test_ekf_covariance_stays_symmetric_positive_definite_and_xi_saturates():
    nom = qcm.robot_a_nominal()
    mdl = qcm.QcmModel(nom)
    ekf = EkfDob(mdl, *bench_tuning([1] * 4), c_max=0.2)
    rng = np.random.default_rng(16)
    tau = np.full(4, 5.0)     # a large unexplained input drives xi^ against its bound
    for k in range(400):
        ekf.sample(0.01 * rng.normal(size=4))
        ekf.predict(tau)
    assert np.array_equal(ekf.P, ekf.P.T)
    assert np.linalg.eigvalsh(ekf.P).min() > 0
    assert np.allclose(np.abs(ekf.xi), 0.2)


def test_minimum_jerk_reference_derivatives_and_steps():
    W, t0, t1 = refs.S2_WAYPOINTS, refs.S2_T0, refs.S2_T1
    for t in (1.3, 2.2, 3.9, 17.2):
        q = lambda tt: refs.reference(tt, W, t0, t1)[0]
        _, qd, qdd = refs.reference(t, W, t0, t1)
        assert rel(qd, (q(t + 1e-5) - q(t - 1e-5)) / 2e-5) < 1e-6
        assert rel(qdd, (q(t + 1e-4) - 2 * q(t) + q(t - 1e-4)) / 1e-8) < 1e-4
    assert np.allclose(refs.reference(4.0, W, t0, t1)[0], W[1])
    assert np.allclose(refs.reference(5.0, W, t0, t1)[0], W[1])
    assert np.allclose(refs.reference(2.5, W, t0, t1)[0], 0.5 * np.add(W[0], W[1]))
    S = refs.S1_WAYPOINTS
    assert np.allclose(refs.reference(0.999, S, refs.S1_TIMES, refs.S1_TIMES, refs.STEPS)[0], S[0])
    assert np.allclose(refs.reference(9.0, S, refs.S1_TIMES, refs.S1_TIMES, refs.STEPS)[0], S[2])


@pytest.mark.parametrize("make, match", [
    (lambda: qcm.QcmParameters(kind=[1, 2], l=[0.1, 0.1], m=[1, 1], k_theta=[0, 0]), "kind"),
    (lambda: qcm.QcmParameters(kind=[1, 1], l=[0.1, -0.1], m=[1, 1], k_theta=[0, 0]), "l must be > 0"),
    (lambda: qcm.QcmParameters(kind=[1, 1], l=[0.1, 0.1], m=[1, 1, 1], k_theta=[0, 0]), "m must have 2"),
    (lambda: qcm.QcmParameters(kind=[1, 1], l=[0.1, 0.1], m=[1, 1], k_theta=[0, 0], perm=[0, 0]), "perm"),
    (lambda: qcm.parameters_from_values({**qcm.parameter_values(qcm.robot_a()), "joint": [1, 2, 2, 4]}), "joint"),
    (lambda: EkfDob(qcm.QcmModel(qcm.robot_a_nominal()), np.ones(12), np.zeros(4), np.ones(12), 0.2), "R must"),
    (lambda: EkfDob(qcm.QcmModel(qcm.robot_a_nominal()), np.ones(11), np.ones(4), np.ones(12), 0.2), "Q must"),
    (lambda: EkfDob(qcm.QcmModel(qcm.robot_a_nominal()), np.ones(12), np.ones(4), np.ones(12), -1), "c_max"),
    (lambda: QcmDobControl(qcm.QcmModel(qcm.robot_a_nominal()), KP=[1, 2]), "KP"),
    (lambda: PidLike(qcm.QcmModel(qcm.robot_a_nominal()), Tf=0), "Tf"),
    (lambda: refs.check_moves([[0], [1]], [1, 2], [2, 3], 1), "waypoints"),
    (lambda: refs.check_moves([[0], [1], [2]], [1, 2], [3, 4], 1), "minimum-jerk"),
    (lambda: paper_tuning(5), "n = 4 or 7"),
])
def test_bad_parameters_raise_naming_them(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_ekf_update_is_the_joseph_form():
    """P = (I - KH) P^- (I - KH)^T + K R K^T, K = P^- H^T (H P^- H^T + R)^-1, H = (I 0 0) (eq. 15)."""
    nom = qcm.robot_b_nominal()
    ekf = EkfDob(qcm.QcmModel(nom), *bench_tuning(nom.kind[nom.perm]), c_max=1e9)
    rng = np.random.default_rng(17)
    A = rng.normal(size=(21, 21))
    Pm, xm, y = A @ A.T, rng.normal(size=21), rng.normal(size=7)
    x, P = ekf.update(xm, Pm, y)
    Hm = np.eye(7, 21)
    K = Pm @ Hm.T @ np.linalg.inv(Hm @ Pm @ Hm.T + np.diag(ekf.R))
    IKH = np.eye(21) - K @ Hm
    assert rel(P, IKH @ Pm @ IKH.T + K @ np.diag(ekf.R) @ K.T) < 1e-12
    assert rel(x, xm + K @ (y - xm[:7])) < 1e-12
