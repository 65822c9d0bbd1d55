"""Paper 001 (flexible joint, DO-based finite-time SMC): the algorithm in pure numpy (no FMI).
Numbers from docs/papers/flexjoint.md (our reading of the paper)."""
import math

import numpy as np
import pytest

from dobsim.controllers.smc_do import (DisturbanceObserver, SampledSmcDo, SmcDo, case2_controller,
                                flexjoint_controller, observer_gains, sat, surface_gains)
from dobsim.plants.flexible_joint import FlexibleJoint
from dobsim.plants.strict_feedback2 import StrictFeedback2
from dobsim.studies.flexjoint import direct, metrics


def test_gains_from_poles():
    assert observer_gains([50, 50, 50]) == pytest.approx([150, 7500, 125000])
    assert surface_gains([5, 5, 5]) == pytest.approx([125, 75, 15])          # (c1, c2, c3)
    assert surface_gains([2, 2, 2])[0] == pytest.approx(8)                    # c1 = p^3
    assert observer_gains([25, 75]) == pytest.approx([100, 1875])             # the paper's 2nd set
    # the paper's (100, 20): poles -0.2 and -99.8 (spec C2)
    poles = np.sort(-DisturbanceObserver([100, 20]).poles().real)
    assert poles == pytest.approx([0.2004, 99.7996], abs=1e-3)


@pytest.mark.parametrize("poles", [[], [50, -1], [50, float("nan")]])
def test_bad_poles_are_refused(poles):
    with pytest.raises(ValueError, match="poles must be"):
        observer_gains(poles)


def test_non_hurwitz_observer_gains_are_refused():
    with pytest.raises(ValueError, match=r"l2: observer gains \[-1.0, 5.0\] do not make D Hurwitz"):
        DisturbanceObserver([-1.0, 5.0], "l2")


def test_sat_boundary_layer():
    assert sat(0.02, 0.05) == pytest.approx(0.4) and sat(-0.2, 0.05) == -1.0 and sat(1.5, 0.05) == 1.0


@pytest.mark.parametrize("r", [1, 2, 3, 4])
def test_observer_tracks_polynomial_disturbances_at_second_order(r):
    """e' = D e + E d^(r): a disturbance polynomial of degree r-1 is estimated with all its derivatives
    once the transient has died out; the only error left is the sampling of x_i (first-order hold
    between exact samples), which falls as h^2."""
    coef = [0.7, -0.3, 0.2, 0.05][:r]                        # d(t) = sum coef_k t^k
    d = np.polynomial.Polynomial(coef)
    f = np.polynomial.Polynomial([1.0, 2.0])                 # known part of x_i'
    x = (d + f).integ()                                      # x_i' = f + d, x_i(0) = 0
    want = np.array([d.deriv(j)(1.5) if j else d(1.5) for j in range(r)])
    err = []
    for h in (1e-3, 5e-4):
        obs = DisturbanceObserver(observer_gains([40.0] * r))
        obs.start(x(0.0))
        for k in range(int(round(1.5 / h))):
            obs.step(x(k * h), f(k * h), h, x((k + 1) * h), f((k + 1) * h))
        err.append(obs.estimates(x(1.5)) - want)
    assert abs(err[0][0]) < 1e-4                              # d_ih itself
    assert np.abs(err[0] / err[1]) == pytest.approx(np.full(r, 4.0), rel=0.05)


def test_observer_zoh_step_matches_rk4_of_its_equations():
    obs = DisturbanceObserver(observer_gains([50, 50, 50]))
    obs.start(0.3)
    p = obs.p.copy()
    x_i, f, h = 0.3, -1.2, 1e-3
    for _ in range(200):   # RK4 of p' = -l (f + h1) + [h2, h3, 0] with x_i, f held
        k1 = obs.derivative(p, x_i, f)
        k2 = obs.derivative(p + h / 2 * k1, x_i, f)
        k3 = obs.derivative(p + h / 2 * k2, x_i, f)
        k4 = obs.derivative(p + h * k3, x_i, f)
        p = p + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    obs.step(x_i, f, 0.2)
    assert obs.p == pytest.approx(p, rel=1e-7, abs=1e-6)


def test_surface_and_control_law_of_case_1():
    law = flexjoint_controller()
    x0 = np.array([0.5, 0.0, 0.0, 0.0])
    law.start(x0)
    assert law.sigma0 == pytest.approx(62.5)                 # c1 x1(0) = 125 * 0.5
    out = law.output(0.0, x0)
    assert out["sigma_star"] == pytest.approx(0.0, abs=1e-12)  # sigma*(0) = 0
    # all estimates 0 at t = 0: u = -(1/b)[a + alpha sigma0 + c1 x2 + c2 x3 + c3 x4]
    assert out["u"] == pytest.approx(-(50 * 0.5 + 5 * 62.5) / 0.5)
    # literal law vs full cancellation differ by -(1/b)(c3 h22 + h23) (T5)
    lit, full = flexjoint_controller(), flexjoint_controller(full_cancel=True)
    x = np.array([0.1, -0.2, 0.3, 0.4])
    for c in (lit, full):
        c.start(x0)
        c.obs[2].p = c.obs[2].p + np.array([0.5, -2.0, 7.0])
    h = lit.obs[2].estimates(x[1])
    du = full.output(1.0, x)["u"] - lit.output(1.0, x)["u"]
    assert du == pytest.approx(-(15 * h[1] + h[2]) / 0.5)
    s = lit.output(1.0, x)["sigma"]
    assert s == pytest.approx(125 * 0.1 + 75 * -0.2 + 15 * (0.3 + h[0]) + 0.4 + h[1])   # T3


def test_second_order_do_surface_keeps_h22_and_full_cancel_has_no_h23():
    law = flexjoint_controller(order=2, do_poles=(50, 50), full_cancel=True)
    assert [k for _, i, k in law._sigma_terms if i == 2] == [1, 2]
    assert [k for _, i, k in law._cancel_terms if i == 2] == [2]


def test_plain_smc_has_no_estimates():
    law = flexjoint_controller(observer=False)
    assert law.obs == {}
    law.start([0.5, 0, 0, 0])
    assert law.output(0.3, [0.1, 0.2, 0.3, 0.4])["est"] == {}


def test_adaptive_law_8():
    law = case2_controller(rho=10.0)
    x0 = np.array([0.1, 0.0])
    law.start(x0)
    x = np.array([0.2, -0.1])
    ss = law.output(0.0, x)["sigma_star"]
    law.step(0.0, 1e-6, x, 0.0)
    assert law.theta_hat == pytest.approx(10.0 * x * ss * 1e-6, rel=1e-3)   # theta_hat' = rho x sigma*
    fixed = case2_controller(adaptive=False)
    fixed.start(x0)
    fixed.step(0.0, 1e-3, x, 0.0)
    assert np.all(fixed.theta_hat == 0.0)


def test_bad_controller_parameters_are_refused():
    with pytest.raises(ValueError, match="eps must be > 0"):
        flexjoint_controller(eps=0.0)
    with pytest.raises(ValueError, match="k_s must be >= 0"):
        flexjoint_controller(k_s=-1.0)
    with pytest.raises(ValueError, match="b .* must be finite and non-zero"):
        flexjoint_controller(b=0.0)
    with pytest.raises(ValueError, match="c must hold the 3 surface coefficients"):
        SmcDo(4, [1.0, 2.0], {}, lambda x: 0.0, 1.0, 1.0, 1.0, 0.1, 1.0)


def test_plant_15_and_its_disturbances():
    p = FlexibleJoint(Delta=0.1)
    assert p.nominal() == pytest.approx((50.0, -0.5, 0.5))                     # Table I: K/J, -I/J, 1/J
    x, u, v = np.array([0.3, -0.2, 1.5, 0.7]), 2.0, 0.4
    dx = p.derivative(x, u, v)
    assert dx[1] == pytest.approx(x[2] - 0.9 * (20 * math.sin(0.3) + 100 * 0.3))
    a = 50 * x[0] - 0.5 * x[2]
    assert dx[3] == pytest.approx(a + 0.5 * u + p.d4(x, u, v))               # x4' = a + b u + d4 (16)
    assert dx[1] == pytest.approx(x[2] + p.d2(x))
    ex = FlexibleJoint(Delta=0.0, model="exact")
    assert ex.nominal() == pytest.approx((5000.0, -50.0, 50.0))              # K^2/(IJ), -K/J, K/(IJ)
    # the exact transform of (12): x4 = K q2'/I, so x4' = (K/I) (K/J (q1 - q2) + u/J)
    q1, q2 = 0.3, 1.5 / 100
    assert ex.derivative(x, u, 0.0)[3] == pytest.approx(100 * (50 * (q1 - q2) + u / 2))


def test_plant_bad_parameters():
    with pytest.raises(ValueError, match="model must be one of"):
        FlexibleJoint(model="other")
    with pytest.raises(ValueError, match="J must be > 0"):
        FlexibleJoint(J=0.0)
    with pytest.raises(ValueError, match="x0 must be 4 finite numbers"):
        FlexibleJoint(x0=[1, 2])
    with pytest.raises(ValueError, match="theta must be 2 finite numbers"):
        StrictFeedback2(theta=[1, 2, 3])


def test_first_order_hold_makes_the_sampled_loop_step_independent():
    """The co-simulation sampling (u held, x on a line between samples) at h = 1e-3 and 5e-4 gives
    the same metrics (the spec's continuous reference: max|x1| 1.4e-4, settle 2.84 s)."""
    a = metrics.case1(direct.run_case1(step=1e-3, stop=5.5), window_start=5.0)
    b = metrics.case1(direct.run_case1(step=5e-4, stop=5.5), window_start=5.0)
    for k in ("x1", "settle", "sigma_star", "d2_rms"):
        assert a[k] == pytest.approx(b[k], rel=0.01), k
    # a zero-order hold of x instead is off by far more at the same step
    z = metrics.case1(direct.run_case1(step=1e-3, stop=5.5, hold=False), window_start=5.0)
    assert abs(z["x1"] / b["x1"] - 1) > 0.5


def test_sampled_controller_caches_and_holds():
    law = flexjoint_controller()
    c = SampledSmcDo(law)
    c.initialise(0.0, [0.5, 0, 0, 0])
    u0 = c.u_held
    assert c.output(0.0, [0.5, 0, 0, 0])["u"] == u0
    u1 = c.advance(0.0, 1e-3, [0.4999, -0.05, 0.0, 0.0])
    assert u1 == c.output(1e-3, [0.4999, -0.05, 0.0, 0.0])["u"] and u1 != u0
