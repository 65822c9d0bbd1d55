"""Write the QCM systems (.ssd) and parameter sets (.ssv) of this folder.

    python -m ssp.qcm.make

Systems (Gauss-Seidel, 1 ms communication step = the EKF/controller sample time; the plant takes
two RK4 sub-steps of 0.5 ms per step internally, so no multi-rate is needed), paper Fig. 2:

    s1_dob.ssd  robot A (n = 4), step references, tip push (0.1, 0.1) N on [20, 28) s, EKF-DOB
    s1_pid.ssd  the same with the PID-like baseline
    s2_dob.ssd  robot B (n = 7), minimum-jerk trajectory, tip load (0, -0.2) N on [20, 30) s, EKF-DOB
    s2_pid.ssd  the same with the PID-like baseline

Signal flow: plant.q + noise.y -> sum (y = q + w) -> ekf.y; ekf.(q_hat, qd_hat, xi_hat) and
reference -> controller -> plant.tau; controller.tau_dob -> ekf.tau_dob (used in the EKF's next
prediction); tip (Window2, offsets) -> plant.F_tip. Components are listed plant first: it steps
with tau_k and F_tip(t_k) held, then the sources move to t_k+1, then the EKF and the control law
take sample k+1 (see fmus/ekf_dob.py). Noise: WhiteNoise, power = sigma^2 Ts, Ts = 1 ms, seed 1.

Parameter sets: the authors' EKF constants (s1_paper, s2_paper), a 50 ms actuator lag (lag50,
for either S2 system), the S3 tuning variants over s1_dob (s3_*.ssv, run for 20 s), and the
hold-back clamp (clamp.ssv: an (8, 8) N tip load the saturated xi^ cannot balance, 3..5 s).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from dobsim.controllers.ekf_dob import bench_tuning, paper_tuning
from dobsim.plants import qcm
from dobsim.ssp._writer import System, write_ssv

HERE = Path(__file__).resolve().parent
STEP = 1e-3
STOP = 40.0
SEED = 1
S3_STOP = 20.0
TIP = {"s1": (20.0, 28.0, [0.1, 0.1]), "s2": (20.0, 30.0, [0.0, -0.2])}
CLAMP = (3.0, 5.0, [8.0, 8.0])

# S3 variants of the bench tuning (spec section 8): name -> (description, Q_xi factor, R factor,
# extra parameters)
S3_VARIANTS = {
    "none": ("bench tuning", 1.0, 1.0, {}),
    "qxi_1e-4": ("Q_xi x 1e-4", 1e-4, 1.0, {}),
    "qxi_0.01": ("Q_xi x 0.01", 1e-2, 1.0, {}),
    "qxi_0.1": ("Q_xi x 0.1", 1e-1, 1.0, {}),
    "qxi_10": ("Q_xi x 10", 10.0, 1.0, {}),
    "qxi_100": ("Q_xi x 100", 100.0, 1.0, {}),
    "r_0.1": ("R x 0.1", 1.0, 0.1, {}),
    "r_100": ("R x 100", 1.0, 100.0, {}),
    "published_sign": ("published (+) sign in dM^-1/dq", 1.0, 1.0, {"ekf.published_sign": 1.0}),
    "cmax_0.02": ("c_max = 0.02 instead of 0.2", 1.0, 1.0, {"ekf.c_max": [0.02] * 4}),
}


def robot(scenario):
    true = qcm.robot_a() if scenario == "s1" else qcm.robot_b()
    return true, true.kind[true.perm]


def closed_loop(scenario, controller):
    true, kind = robot(scenario)
    n = true.n
    what = ("robot A (n = 4, SCARA-like QCM), step references, tip push 0.1 N" if scenario == "s1" else
            "robot B (n = 7, Bionic-Soft-Arm stand-in), minimum-jerk trajectory, tip load 0.2 N")
    ctrl = "EKF disturbance observer + DOB control law (eqs. 6-18)" if controller == "dob" else \
        "PID-like baseline (spec section 5)"
    s = System(f"{scenario}_{controller}", f"Mueller, Veil & Sawodny 2020, {what}; {ctrl}; 1 ms sample",
               stop=STOP, step=STEP, master="gauss-seidel",
               divergence_limit=1e3)  # |q|, |q'| stay below 100 in stable runs (spec section 8)
    s.component("plant", "QcmPlantA" if n == 4 else "QcmPlantB")
    t_on, t_off, F = TIP[scenario]
    s.component("tip", "Window2", {"t_on": t_on, "t_off": t_off, "offset_on": F, "offset_off": [0.0, 0.0]})
    s.component("noise", f"WhiteNoise{n}", {"power": (qcm.noise_sigma(true) ** 2 * STEP).tolist(),
                                            "Ts": STEP, "seed": SEED})
    s.component("sum", f"Sum{n}", {"k1": 1.0, "k2": 1.0, "k3": 0.0})
    s.component("reference", f"QcmReference{n}")
    s.connect("tip.y", "plant.F_tip")
    s.connect("plant.q", "sum.u1").connect("noise.y", "sum.u2")
    if controller == "dob":
        s.component("ekf", f"EkfDob{n}")
        s.component("controller", f"QcmController{n}")
        s.connect("sum.y", "ekf.y")
        for a, b in (("q_hat", "q_hat"), ("qd_hat", "qd_hat"), ("xi_hat", "xi_hat")):
            s.connect(f"ekf.{a}", f"controller.{b}")
        s.connect("controller.tau_dob", "ekf.tau_dob")
    else:
        s.component("controller", f"PidLike{n}")
        s.connect("sum.y", "controller.y")
    for r in ("q_des", "qd_des", "qdd_des"):
        s.connect(f"reference.{r}", f"controller.{r}")
    s.connect("controller.tau", "plant.tau")
    return s


def tuning_values(n, kind, Qxi_factor=1.0, R_factor=1.0):
    """ekf.Q / R / P0 of the bench tuning scaled like spec S3 (P0 = diag(R, 1e-2, Q_xi))."""
    Q, R, P0 = bench_tuning(kind)
    Q[2 * n:] *= Qxi_factor
    R = R * R_factor
    P0 = np.concatenate([R, P0[n:2 * n], Q[2 * n:]])
    return {"ekf.Q": Q, "ekf.R": R, "ekf.P0": P0}


def main():
    for scenario in ("s1", "s2"):
        for controller in ("dob", "pid"):
            closed_loop(scenario, controller).write(HERE / f"{scenario}_{controller}.ssd")
    for scenario, n in (("s1", 4), ("s2", 7)):
        Q, R, P0 = paper_tuning(n)
        write_ssv(HERE / f"{scenario}_paper.ssv", f"the authors' EKF constants ({'Scara' if n == 4 else 'BSA'}.slx)",
                  {"ekf.Q": Q, "ekf.R": R, "ekf.P0": P0})
    write_ssv(HERE / "lag50.ssv", "actuator lag T_a = 50 ms instead of 10 ms", {"plant.Ta": 0.05})
    _, kind = robot("s1")
    for name, (descr, fq, fr, extra) in S3_VARIANTS.items():
        values = tuning_values(4, kind, fq, fr)
        values.update(extra)
        write_ssv(HERE / f"s3_{name}.ssv", f"S3 EKF tuning sensitivity: {descr}", values)
    t_on, t_off, F = CLAMP
    write_ssv(HERE / "clamp.ssv", f"arm held back: tip load {F} N on [{t_on:g}, {t_off:g}) s",
              {"tip.t_on": t_on, "tip.t_off": t_off, "tip.offset_on": F})


if __name__ == "__main__":
    main()
