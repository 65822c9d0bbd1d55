"""Scenario signals of the OADP paper (Trinh, Vu & Nguyen 2021), spec sections 2 and 5.

* ``harmonic_reference``: y_i = offset_i + A_i sin(w_i t + phi_i) and its first two time
  derivatives, per channel (q_d = (3 sin 0.1t, 3 cos 0.1t) [rad]; d0 = (0.5 sin t, 0.5 cos t) [N m]).
* ``probing_signal``: the persistent-excitation signal n(t) = A (beta(t), beta(1.3 t + 2)) [N m].
"""
import math

import numpy as np


def harmonic_reference(t, offset, amplitude, omega, phase):
    """(y, y', y'') per channel, each of the channels' shape."""
    if np.ndim(t) == 0 and len(amplitude) == 2:  # per-sample fast path (plain floats)
        y, dy, ddy = [], [], []
        for i in (0, 1):
            a, w, arg = float(amplitude[i]), float(omega[i]), float(omega[i]) * t + float(phase[i])
            sn, cs = math.sin(arg), math.cos(arg)
            y.append(float(offset[i]) + a * sn)
            dy.append(a * w * cs)
            ddy.append(-a * w * w * sn)
        return np.array(y), np.array(dy), np.array(ddy)
    amplitude, omega = np.asarray(amplitude, dtype=float), np.asarray(omega, dtype=float)
    arg = omega * t + np.asarray(phase, dtype=float)
    sn, cs = np.sin(arg), np.cos(arg)
    return (np.asarray(offset) + amplitude * sn, amplitude * omega * cs, -amplitude * omega ** 2 * sn)


def probing_beta(t):
    """beta(t) of spec section 5 (dimensionless, |beta| < 6)."""
    s1, s2, s12, s112, s24 = np.sin(t), np.sin(2 * t), np.sin(1.2 * t), np.sin(1.12 * t), np.sin(2.4 * t)
    return (s1 ** 2 * np.cos(t) + s2 ** 2 * np.cos(0.1 * t) + s12 ** 2 * np.cos(0.5 * t)
            + s1 ** 5 + s112 ** 2 + np.cos(2.4 * t) * s24 ** 3)


def _beta_scalar(t):
    s1, s2, s12 = math.sin(t), math.sin(2 * t), math.sin(1.2 * t)
    s112, s24 = math.sin(1.12 * t), math.sin(2.4 * t)
    return (s1 * s1 * math.cos(t) + s2 * s2 * math.cos(0.1 * t) + s12 * s12 * math.cos(0.5 * t)
            + s1 ** 5 + s112 * s112 + math.cos(2.4 * t) * s24 ** 3)


def probing_signal(t, amplitude):
    """n(t) = A (beta(t), beta(1.3 t + 2)) [N m], shape (2,) (or (2, N) for an array t)."""
    if np.ndim(t) == 0:
        t = float(t)
        return amplitude * np.array([_beta_scalar(t), _beta_scalar(1.3 * t + 2.0)])
    return amplitude * np.array([probing_beta(t), probing_beta(1.3 * t + 2.0)])
