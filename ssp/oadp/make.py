"""Write the OADP systems (.ssd) and parameter sets (.ssv) of this folder.

    python -m ssp.oadp.make

Systems (1 ms communication step = the controller's sample time, Gauss-Seidel, 300 s):
    oadp.ssd   critic-only OADP + nonlinear DOB (spec sections 1-5)
    ac2nn.ssd  the two-network actor-critic baseline with the same observer (spec section 6)

Component order (listed so; the master's dependency order keeps it): the plant steps first
with tau_k and d0(t_k) held; then the sources move to t_k+1; then the observer and the controller
take sample k+1 from q(t_k+1) (see fmus/oadp_controller.py). The probing signal is its own
source, switched off at 200 s by a Window2.

Parameter sets: probing amplitude A (spec section 8 study), the time-term-free critic (B4),
plant friction (B6), plant parameters +20 % (B8), AC2NN with A = 1.
"""
from __future__ import annotations

import math
from pathlib import Path

from dobsim.ssp._writer import System, write_ssv

HERE = Path(__file__).resolve().parent
STEP = 1e-3
STOP = 300.0
T_PROBE_OFF = 200.0
REFERENCE = {"amplitude": [3.0, 3.0], "omega": [0.1, 0.1], "phase": [0.0, math.pi / 2]}   # 3 sin 0.1t, 3 cos 0.1t
D0 = {"amplitude": [0.5, 0.5], "omega": [1.0, 1.0], "phase": [0.0, math.pi / 2]}          # 0.5 sin t, 0.5 cos t
PROBING_AMPLITUDES = (0.3, 1.0, 10.0, 30.0)
SEED = 7


def closed_loop(name, controller_model, title, controller_params=None):
    s = System(name, f"Trinh, Vu & Nguyen 2021, 2-DOF arm, {title}; q_d = (3 sin 0.1t, 3 cos 0.1t), "
               "d0 = (0.5 sin t, 0.5 cos t), probing A = 10 N m for t < 200 s; 1 ms sample",
               stop=STOP, step=STEP, master="gauss-seidel")
    s.component("plant", "PlanarArm2", {"q0": [0.5, 2.5], "qdot0": [0.0, 0.0]})
    s.component("reference", "HarmonicSource2", REFERENCE)
    s.component("disturbance", "HarmonicSource2", D0)
    s.component("probing", "OadpProbing", {"A": 10.0})
    s.component("probing_switch", "Window2", {"t_on": 0.0, "t_off": T_PROBE_OFF, "gain_on": 1.0, "gain_off": 0.0})
    s.component("observer", "NonlinearDob", {"kd": 150.0})
    s.component("controller", controller_model, {"seed": SEED, **(controller_params or {})})
    s.connect("disturbance.y", "plant.d0")
    s.connect("controller.tau", "plant.tau")
    s.connect("probing.n", "probing_switch.u")
    for block in ("observer", "controller"):
        s.connect("plant.q", f"{block}.q").connect("plant.qdot", f"{block}.qdot")
        s.connect("reference.y", f"{block}.qd").connect("reference.dy", f"{block}.qd_dot")
    s.connect("observer.d_hat", "controller.d_hat")
    s.connect("probing_switch.y", "controller.n")
    s.connect("controller.tau", "observer.u")
    return s


def main():
    closed_loop("oadp", "OadpController", "critic-only OADP (eq. 18, 26) + nonlinear DOB (eqs. 20-24)",
                {"alpha1": 800.0, "alpha2": 5e-3}).write(HERE / "oadp.ssd")
    closed_loop("ac2nn", "Ac2nnController", "two-network actor-critic baseline (spec section 6) + nonlinear DOB",
                {"alpha_c": 800.0, "alpha_a": 1.0}).write(HERE / "ac2nn.ssd")
    for A in PROBING_AMPLITUDES:
        write_ssv(HERE / f"probing_A{A:g}.ssv", f"probing amplitude A = {A:g} N m", {"probing.A": A})
    write_ssv(HERE / "no_time_term.ssv", "critic without the explicit dPhi/dt term (spec B4)",
              {"controller.time_term": 0.0})
    write_ssv(HERE / "friction.ssv", "plant friction F = diag(2,1) q' + diag(1,0.5) tanh(10 q') (spec B6)",
              {"plant.friction": 1.0})
    from dobsim.plants.planar_arm2 import A_NOMINAL
    write_ssv(HERE / "plant_plus20.ssv", "plant a1..a5 +20 % against the controller's nominal model (spec B8)",
              {"plant.a": [1.2 * v for v in A_NOMINAL]})


if __name__ == "__main__":
    main()
