"""OADP paper (spec oadp-dob-2dof-arm.md): the numpy parts — basis, closed-form optimum, HJB,
plant properties, observer dynamics, bad input. Fast (no FMUs)."""
import numpy as np
import pytest

from dobsim.controllers.ac2nn import AC2NN
from dobsim.controllers.nonlinear_dob import NonlinearDOB
from dobsim.controllers.oadp import (LAMBDA1, OADP, P_OPT, Q_COST, R_COST, W_STAR, CriticModel, basis,
                              basis_jacobian, basis_time_derivative, error_state, initial_weights)
from dobsim.plants.oadp_signals import harmonic_reference, probing_beta, probing_signal
from dobsim.plants.planar_arm2 import A_NOMINAL, PlanarArm2, coriolis, inertia, lumped_disturbance
from dobsim.studies.oadp.direct import simulate_direct
from dobsim.studies.oadp.metrics import convergence_times

RNG = np.random.default_rng(2021)


def random_point():
    return RNG.normal(size=4), RNG.uniform(-np.pi, np.pi), RNG.normal()


def test_q_satisfies_the_three_hjb_identities_of_section_3():
    Q, P, lam, R = (np.array(m) for m in (Q_COST, P_OPT, LAMBDA1, R_COST))
    np.testing.assert_allclose(Q[:2, :2], P @ lam + lam @ P, atol=1e-12)
    np.testing.assert_allclose(Q[:2, 2:], -P, atol=1e-12)
    np.testing.assert_allclose(Q[2:, 2:], np.linalg.inv(R), atol=1e-12)
    np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(Q)), [1.71, 3.98, 40.22, 42.09], atol=5e-3)


def test_basis_at_w_star_is_the_closed_form_value_function():
    for _ in range(20):
        x, q2, _ = random_point()
        M = inertia(np.array([0.3, q2]))
        v_star = x[:2] @ np.array(P_OPT) @ x[:2] + x[2:] @ M @ x[2:]
        assert np.isclose(np.array(W_STAR) @ basis(x, q2), v_star, rtol=1e-13)


def test_basis_jacobian_and_time_term_match_finite_differences():
    eps = 1e-6
    for _ in range(10):
        x, qd2, qd2_dot = random_point()
        q2 = qd2 - x[1]
        J = basis_jacobian(x, q2)
        for j in range(4):
            dx = np.zeros(4)
            dx[j] = eps
            # q2 = q_d2 - x2 moves with x2
            fd = (basis(x + dx, qd2 - (x + dx)[1]) - basis(x - dx, qd2 - (x - dx)[1])) / (2 * eps)
            np.testing.assert_allclose(J[:, j], fd, atol=1e-7)
        dt = eps
        fd_t = (basis(x, qd2 + qd2_dot * dt - x[1]) - basis(x, qd2 - qd2_dot * dt - x[1])) / (2 * dt)
        np.testing.assert_allclose(basis_time_derivative(x, q2, qd2_dot), fd_t, atol=1e-7)


def test_critic_model_fast_path_matches_the_plain_formulas():
    m = CriticModel()
    lam = np.array(LAMBDA1)
    for _ in range(10):
        q, qdot, qd, qd_dot = (RNG.normal(size=2) for _ in range(4))
        ev = m.evaluate(q, qdot, qd, qd_dot)
        e1, s = error_state(q, qdot, qd, qd_dot)
        M, V = inertia(q), coriolis(q, qdot)
        np.testing.assert_allclose(ev["x"], np.concatenate([e1, s]), atol=1e-14)
        np.testing.assert_allclose(ev["f"], np.concatenate([-lam @ e1 + s, -np.linalg.solve(M, V @ s)]), atol=1e-12)
        np.testing.assert_allclose(ev["g_u"][2:], -np.linalg.inv(M), atol=1e-12)
        np.testing.assert_allclose(ev["Phi_x"], basis_jacobian(ev["x"], q[1]), atol=1e-14)


@pytest.mark.parametrize("time_term", [True, False])
def test_oadp_sample_equals_the_matrix_form_of_eqs_18_19(time_term):
    """OADP.evaluate / weight_rate (plain floats) against CriticModel's matrix formulas."""
    Q = np.array(Q_COST) + 0.3 * np.eye(4)     # a general Q and R, not just the paper's
    R = np.array([[0.3, 0.05], [0.05, 0.2]])
    m = CriticModel(Q=Q, R=R, time_term=time_term)
    ctrl = OADP(RNG.normal(size=8), alpha1=800.0, alpha2=0.5, model=m)
    rb_seen = set()
    for _ in range(40):
        q, qdot, qd, qd_dot, d_hat, n = (RNG.normal(size=2) for _ in range(6))
        smp = ctrl.evaluate(q, qdot, qd, qd_dot, d_hat, n)
        ev = m.evaluate(q, qdot, qd, qd_dot)
        u_r = m.policy(ev, ctrl.W)
        sigma, e_h = m.residual(ev, ctrl.W, u_r)
        np.testing.assert_allclose(smp["u_r"], u_r, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(smp["tau"], u_r + d_hat + n, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(smp["sigma"], sigma, rtol=1e-12, atol=1e-12)
        assert np.isclose(smp["e_h"], e_h, rtol=1e-12, atol=1e-12)
        x = ev["x"]
        w_dot = -800.0 * sigma * e_h / (sigma @ sigma + 1) ** 2
        rb = x @ (ev["f"] + ev["g_u"] @ u_r) > 0
        rb_seen.add(bool(rb))
        if rb:
            w_dot = w_dot + 0.25 * ev["Phi_x"] @ ev["g_u"] @ m.Rinv @ ev["g_u"].T @ x
        np.testing.assert_allclose(ctrl.weight_rate(smp), w_dot, rtol=1e-11, atol=1e-11)
    assert rb_seen == {True, False}     # both branches of the W_RB switch were exercised


def test_optimal_policy_is_4s():
    m = CriticModel()
    ev = m.evaluate(*(RNG.normal(size=2) for _ in range(4)))
    np.testing.assert_allclose(m.policy(ev, np.array(W_STAR)), 4 * ev["x"][2:], rtol=1e-12)


def test_mdot_minus_2vm_is_skew_symmetric():
    for _ in range(10):
        q, qdot = RNG.normal(size=2), RNG.normal(size=2)
        eps = 1e-6
        Mdot = (inertia(q + eps * qdot) - inertia(q - eps * qdot)) / (2 * eps)
        N = Mdot - 2 * coriolis(q, qdot)
        np.testing.assert_allclose(N + N.T, 0, atol=1e-8)


def test_hjb_residual_vanishes_along_a_trajectory_at_w_star():
    """Acceptance (2): V = W*^T Phi satisfies the HJB along a real (probed) closed-loop trajectory."""
    r = simulate_direct(stop=3.0, W0=W_STAR, alpha1=0.0, alpha2=0.0)
    x_norm2 = np.sum((r["qd"] - r["q"]) ** 2, axis=1) + 1.0
    # e_H is a sum of terms of size ~|x|^2 * 40: relative to that, it is rounding only
    assert np.max(np.abs(r["e_H"][:, 0]) / (40 * x_norm2)) < 1e-12
    assert np.max(np.abs(r["e_H"])) < 1e-9
    # ...and it is not zero for other weights (the test can fail)
    r2 = simulate_direct(stop=0.2, W0=np.array(W_STAR) * 1.1, alpha1=0.0, alpha2=0.0)
    assert np.max(np.abs(r2["e_H"])) > 1e-2


def test_hjb_residual_needs_the_time_term():
    r = simulate_direct(stop=1.0, W0=W_STAR, alpha1=0.0, alpha2=0.0, time_term=False)
    assert np.max(np.abs(r["e_H"])) > 1e-3


def test_plant_rk4_conserves_mechanical_energy_without_input():
    """tau = 0, F = 0, d0 = 0: 1/2 q'^T M q' + U(q), U = a4 sin q1 + a5 sin(q1 + q2) (G = dU/dq), is constant."""
    a = A_NOMINAL
    arm = PlanarArm2(q0=(0.3, 1.0), qdot0=(1.0, -0.5))

    def energy():
        q, w = arm.q, arm.qdot
        return 0.5 * w @ inertia(q) @ w + a[3] * np.sin(q[0]) + a[4] * np.sin(q[0] + q[1])

    E0 = energy()
    for _ in range(3000):
        arm.step((0.0, 0.0), (0.0, 0.0), 1e-3)
    assert abs(energy() - E0) < 1e-8 * abs(E0)
    assert np.abs(arm.q - (0.3, 1.0)).max() > 0.1   # it did move


def test_lumped_disturbance_is_what_the_error_dynamics_see():
    """M s' = -V_m s - tau + d (eq. 3-4) along a plant step, with d from lumped_disturbance."""
    arm = PlanarArm2(q0=(0.4, 1.9), qdot0=(0.3, -0.2), with_friction=True)
    ref = dict(offset=(0, 0), amplitude=(3, 3), omega=(0.1, 0.1), phase=(0, np.pi / 2))
    t, h = 2.0, 1e-6
    tau, d0 = np.array([3.0, -1.0]), np.array([0.2, 0.1])
    q, qd_ = arm.q, arm.qdot
    r0 = harmonic_reference(t, **ref)
    _, s0 = error_state(q, qd_, r0[0], r0[1])
    d = lumped_disturbance(q, qd_, r0[0], r0[1], r0[2], d0, LAMBDA1, with_friction=True)
    arm.step(tau, d0, h)
    r1 = harmonic_reference(t + h, **ref)
    _, s1 = error_state(arm.q, arm.qdot, r1[0], r1[1])
    lhs = inertia(q) @ (s1 - s0) / h
    rhs = -coriolis(q, qd_) @ s0 - tau + d
    np.testing.assert_allclose(lhs, rhs, rtol=1e-4, atol=1e-4)   # forward difference, h = 1e-6 s


def test_observer_is_first_order_in_the_disturbance():
    """d_hat' = k_d (d - d_hat): with the loop closed, d_tilde after 0.1 s is small against d."""
    r = simulate_direct(stop=0.5, W0=W_STAR, alpha1=0.0, alpha2=0.0, amplitude=0.0)
    d = lumped_disturbance(r["q"], r["qdot"], r["qd"], r["qd_dot"], r["qd_ddot"], r["d0"], LAMBDA1)
    assert np.allclose(r["d_hat"][0], 0.0)          # eta(0) = -rho(x(0))
    assert np.abs(d[0]).max() > 10                   # large initial lumped disturbance
    late = r["time"] > 0.1
    assert np.abs(d - r["d_hat"])[late].max() < 0.05 * np.abs(d).max()


def test_initial_weights_are_seeded_uniform():
    np.testing.assert_array_equal(initial_weights(7), np.random.default_rng(7).uniform(0, 1, 8))
    assert not np.array_equal(initial_weights(7), initial_weights(8))


def test_probing_signal_scalar_and_vector_paths_agree():
    t = np.linspace(0, 50, 101)
    v = probing_signal(t, 10.0)
    for i in (0, 37, 100):
        np.testing.assert_allclose(probing_signal(t[i], 10.0), v[:, i], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(v[1], 10 * probing_beta(1.3 * t + 2), rtol=1e-13)


def test_convergence_time_metric():
    t = np.linspace(0, 200, 2001)
    W = np.column_stack([np.where(t < 50, 0.0, 1.0)] * 8)
    assert np.allclose(convergence_times(t, W, 200.0), 50.0)


@pytest.mark.parametrize("make, word", [
    (lambda: PlanarArm2(a=(1, 1, 1, 1)), "a"),
    (lambda: PlanarArm2(a=(1, 2, 1, 9.81, 9.81)), "positive definite"),
    (lambda: PlanarArm2(substeps=0), "substeps"),
    (lambda: NonlinearDOB(kd=-1.0), "kd"),
    (lambda: OADP(np.zeros(7)), "W0"),
    (lambda: OADP(np.zeros(8), alpha1=-1.0), "alpha1"),
    (lambda: AC2NN(np.zeros(8), alpha_a=-1.0), "alpha_a"),
    (lambda: CriticModel(Q=-np.eye(4)), "Q"),
    (lambda: CriticModel(R=np.zeros((2, 2))), "R"),
    (lambda: CriticModel(lam1=np.eye(3)), "lam1"),
])
def test_bad_parameters_are_refused_by_name(make, word):
    with pytest.raises(ValueError, match=word):
        make()
