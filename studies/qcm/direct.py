"""The QCM closed loops called directly in Python (no FMI): the same plant, EKF, control law,
reference and noise classes the FMUs wrap, in the same per-sample order as the co-simulation
(Gauss-Seidel, 1 ms): y_k = q(t_k) + w_k -> EKF (predict with tau^DOB_{k-1}, update) ->
control law -> plant step over [t_k, t_k + dt) with tau_k and F_tip(t_k) held.

Used to cross-check the FMU runs and as the "without FMI" side of benchmarks/bench_qcm.py.
"""
from __future__ import annotations

import numpy as np

from dobsim.controllers.ekf_dob import EkfDob, bench_tuning, paper_tuning
from dobsim.controllers.pid_like import PidLike
from dobsim.controllers.qcm_control import QcmDobControl
from dobsim.plants import qcm
from dobsim.plants import qcm_references as refs
from dobsim.plants.signals import BandLimitedWhiteNoise

DT = 1e-3


def scenario(name, Ta=None):
    """The parameters of a scenario.

    Parameters
    ----------
    name : {"S1", "S2"}
        Robot A steps or robot B trajectory.
    Ta : float, optional
        Actuator lag of the true plant [s] (default: the robot's).

    Returns
    -------
    tuple
        (true params, nominal params, reference arguments, tip window (t_on, t_off, F), stop time).

    Raises
    ------
    ValueError
        For an unknown scenario.
    """
    if name == "S1":
        true, nom = qcm.robot_a(), qcm.robot_a_nominal()
        ref = (refs.S1_WAYPOINTS, refs.S1_TIMES, refs.S1_TIMES, refs.STEPS)
        tip = (20.0, 28.0, (0.1, 0.1))
    elif name == "S2":
        true, nom = qcm.robot_b(), qcm.robot_b_nominal()
        ref = (refs.S2_WAYPOINTS, refs.S2_T0, refs.S2_T1, refs.MIN_JERK)
        tip = (20.0, 30.0, (0.0, -0.2))
    else:
        raise ValueError(f"unknown scenario {name!r}")
    if Ta is not None:
        from dataclasses import replace
        true = replace(true, Ta=Ta)
    return true, nom, ref, tip, 40.0


def _c_max_of(params):
    kind = params.kind[params.perm]
    if params.n == 4:
        return np.full(4, 0.2)
    return np.where(kind == qcm.CONTINUUM, 1.0, 2.0)


def run(name, controller="dob", tuning="bench", stop=None, Ta=None, seed=1, Q_scale=1.0,
        Qxi_scale=1.0, R_scale=1.0, c_max=None, published_sign=False, tip=None):
    """One QCM scenario stepped directly in Python, in the order of the co-simulation.

    Parameters
    ----------
    name : {"S1", "S2"}
        Scenario.
    controller : {"dob", "pid"}
        EKF-DOB control or the PID-like baseline.
    tuning : {"bench", "paper"}
        EKF tuning.
    stop : float, optional
        Stop time [s] (default: the scenario's).
    Ta : float, optional
        Actuator lag of the true plant [s].
    seed : int
        Seed of the measurement noise.
    Q_scale, Qxi_scale, R_scale : float
        Factors on the EKF's Q, its xi block, and R.
    c_max : float or array_like, optional
        Saturation of xi^ (default: the robot's).
    published_sign : bool
        Use the published sign of dM^-1/dq.
    tip : tuple, optional
        Tip window (t_on, t_off, F) (default: the scenario's).

    Returns
    -------
    dict
        "t" (K,) and "q", "q_des", "q_hat", "xi_hat", "tau_ctrl" (K, n).
    """
    true, nom, ref, tip_default, T = scenario(name, Ta)
    tip = tip_default if tip is None else tip
    stop = T if stop is None else stop
    n = true.n
    kind = true.kind[true.perm]
    plant = qcm.QcmPlant(true, substeps=2)
    model = qcm.QcmModel(nom)
    cmax = _c_max_of(true) if c_max is None else np.broadcast_to(c_max, (n,))
    if controller == "dob":
        Q, R, P0 = bench_tuning(kind) if tuning == "bench" else paper_tuning(n)
        Q = Q.copy()
        Q[2 * n:] *= Qxi_scale
        R = R * R_scale
        if tuning == "bench":
            P0 = np.concatenate([R, P0[n:2 * n], Q[2 * n:]])
        ekf = EkfDob(model, Q * Q_scale, R, P0, cmax, DT, published_sign)
        law = QcmDobControl(model)
    else:
        pid = PidLike(model, c_max=cmax, v_threshold=np.where(kind == qcm.CONTINUUM, 0.5, 0.05))
    noise = BandLimitedWhiteNoise(qcm.noise_sigma(true) ** 2 * DT, DT, seed, n)
    K = int(round(stop / DT))
    out = {k: np.zeros((K, n)) for k in ("q", "q_des", "q_hat", "xi_hat", "tau_ctrl")}
    out["t"] = np.arange(K) * DT
    for k in range(K):
        t = k * DT
        y = plant.q + noise(t)
        qd, vd, ad = refs.reference(t, *ref)
        if controller == "dob":
            x = ekf.sample(y)
            tau, tau_dob, tau_ctrl = law.law(x[:n], x[n:2 * n], x[2 * n:], qd, vd, ad)
            ekf.predict(tau_dob)
            out["q_hat"][k], out["xi_hat"][k] = x[:n], x[2 * n:]
        else:
            tau, tau_ctrl = pid.step(y, qd, vd, ad)
            out["q_hat"][k] = y
        out["q"][k], out["q_des"][k], out["tau_ctrl"][k] = plant.q, qd, tau_ctrl
        F = np.asarray(tip[2]) if tip[0] <= t < tip[1] else np.zeros(2)
        plant.step(tau, F, DT)
    out["kind"] = kind
    return out
