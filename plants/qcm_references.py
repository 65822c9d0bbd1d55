"""Reference trajectories of the QCM scenarios (spec section 6): step sequences and
minimum-jerk moves between waypoints, with their analytic derivatives.

waypoints (m+1, n); move i goes from waypoints[i] to waypoints[i+1] over [t0[i], t1[i]].
Returns (q_des, qd_des, qdd_des), each (n,).

* steps: q_des jumps to waypoints[i+1] at t0[i]; qd_des = qdd_des = 0 (S1).
* minimum jerk: q = a + (b - a)(10 x^3 - 15 x^4 + 6 x^5), x = (t - t0)/(t1 - t0), holds between
  moves (S2).
"""
from __future__ import annotations

import numpy as np

STEPS, MIN_JERK = 0, 1


def check_moves(waypoints, t0, t1, profile):
    W = np.atleast_2d(np.asarray(waypoints, dtype=float))
    t0, t1 = np.atleast_1d(np.asarray(t0, dtype=float)), np.atleast_1d(np.asarray(t1, dtype=float))
    if W.shape[0] != len(t0) + 1 or t0.shape != t1.shape:
        raise ValueError(f"waypoints must have one row more than t0/t1 (moves): {W.shape} vs {t0.shape}, {t1.shape}")
    if profile not in (STEPS, MIN_JERK):
        raise ValueError(f"profile must be 0 (steps) or 1 (minimum jerk), got {profile}")
    if np.any(np.diff(t0) < 0):
        raise ValueError(f"move start times t0 must be non-decreasing, got {t0}")
    if profile == MIN_JERK and (np.any(t1 <= t0) or np.any(t1[:-1] > t0[1:])):
        raise ValueError("minimum-jerk moves need t0[i] < t1[i] <= t0[i+1]")
    return W, t0, t1


def reference(t, waypoints, t0, t1, profile=MIN_JERK):
    """(q_des, qd_des, qdd_des) at time t [s]; units of the waypoints (rad or 1/m) per s^0, s^-1, s^-2."""
    W, t0, t1 = np.atleast_2d(waypoints), np.atleast_1d(t0), np.atleast_1d(t1)
    zero = np.zeros(W.shape[1])
    i = int(np.searchsorted(t0, t, side="right"))   # moves started by t
    if i == 0:
        return W[0].copy(), zero, zero.copy()
    if profile == STEPS:
        return W[i].copy(), zero, zero.copy()
    k = i - 1                                        # the last move started
    if t >= t1[k]:
        return W[i].copy(), zero, zero.copy()
    T = t1[k] - t0[k]
    x = (t - t0[k]) / T
    d = W[k + 1] - W[k]
    s = x ** 3 * (10 - 15 * x + 6 * x ** 2)
    ds = 30 * x ** 2 * (1 - x) ** 2 / T
    dds = 60 * x * (1 - x) * (1 - 2 * x) / T ** 2
    return W[k] + d * s, d * ds, d * dds


# scenario data (spec section 6)
S1_TIMES = (1.0, 9.0, 17.0, 25.0, 33.0)
S1_WAYPOINTS = ((0, 0, 0, 0), (4, -3, 3, -2), (-3, 4, -4, 3), (2, 2, 2, 2), (-4, -2, 3, 4), (0, 0, 0, 0))
S2_T0 = (1.0, 6.0, 11.0, 16.0, 21.0, 26.0, 31.0, 36.0)
S2_T1 = (4.0, 9.0, 14.0, 19.0, 24.0, 29.0, 34.0, 39.0)
S2_WAYPOINTS = ((0,) * 7,
                (0.5, -0.3, 0.2, 4, -3, 3, -2),
                (0.55, 0.3, -0.4, -3, 4, -4, 3),
                (-0.4, 0.4, 0.3, 2, 2, 5, -4),
                (-0.35, -0.5, -0.2, -4, -2, 3, 5),
                (0.3, 0, 0.5, 5, 3, -3, 2),
                (0.6, 0.2, -0.3, 0, -4, 2, -3),
                (-0.2, -0.4, 0.1, 3, 1, -5, 4),
                (0,) * 7)
