"""dobsim.studies.metrics against values computed by hand."""
import math

import numpy as np
import pytest

from dobsim.studies.metrics import (CONTINUUM, SWIVEL, convergence_times, error_stats, errors, group_errors, improvement,
                             max_abs, rms_norm, settle_time, total_variation_rate, window)

T = np.arange(11) * 0.5          # 0, 0.5, ..., 5 s


def test_window_is_closed_or_half_open():
    assert window(T, 1.0, 2.0).nonzero()[0].tolist() == [2, 3, 4]
    assert window(T, 1.0, 2.0, closed=False).nonzero()[0].tolist() == [2, 3]
    assert window(T).all()


def test_max_abs_of_entries_and_of_row_norms():
    y = np.zeros((11, 2))
    y[3] = (3.0, -4.0)           # |y| = 5 at t = 1.5
    y[8] = (-4.5, 0.0)           # t = 4
    assert max_abs(T, y) == 4.5
    assert max_abs(T, y, norm=True) == 5.0
    assert max_abs(T, y, 2.0, norm=True) == 4.5
    assert math.isnan(max_abs(T, y, 6.0))


def test_settle_time_is_the_last_sample_outside_the_band():
    y = np.array([1.0, 0.5, -0.2, 0.05, -0.011, 0.0, 0.009, 0, 0, 0, 0])
    assert settle_time(T, y, 0.01) == 2.0        # y[4] = -0.011 at t = 2 s
    assert settle_time(T, np.zeros(11), 0.01) == 0.0


def test_convergence_time_to_the_value_at_t_end():
    # W1 settles at 2 after t = 2 s; W2 is within 5 % of max(|0.01|, 0.1) = 0.005 from the start
    W = np.column_stack([np.where(T < 2.0, 0.0, 2.0), np.full(11, 0.01)])
    W[5, 0] = 2.2                # t = 2.5: 10 % off -> converged only from t = 3 s
    assert convergence_times(T, W, t_end=4.0).tolist() == [3.0, 0.0]


def test_total_variation_rate():
    u = np.array([0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0], float)
    assert total_variation_rate(T, u) == 10 / 5.0
    assert total_variation_rate(T, u, 3.0) == 4 / 2.0


def test_error_stats_and_rms_norm():
    d = np.arange(11, dtype=float)
    dh = d.copy()
    dh[[2, 6]] += (3.0, -4.0)    # errors -3 and 4
    mx, rms = error_stats(T, d, dh)
    assert mx == 4.0 and rms == pytest.approx(math.sqrt(25 / 11))
    v = np.zeros((11, 2))
    v[0], v[1] = (3, 4), (0, 1)  # |v|^2 = 25, 1 on [0, 0.5]
    assert rms_norm(T, v, 0.0, 0.5) == pytest.approx(math.sqrt(13))


def test_e_sd_e_ca_of_eqs_19_to_22():
    kind = np.array([SWIVEL, SWIVEL, SWIVEL, CONTINUUM, CONTINUUM, CONTINUUM, CONTINUUM])
    q_des = np.zeros((2, 7))
    q = np.array([[0.3, -0.3, 0.0, 1.0, -1.0, 2.0, 0.0],
                  [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.4]])
    e_sd, e_ca = group_errors(q_des, q, kind)
    assert e_sd.tolist() == pytest.approx([0.2, 0.0]) and e_ca.tolist() == pytest.approx([1.0, 0.1])
    E_sd, E_ca = errors(q_des, q, kind)
    assert (E_sd, E_ca) == pytest.approx((0.1, 0.55))
    assert np.isnan(errors(q_des[:, 3:], q[:, 3:], kind[3:])[0])   # robot A: no swivel drive
    assert improvement(0.2716, 0.6388) == pytest.approx(0.5748, abs=1e-4)
