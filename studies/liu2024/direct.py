"""The Liu 2024 closed loops without FMI: the same plant and controller classes, stepped in the
Gauss-Seidel order the orchestrator uses (plant, sources, measurement, controller), so a direct run
and an FMU run of the same scenario agree to rounding. Used by the benchmark ("without FMI") and by
tests that cross-check the FMUs; scenario signals are computed here with plants.signals, the same
functions the source FMUs wrap.
"""
from __future__ import annotations

import math

import numpy as np

from dobsim.controllers.liu2024 import AntiInterferenceController
from dobsim.controllers.state_feedback import K_REF22, StateFeedback
from dobsim.plants.continuum_arm import A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE, continuum_arm
from dobsim.plants.signals import BandLimitedWhiteNoise, quantize
from dobsim.plants.stepper_motor import AM, BM, THETA_REF, StepperMotor

SEED = 1


def _phi_det(t):
    return 0.2 + 0.5 * math.sin(0.7 * t) + math.cos(1.3 * t)


def arm(c0=0.0, mu=0.005, h=2e-3, stop=20.0, noise=False, quantized=False, xi2=True, seed=SEED,
        gamma=None, theta=None, controller=True):
    """The arm scenarios S0-S4 (docs/papers/liu2024.md) stepped directly in Python.

    Parameters
    ----------
    c0 : float
        Control-gain uncertainty of the plant.
    mu : float
        Controller time constant [s].
    h : float
        Sample time [s]; u is held over each sample.
    stop : float
        Stop time [s].
    noise, quantized : bool
        S2 (random d1-d3) / S3 (quantized measurement, d1 only).
    xi2 : bool
        Keep the small noise 0.01 sin 0.8t on z2 (False: S4).
    seed : int
        Seed of the random sources.
    gamma, theta : array_like, optional
        Observer offsets (default 0).
    controller : bool
        False: u = 0 (S0).

    Returns
    -------
    t : numpy.ndarray, shape (K,)
        Sample times [s].
    y : numpy.ndarray, shape (K, 2)
        True output.
    u : numpy.ndarray, shape (K,)
        Control.
    """
    plant = continuum_arm(c0)
    law = AntiInterferenceController(A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE, 2, mu, gamma, theta)
    d1 = BandLimitedWhiteNoise(3.0 if noise or quantized else 0.0, 0.05, seed)
    d2 = BandLimitedWhiteNoise(10.0 if noise else 0.0, 0.1, seed)
    d3 = BandLimitedWhiteNoise(1e-4 if noise else 0.0, 0.2, seed)

    def phi(t):
        return _phi_det(t) + d1(t)[0]

    def z(t, y):
        if quantized:
            return quantize(y, np.array([0.5, 0.05]))
        xi = np.array([1 + 10 * math.sin(3 * t) + d2(t)[0],
                       (0.01 * math.sin(0.8 * t) if xi2 else 0.0) + d3(t)[0]])
        return y + xi

    n = int(round(stop / h))
    t = np.arange(n + 1) * h
    Y, U = np.empty((n + 1, 2)), np.zeros(n + 1)
    Y[0] = plant.y
    u = law.output(z(0.0, plant.y)) if controller else np.zeros(1)
    U[0] = u[0]
    for k in range(n):
        plant.step(u, phi(t[k]), h)
        Y[k + 1] = plant.y
        if controller:
            zk = z(t[k + 1], Y[k + 1])
            law.step(zk, h)
            u = law.output(zk)
            U[k + 1] = u[0]
    return t, Y, U


def motor(law="liu", mu=0.01, h=1e-3, stop=30.0, seed=SEED, random=True):
    """The stepper-motor experiment (paper section 5.2) with the clamp on [10, 20) s.

    Parameters
    ----------
    law : {"liu", "ref22"}
        The proposed law or the static feedback of the paper's reference [22].
    mu : float
        Controller time constant [s] (proposed law).
    h : float
        Sample time [s].
    stop : float
        Stop time [s].
    seed : int
        Seed of the random parts.
    random : bool
        Include the random parts of f and xi.

    Returns
    -------
    t : numpy.ndarray, shape (K,)
        Sample times [s].
    e : numpy.ndarray, shape (K,)
        theta - pi/3 [rad].
    u : numpy.ndarray, shape (K,)
        Control.
    """
    plant = StepperMotor()
    ref = np.array([THETA_REF, 0.0, 0.0])
    ctrl = (AntiInterferenceController(AM, BM, BM, np.eye(3), 3, mu) if law == "liu"
            else StateFeedback(K_REF22, ref))
    d = BandLimitedWhiteNoise(np.array([1e-3, 1e-4, 1e-4, 1e-6]) * (1.0 if random else 0.0), 0.1, seed, 4)

    def clamp(t):
        return 10.0 <= t < 20.0

    def f(t):
        return (1 + 0.2 * math.sin(t) + 0.1 * math.sin(0.3 * t) + d(t)[0]) * (10.0 if clamp(t) else 1.0)

    def z(t):
        dd = d(t)
        if clamp(t):
            xi = [1 + 0.9 * math.sin(0.9 * t) + 10 * dd[1], 3 + 2 * math.sin(1.1 * t) + 10 * dd[2],
                  0.03 + 0.02 * math.sin(0.8 * t) + dd[3]]
        else:
            xi = [0.1 + 0.1 * math.sin(0.8 * t) + dd[1], 0.2 + 0.1 * math.sin(1.1 * t) + dd[2],
                  0.02 + 0.01 * math.sin(0.7 * t) + dd[3]]
        return plant.y_abs + np.array(xi)

    def out(zk):
        return ctrl.output(zk - ref) if law == "liu" else ctrl.output(zk)

    n = int(round(stop / h))
    t = np.arange(n + 1) * h
    E, U = np.empty(n + 1), np.empty(n + 1)
    E[0] = plant.x[0]
    u = out(z(0.0))
    U[0] = u[0]
    for k in range(n):
        plant.step(u, f(t[k]), h)
        E[k + 1] = plant.x[0]
        zk = z(t[k + 1])
        if law == "liu":
            ctrl.step(zk - ref, h)
        u = out(zk)
        U[k + 1] = u[0]
    return t, E, U
