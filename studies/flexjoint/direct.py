"""The paper-001 closed loops run directly in Python (no FMI), with the same plant and controller
classes the FMUs wrap and the same sampling as the Gauss-Seidel master of the SSP systems (plant steps
with u_k and the source value at t_k held, then the controller reads x_{k+1}).

Used by the benchmark ("without FMI") and by the unit tests of the algorithm. Results are dicts of
arrays named like the FMU results ('time', 'plant.x[1]', 'controller.u', ...).
"""
from __future__ import annotations

import math

import numpy as np

from dobsim.controllers.smc_do import SampledSmcDo, case2_controller, flexjoint_controller
from dobsim.plants.flexible_joint import FlexibleJoint
from dobsim.plants.strict_feedback2 import StrictFeedback2


def _loop(plant, ctrl, source, step, stop, n_est):
    n_steps = int(math.floor(stop / step + 1e-9))
    nx = plant.x.size
    t = np.arange(n_steps + 1) * step
    X = np.empty((n_steps + 1, nx))
    U, S, SS, W = (np.empty(n_steps + 1) for _ in range(4))
    E = {ch: np.zeros((n_steps + 1, r)) for ch, r in n_est.items()}
    ctrl.initialise(0.0, plant.x)
    x = plant.x.copy()
    for k in range(n_steps + 1):
        tk = t[k]
        out = ctrl.output(tk, x)
        X[k], U[k], S[k], SS[k] = x, out["u"], out["sigma"], out["sigma_star"]
        w = source(tk)
        W[k] = w
        for ch in E:
            E[ch][k] = out["est"][ch]
        if k == n_steps:
            break
        x = plant.step(out["u"], w, step).copy()
        ctrl.advance(tk, step, x)
    res = {"time": t, "controller.u": U, "controller.sigma": S, "controller.sigma_star": SS,
           "disturbance.y": W}
    for i in range(nx):
        res[f"plant.x[{i + 1}]"] = X[:, i]
    return res, E


def run_case1(step=1e-3, stop=10.0, plant=None, controller=None, v_amplitude=0.5, hold=True):
    """Case 1 (the flexible joint, plant (15)) under SMC+DO, stepped directly in Python.

    Parameters
    ----------
    step : float
        Sample time [s].
    stop : float
        Stop time [s].
    plant, controller : dict, optional
        Keyword arguments of FlexibleJoint and flexjoint_controller.
    v_amplitude : float
        Input disturbance v(t) = v_amplitude sin t [N m].
    hold : bool
        First-order hold of the samples in the observers (False: zero-order).

    Returns
    -------
    dict
        Arrays named like the FMU results: "time", "plant.x[i]", "controller.u", "controller.sigma",
        "controller.sigma_star", "disturbance.y", "controller.d2h[j]", "controller.d4h[j]".
    """
    p = FlexibleJoint(**(plant or {}))
    law = flexjoint_controller(**(controller or {}))
    ctrl = SampledSmcDo(law, first_order_hold=hold)
    res, E = _loop(p, ctrl, lambda t: v_amplitude * math.sin(t), step, stop,
                   {ch: o.r for ch, o in law.obs.items()})
    for ch, arr in E.items():
        for j in range(arr.shape[1]):
            res[f"controller.d{ch}h[{j + 1}]"] = arr[:, j]
    return res


def run_case2(step=1e-4, stop=10.0, plant=None, controller=None, hold=True):
    """Case 2 (StrictFeedback2) under the adaptive SMC+DO (7)-(8), w(t) = sin t.

    Parameters
    ----------
    step : float
        Sample time [s].
    stop : float
        Stop time [s].
    plant, controller : dict, optional
        Keyword arguments of StrictFeedback2 and case2_controller.
    hold : bool
        First-order hold of the samples in the observer.

    Returns
    -------
    dict
        Arrays named like the FMU results ("time", "plant.x[i]", "controller.u", "controller.d1h[j]", ...).
    """
    p = StrictFeedback2(**(plant or {}))
    law = case2_controller(**(controller or {}))
    ctrl = SampledSmcDo(law, first_order_hold=hold)
    res, E = _loop(p, ctrl, math.sin, step, stop, {1: 2})
    res["controller.d1h[1]"], res["controller.d1h[2]"] = E[1][:, 0], E[1][:, 1]
    return res
