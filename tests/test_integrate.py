"""dobsim.plants.integrate: the RK4 helper against hand-computed steps, the hold discretisation against
closed forms."""
import math

import numpy as np
from scipy.linalg import expm

from dobsim.plants.integrate import hold_discretisation, rk4


def test_rk4_one_step_of_x_dot_equals_x_is_the_fourth_order_taylor_polynomial():
    # x' = x from 1 over h: k1 = 1, k2 = 1 + h/2, k3 = 1 + h/2 + h^2/4, k4 = 1 + h + h^2/2 + h^3/4
    h = 0.1
    expected = 1 + h + h ** 2 / 2 + h ** 3 / 6 + h ** 4 / 24
    assert abs(rk4(lambda x: x, np.array([1.0]), h)[0] - expected) < 1e-15
    assert abs(rk4(lambda x: list(x), [1.0], h)[0] - expected) < 1e-15


def test_rk4_list_and_array_states_agree_bit_for_bit():
    f_arr = lambda x: np.array([x[1], -math.sin(x[0]) - 0.3 * x[1]])
    f_list = lambda x: [x[1], -math.sin(x[0]) - 0.3 * x[1]]
    a = rk4(f_arr, np.array([1.0, 0.2]), 0.05, 7)
    b = rk4(f_list, [1.0, 0.2], 0.05, 7)
    assert a.tolist() == b


def test_zero_order_hold_of_a_scalar_lag():
    # x' = -a x + b w: Phi = e^{-a h}, Gam0 = b (1 - e^{-a h}) / a
    a, b, h = 2.0, 3.0, 0.1
    Phi, Gam0 = hold_discretisation([[-a]], [b], h, expm)
    assert abs(Phi[0, 0] - math.exp(-a * h)) < 1e-15
    assert Gam0.shape == (1,) and abs(Gam0[0] - b * (1 - math.exp(-a * h)) / a) < 1e-15


def test_first_order_hold_of_a_double_integrator():
    # x1' = x2, x2' = w with w = w0 + (w1 - w0) s / h: x1(h) = x1 + h x2 + h^2 w0 / 2 + h^2 (w1 - w0) / 6
    h = 0.2
    Phi, Gam0, Gam1 = hold_discretisation([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], h, expm, first_order=True)
    assert np.allclose(Phi, [[1, h], [0, 1]], atol=1e-15)
    assert np.allclose(Gam0[:, 0], [h * h / 2, h], atol=1e-15)
    assert np.allclose(Gam1[:, 0], [h * h / 6, h / 2], atol=1e-15)
