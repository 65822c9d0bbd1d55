"""Scores of spec section 7 from recorded signals (time series sampled at the 1 ms instants).

Arrays: time (N,), W (N, 8), e1 / d_tilde (N, 2).
"""
from __future__ import annotations

import numpy as np

from dobsim.controllers.oadp import LAMBDA1, W_STAR
from dobsim.plants.planar_arm2 import A_NOMINAL, lumped_disturbance
from dobsim.studies.metrics import convergence_times, max_abs, rms_norm


def _index_at(time, t):
    return int(np.argmin(np.abs(np.asarray(time) - t)))


def _weights_at(time, W, t):
    return np.asarray(W)[_index_at(time, t)]


def _parameter_error(W_final, W_ref=W_STAR):
    W_ref = np.asarray(W_ref)
    return float(np.linalg.norm(np.asarray(W_final) - W_ref) / np.linalg.norm(W_ref))


def disturbance_error(q, qdot, qd, qd_dot, qd_ddot, d0, d_hat, lam1=LAMBDA1, a=A_NOMINAL,
                      with_friction=False):
    """Observer error d_tilde = d - d_hat, with d of eq. (4) from the true plant.

    Parameters
    ----------
    q, qdot, qd, qd_dot, qd_ddot, d0, d_hat : array_like, shape (N, 2)
        Joint angles and rates, reference and its derivatives, external torque, estimate.
    lam1 : array_like, shape (2, 2)
        The error-coordinate gain lambda1.
    a : tuple of float
        Plant parameters a1..a5.
    with_friction : bool
        Include the friction variant in d.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        d_tilde [N m].
    """
    d = lumped_disturbance(q, qdot, qd, qd_dot, qd_ddot, d0, lam1, a, with_friction)
    return d - np.asarray(d_hat)


def score(time, W, q, qdot, qd, qd_dot, qd_ddot, d0, d_hat, t_probe_end=200.0, t_settled=220.0,
          with_friction=False, a=A_NOMINAL):
    """Every score of the study (docs/papers/oadp.md).

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times [s].
    W : array_like, shape (N, 8)
        Critic weights.
    q, qdot, qd, qd_dot, qd_ddot, d0, d_hat : array_like, shape (N, 2)
        As in :func:`disturbance_error`.
    t_probe_end : float
        End of the probing [s] (reference instant of the convergence times).
    t_settled : float
        Start of the post-probing window [s].
    with_friction : bool
        Friction variant of the plant.
    a : tuple of float
        Plant parameters a1..a5.

    Returns
    -------
    dict
        conv_times (8,), W_end (8,), param_error, s_block_rel_error (5,), max_e1_after, rms_e1_probing,
        rms_d_tilde, max_d_tilde.
    """
    e1 = np.asarray(qd) - np.asarray(q)
    d_tilde = disturbance_error(q, qdot, qd, qd_dot, qd_ddot, d0, d_hat, a=a, with_friction=with_friction)
    W_end = _weights_at(time, W, t_probe_end)
    sel = np.asarray(time) >= t_settled - 1e-9
    return dict(
        conv_times=convergence_times(time, W, t_probe_end),
        W_end=W_end,
        param_error=_parameter_error(W_end),
        s_block_rel_error=np.abs(W_end[3:] - np.asarray(W_STAR[3:])) / np.abs(np.asarray(W_STAR[3:])),
        max_e1_after=max_abs(time, e1, t_settled),
        rms_e1_probing=rms_norm(time, e1, 100.0, t_probe_end),
        rms_d_tilde=rms_norm(time, d_tilde, t_settled),   # RMS of ||d_tilde|| (spec: 0.018)
        max_d_tilde=float(np.max(np.abs(d_tilde[sel]))) if sel.any() else float("nan"),
    )
