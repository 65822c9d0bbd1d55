"""Liu et al. 2024: derived constants, structure and refusals of the controller; plant model
(pure numpy, no FMI). Numbers from docs/papers/liu2024.md (our reading of the paper)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dobsim.controllers.liu2024 import AntiInterferenceController, AssumptionError, derive
from dobsim.controllers.state_feedback import K_REF22, StateFeedback
from dobsim.plants.continuum_arm import A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE, continuum_arm, psi_sum
from dobsim.plants.stepper_motor import AM, BM, StepperMotor

EX = (A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE)


def test_derived_constants_of_the_example():
    d = derive(*EX, 2)
    LD = L_EXAMPLE @ D_EXAMPLE
    assert np.allclose(d.LDp, [[0.2 / 4.04, 2 / 4.04]], atol=1e-12)          # [0.0495 0.495]
    assert d.LDp @ LD == pytest.approx(np.eye(1), abs=1e-12)               # (LD)^+ [0.2, 2]^T = 1
    assert d.k == pytest.approx(0.49505, abs=1e-5)                          # (LD)^+ L B
    assert np.allclose(d.M, [[-3, 1], [-3, 0]]) and np.allclose(d.At, [[-3]]) and np.allclose(d.At1, [[-3, 1]])
    assert np.allclose(d.LDp @ d.M, [[-1.6337, 0.0495]], atol=1e-4)
    assert np.allclose(d.It, [[1, 0]]) and np.allclose(d.Ei, [[0], [1]])
    # structural fact 3: L(kD - B) = [0.099, -0.01] != 0 (the y floor as mu -> 0)
    assert np.allclose(L_EXAMPLE @ (d.k * D_EXAMPLE - B_EXAMPLE)[:, 0], [0.099, -0.0099], atol=5e-4)


def test_motor_constants():
    d = derive(AM, BM, BM, np.eye(3), 3)
    assert d.k == pytest.approx(1.0) and np.allclose(d.LDp, [[0, 0, 1 / 0.52]])
    assert np.allclose(d.At, [[0, 1], [-0.9, -1.625]])


def test_u_does_not_depend_on_z1():
    """i = 2: z1 cancels exactly (spec section 3), in the output and in the state update."""
    rng = np.random.default_rng(0)
    a = AntiInterferenceController(*EX, 2, 0.005)
    b = AntiInterferenceController(*EX, 2, 0.005)
    for _ in range(50):
        z2 = rng.normal()
        za, zb = np.array([rng.normal() * 100, z2]), np.array([rng.normal() * 100, z2])
        assert a.output(za) == pytest.approx(b.output(zb), abs=1e-9)
        a.step(za, 1e-3)
        b.step(zb, 1e-3)
    assert np.allclose(a.s, b.s, atol=1e-12)


def test_initial_kick_and_example_formulas():
    c = AntiInterferenceController(*EX, 2, 0.005)
    z0 = np.array([1.0 + 1.0, 1.0])             # x(0) = 1, xi1(0) = 1, xi2(0) = 0
    assert c.output(z0)[0] == pytest.approx(-99.0099, abs=1e-3)   # |u(0)| = 99
    # written-out example: w' = -3 w - z2, y_hat = [-w, z2]
    z = np.array([0.7, 0.3])
    c.step(z, 0.01)
    assert c.w[0] == pytest.approx(-0.3 / 3 * (1 - math.exp(-0.03)), rel=1e-9)
    yh = c.y_hat(z)
    assert yh[0] == pytest.approx(-c.w[0]) and yh[1] == pytest.approx(0.3)


def test_zoh_step_is_exact():
    """Advancing w, s over h in one call equals many small calls with z held."""
    a = AntiInterferenceController(*EX, 2, 0.005, gamma=[0.3], theta=[0.1, -0.2])
    b = AntiInterferenceController(*EX, 2, 0.005, gamma=[0.3], theta=[0.1, -0.2])
    z = np.array([0.4, -1.2])
    a.step(z, 0.1)
    for _ in range(1000):
        b.step(z, 1e-4)
    assert np.allclose(a.w, b.w, atol=1e-12) and np.allclose(a.s, b.s, atol=1e-12)


@pytest.mark.parametrize("change, word", [
    (dict(i=1), "At = It L A L^+ Et is Hurwitz"),          # i = 1 gives At = 0
    (dict(D=np.array([[0.0], [0.0], [1.0]])), "(LD)^+ L D = I_l"),
    (dict(A=-A_EXAMPLE), "A is Hurwitz"),
])
def test_refuses_broken_assumptions(change, word):
    kw = dict(A=A_EXAMPLE, B=B_EXAMPLE, D=D_EXAMPLE, L=L_EXAMPLE, i=2, mu=0.005) | change
    with pytest.raises(AssumptionError, match=word.replace("^", r"\^").replace("+", r"\+").replace("(", r"\(").replace(")", r"\)")):
        AntiInterferenceController(**kw)


def test_refuses_k_not_scalar():
    """l = 2 with (LD)^+ L B not a multiple of I_2."""
    A = -np.eye(3)
    L = np.eye(3)
    D = np.array([[1.0, 0], [0, 1], [0, 0]])
    B = np.array([[1.0, 0], [0, 2], [0, 0]])
    with pytest.raises(AssumptionError, match=r"\(LD\)\^\+ L B = k I_l"):
        derive(A, B, D, L, 3)


@pytest.mark.parametrize("kw, word", [(dict(mu=0.0), "mu"), (dict(mu=-1.0), "mu"), (dict(i=3), "small-noise index i"),
                                      (dict(L=np.array([[1.0, 0, 0]])), "m >= 2")])
def test_refuses_bad_parameters(kw, word):
    args = dict(A=A_EXAMPLE, B=B_EXAMPLE, D=D_EXAMPLE, L=L_EXAMPLE, i=2, mu=0.005) | kw
    with pytest.raises(ValueError, match=word):
        AntiInterferenceController(**args)


def test_plant_rk4_matches_reference_solver():
    p = continuum_arm(c0=2.0)
    u, phi = 0.3, -0.4

    def rhs(t, x):
        return A_EXAMPLE @ x + B_EXAMPLE[:, 0] * u + D_EXAMPLE[:, 0] * (psi_sum(x) + 2.0 * u + phi)
    ref = solve_ivp(rhs, (0, 0.5), [1.0, 1.0, 1.0], rtol=1e-12, atol=1e-12).y[:, -1]
    for _ in range(50):
        p.step(u, phi, 0.01)    # 10 RK4 substeps of 1e-3 each
    assert np.allclose(p.x, ref, atol=1e-9)
    assert np.allclose(p.y, ref[:2])


def test_psi_bound():
    rng = np.random.default_rng(1)
    for x in rng.normal(size=(200, 3)) * 3:
        assert abs(psi_sum(x)) <= 2 * math.sqrt(3) * np.linalg.norm(x) + 1e-12


def test_motor_plant_and_state_feedback():
    m = StepperMotor()
    assert m.y_abs[0] == pytest.approx(0.0)        # theta(0) = 0, target pi/3
    assert np.max(np.linalg.eigvals(AM).real) < 0
    law = StateFeedback(K_REF22, [math.pi / 3, 0, 0])
    assert law.output([math.pi / 3 + 1, 2, 3])[0] == pytest.approx(-(1 + 3 + 6.3))
    with pytest.raises(ValueError, match="gain K"):
        StateFeedback([[np.nan, 1, 2]])
