"""The OADP closed loop stepped directly in Python (no FMI): the same plant, observer,
controller and signal functions as the FMUs, in the same sample order as the SSP system.

Per 1 ms sample k (t = k h): sources at t -> plant outputs q, q' -> observer d_hat ->
controller tau -> observer, controller and plant advance with tau held. Used by the tests
as an independent check of the FMU run and by benchmarks/bench_oadp.py as the no-FMI baseline.
"""
from __future__ import annotations

import numpy as np

from dobsim.controllers.ac2nn import AC2NN
from dobsim.controllers.nonlinear_dob import NonlinearDOB
from dobsim.controllers.oadp import OADP, CriticModel, initial_weights
from dobsim.plants.oadp_signals import harmonic_reference, probing_signal
from dobsim.plants.planar_arm2 import A_NOMINAL, PlanarArm2

REF = dict(offset=(0.0, 0.0), amplitude=(3.0, 3.0), omega=(0.1, 0.1), phase=(0.0, np.pi / 2))
D0 = dict(offset=(0.0, 0.0), amplitude=(0.5, 0.5), omega=(1.0, 1.0), phase=(0.0, np.pi / 2))


def simulate_direct(stop=300.0, h=1e-3, amplitude=10.0, probing_off=200.0, controller="oadp",
                    seed=7, W0=None, time_term=True, friction=False, a_plant=A_NOMINAL,
                    alpha1=800.0, alpha2=5e-3, alpha_a=1.0, kd=150.0, q0=(0.5, 2.5)):
    """The OADP (or AC2NN) loop stepped directly in Python, in the order of the co-simulation.

    Parameters
    ----------
    stop : float
        Stop time [s].
    h : float
        Sample time [s].
    amplitude : float
        Probing amplitude A [N m].
    probing_off : float
        End of the probing [s].
    controller : {"oadp", "ac2nn"}
        Critic-only OADP or the two-network baseline.
    seed : int
        Seed of W(0) ~ U[0, 1) (ignored when W0 is given).
    W0 : array_like, shape (8,), optional
        Initial weights.
    time_term : bool
        Include dPhi/dt in the critic's sigma.
    friction : bool
        Plant friction variant.
    a_plant : tuple of float
        Plant parameters a1..a5.
    alpha1, alpha2, alpha_a : float
        Critic, stabilising-term and actor learning rates.
    kd : float
        Observer gain.
    q0 : tuple of float
        Initial joint angles [rad].

    Returns
    -------
    dict
        "time" (K+1,) and arrays sampled at t_k = k h: "q", "qdot", "qd", "qd_dot", "qd_ddot", "d0",
        "d_hat", "tau" (K+1, 2), "W" (K+1, 8), "e_H" (K+1, 1).

    Raises
    ------
    ValueError
        For an unknown controller.
    """
    K = int(round(stop / h))
    plant = PlanarArm2(a=a_plant, q0=q0, with_friction=friction)
    model = CriticModel(time_term=time_term)
    W0 = initial_weights(seed) if W0 is None else np.asarray(W0, dtype=float)
    if controller == "oadp":
        ctrl = OADP(W0, alpha1, alpha2, model=model)
    elif controller == "ac2nn":
        ctrl = AC2NN(W0, alpha1, alpha_a, model=model)
    else:
        raise ValueError(f"controller must be 'oadp' or 'ac2nn', got {controller!r}")
    dob = NonlinearDOB(kd)
    out = {k: np.full((K + 1, n), np.nan) for k, n in
           (("q", 2), ("qdot", 2), ("qd", 2), ("qd_dot", 2), ("qd_ddot", 2), ("d0", 2),
            ("d_hat", 2), ("tau", 2), ("W", 8), ("e_H", 1))}
    out["time"] = h * np.arange(K + 1)
    for k in range(K + 1):
        t = k * h
        qd, qd_dot, qd_ddot = harmonic_reference(t, **REF)
        d0 = harmonic_reference(t, **D0)[0]
        n = probing_signal(t, amplitude) if t < probing_off else np.zeros(2)
        q, qdot = plant.q, plant.qdot
        obs = dob.evaluate(q, qdot, qd, qd_dot)
        d_hat = obs["d_hat"]
        W = ctrl.W
        smp = ctrl.evaluate(q, qdot, qd, qd_dot, d_hat, n)
        tau = smp["tau"]
        for name, v in (("q", q), ("qdot", qdot), ("qd", qd), ("qd_dot", qd_dot), ("qd_ddot", qd_ddot),
                        ("d0", d0), ("d_hat", d_hat), ("tau", tau), ("W", W), ("e_H", smp["e_h"])):
            out[name][k] = v
        if k == K:
            break
        dob.advance(obs, tau, h)
        ctrl.advance(smp, h)
        plant.step(tau, d0, h)
    return out
