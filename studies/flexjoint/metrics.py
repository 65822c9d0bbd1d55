"""The flexible-joint study's metrics (case 1 and case 2 of the paper), on recorded signals (FMU
results or direct loops), built from the shared :mod:`studies.metrics`."""
from __future__ import annotations

import numpy as np

from dobsim.plants.flexible_joint import FlexibleJoint
from dobsim.plants.strict_feedback2 import StrictFeedback2
from dobsim.studies.metrics import error_stats, max_abs, settle_time, total_variation_rate


def _times(res):
    return np.asarray(res.time if hasattr(res, "time") else res["time"])


def _has(res, name):
    return name in (res.names if hasattr(res, "names") else res)


def d4_at_samples(plant, x, u, v):
    """True d4 at the sample instants t_k.

    d4 = Delta (a + b u) + v/J jumps there (u and v are held over each step and change at t_k), so the
    value at t_k is the mean of the left limit (u_{k-1}, v_{k-1}) and the right limit (u_k, v_k) --
    what a smoothing observer estimates.

    Parameters
    ----------
    plant : plants.flexible_joint.FlexibleJoint
        The plant (its Delta and model).
    x : numpy.ndarray, shape (K, 4)
        States at the samples.
    u, v : numpy.ndarray, shape (K,)
        Control and input disturbance held from each sample.

    Returns
    -------
    numpy.ndarray, shape (K,)
    """
    right = plant.d4(x, u, v)
    left = right.copy()
    left[1:] = plant.d4(x[1:], u[:-1], v[:-1])
    return 0.5 * (left + right)


def case1(res, Delta=0.1, model="printed", window_start=5.0, do_start=1.0, tol=0.01):
    """The case-1 metrics of our reading of the paper.

    Parameters
    ----------
    res : orchestrator.Result or dict
        A run with "time", "plant.x[i]", "controller.*", "disturbance.y".
    Delta : float
        The plant's parameter error (for the true d2, d4).
    model : {"printed", "exact"}
        The plant form (15) as printed, or the exact transform of (12).
    window_start : float
        Start of the [t0, T] window of the maxima [s].
    do_start : float
        Start of the RMS window of the DO errors [s].
    tol : float
        Band of the settle time [rad].

    Returns
    -------
    dict
        sigma0, x1, settle, sigma_star, sigma_star_peak, u, tv and, with observer outputs, d2_max, d4_max,
        d2_rms, d4_rms.
    """
    t = _times(res)
    x = np.column_stack([res[f"plant.x[{i}]"] for i in range(1, 5)])
    u, ss = np.asarray(res["controller.u"]), np.asarray(res["controller.sigma_star"])
    m = dict(sigma0=float(res["controller.sigma"][0]),
             x1=max_abs(t, x[:, 0], window_start), settle=settle_time(t, x[:, 0], tol),
             sigma_star=max_abs(t, ss, window_start), sigma_star_peak=max_abs(t, ss),
             u=max_abs(t, u, window_start), tv=total_variation_rate(t, u, window_start))
    if _has(res, "controller.d2h[1]"):
        plant = FlexibleJoint(Delta=Delta, model=model)
        d2 = plant.d2(x)
        d4 = d4_at_samples(plant, x, u, np.asarray(res["disturbance.y"]))
        for name, d, dh, t0 in (("d2", d2, res["controller.d2h[1]"], window_start),
                                ("d4", d4, res["controller.d4h[1]"], window_start)):
            m[f"{name}_max"] = error_stats(t, d, dh, t0)[0]
        m["d2_rms"] = error_stats(t, d2, res["controller.d2h[1]"], do_start)[1]
        m["d4_rms"] = error_stats(t, d4, res["controller.d4h[1]"], do_start)[1]
    return m


def case2(res, window_start=3.0, tol=0.01):
    """The case-2 metrics of our reading of the paper (windows [3, 10] s).

    Parameters
    ----------
    res : orchestrator.Result or dict
        A run with "time", "plant.x[1..2]", "controller.*", "disturbance.y".
    window_start : float
        Start of the windows [s].
    tol : float
        Band of the settle time.

    Returns
    -------
    dict
        x1, settle, sigma_star, u_peak, tv, d1_max.
    """
    t = _times(res)
    x = np.column_stack([res["plant.x[1]"], res["plant.x[2]"]])
    u, ss = np.asarray(res["controller.u"]), np.asarray(res["controller.sigma_star"])
    d1 = StrictFeedback2.d1(x, np.asarray(res["disturbance.y"]))
    return dict(x1=max_abs(t, x[:, 0], window_start), settle=settle_time(t, x[:, 0], tol),
                sigma_star=max_abs(t, ss, window_start), u_peak=max_abs(t, u),
                tv=total_variation_rate(t, u, window_start),
                d1_max=error_stats(t, d1, res["controller.d1h[1]"], window_start)[0])
