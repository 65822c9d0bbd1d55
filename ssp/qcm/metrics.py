"""Tracking-error metrics of the QCM study, eqs. (19)-(22) (spec section 7).

e_SD(t) = 1/3 sum_{swivel} |e_j|, e_CA(t) = 1/4 sum_{continuum} |e_j|, E = mean over samples.
"""
from __future__ import annotations

import numpy as np

SWIVEL, CONTINUUM = 0, 1


def group_errors(q_des, q, kind):
    """(e_SD(t), e_CA(t)) (K,) each; nan where the robot has no joint of that kind."""
    e = np.abs(np.asarray(q_des) - np.asarray(q))
    kind = np.asarray(kind)
    out = []
    for k in (SWIVEL, CONTINUUM):
        sel = kind == k
        out.append(e[:, sel].mean(axis=1) if sel.any() else np.full(len(e), np.nan))
    return tuple(out)


def errors(q_des, q, kind):
    """(E_SD, E_CA), eqs. (21)-(22): means over the samples given."""
    e_sd, e_ca = group_errors(q_des, q, kind)
    return float(np.mean(e_sd)), float(np.mean(e_ca))


def improvement(E_dob, E_pid):
    """1 - E_DOB / E_PID (fraction)."""
    return 1.0 - E_dob / E_pid
