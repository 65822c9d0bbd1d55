"""Write the Liu 2024 systems (.ssd) and parameter sets (.ssv) of this folder.

    python -m ssp.liu2024.make

Communication steps (spec section 4, solver notes). The closed loop's fast pole is -(c0 + k)/mu
(k = 0.495 for the arm, 1 for the motor). The controller has direct feedthrough z -> u and u is held
over a step, so the master integrates that pole explicitly with the factor g = h (c0 + k)/mu. We keep
g <= 0.26 (the spec asks for h <= 0.4 mu/(c0 + k)), with h dividing the noise sample times
(0.05, 0.1, 0.2 s) so every noise switch falls on a communication point. The spec's cap h <= 1e-4 s for
noisy and quantized cases is kept for S2 and S3: the quantizer switches at state-dependent times,
which the master only sees at communication points (S3's max|y| moves by 7 % between 1e-4 and
2.5e-4 s; S1/S1b's by < 1e-4 relative between g = 0.05 and g = 0.8, measured with studies/liu2024/direct.py).
tests/test_liu2024_fmi.py checks the convergence in h and Jacobi against Gauss-Seidel.
    S0 (no controller)            1e-3 s   (plant alone; RK4 inside the FMU)
    S1  c0 = 0,  mu = 5e-3        2e-3 s   g = 0.198
    S1b c0 = 10, mu = 5e-3        1.25e-4 s g = 0.26 (spec bound 1.9e-4 s)
    S2, S3 c0 = 10, mu = 5e-3     1e-4 s   g = 0.21
    S4  c0 = 0, mu down to 1e-4   5e-5 s   g = 0.25 at mu = 1e-4 (reproduce uses 2e-3 / 2.5e-4 for
                                           the mu = 0.01 / 0.001 sets: g = 0.1 / 0.12)
    motor, mu = 1e-2, k = 1       2e-3 s   g = 0.2
"""
from __future__ import annotations

import math
from pathlib import Path

from dobsim.ssp._writer import System, write_ssv

HERE = Path(__file__).resolve().parent
K_ARM = 2 / 4.04  # k = (LD)^+ L B = [0.2 2]/4.04 . [0 1 3]_{1:2} = 0.49505

PHI = {"offset": 0.2, "amplitude": [0.5, 1.0, 0, 0, 0, 0], "omega": [0.7, 1.3, 0, 0, 0, 0],
       "phase": [0, math.pi / 2, 0, 0, 0, 0]}              # 0.2 + 0.5 sin 0.7t + cos 1.3t
XI1 = {"offset": 1.0, "amplitude": [10.0, 0, 0, 0, 0, 0], "omega": [3.0, 0, 0, 0, 0, 0]}   # 1 + 10 sin 3t
XI2 = {"amplitude": [0.01, 0, 0, 0, 0, 0], "omega": [0.8, 0, 0, 0, 0, 0]}                  # 0.01 sin 0.8t

# Band-limited white noise (spec section 4): power, Ts; seeds recorded here and in the .ssv files
D1 = {"power": 3.0, "Ts": 0.05}
D2 = {"power": 10.0, "Ts": 0.1}
D3 = {"power": 1e-4, "Ts": 0.2}
SEEDS = (1, 2, 3)


def _six(*vals):
    return list(vals) + [0.0] * (6 - len(vals))


def arm_system(name, title, c0, step, controller=True, noise=False, quantized=False, xi2=True, mu=0.005):
    desc = (f"Liu et al. 2024 section 5.1, {title}; c0 = {c0}, mu = {mu}; communication step {step:g} s "
            f"(fast pole -(c0+k)/mu = {-(c0 + K_ARM) / mu:.0f} 1/s, h (c0+k)/mu = {step * (c0 + K_ARM) / mu:.3f})"
            if controller else
            f"Liu et al. 2024 section 5.1, {title}; c0 = {c0}; communication step {step:g} s (plant alone)")
    s = System(name, desc, stop=20.0, step=step, master="gauss-seidel")
    s.component("plant", "ContinuumArm", {"c0": c0, "x0": [1.0, 1.0, 1.0]})
    s.component("phi", "SineSum", PHI)
    if noise or quantized:
        s.component("d1", "WhiteNoise", {**D1, "seed": SEEDS[0]})
        s.component("f", "Sum", {})
        s.connect("phi.y", "f.u1").connect("d1.y", "f.u2").connect("f.y", "plant.phi")
    else:
        s.connect("phi.y", "plant.phi")
    if not controller:
        return s
    s.component("ctrl", "Liu2024Controller", {"mu": mu})
    if quantized:   # z = Q(y), no additive noise
        s.component("quant", "Quantizer2", {"h": [0.5, 0.05]})
        s.connect("plant.y", "quant.u").connect("quant.y", "ctrl.z")
    else:
        s.component("xi1", "SineSum", XI1)
        s.component("z", "Sum2", {})
        s.connect("plant.y", "z.u1").connect("xi1.y", "z.u2[1]")
        if xi2:
            s.component("xi2", "SineSum", XI2)
            s.connect("xi2.y", "z.u2[2]")
        if noise:
            s.component("d2", "WhiteNoise", {**D2, "seed": SEEDS[0]})
            s.component("d3", "WhiteNoise", {**D3, "seed": SEEDS[0]})
            s.connect("d2.y", "z.u3[1]").connect("d3.y", "z.u3[2]")
        s.connect("z.y", "ctrl.z")
    s.connect("ctrl.u", "plant.u")
    return s


def motor_system(name, law):
    title = "proposed law (13)+(22), mu = 0.01" if law == "liu" else "reference [22] law u = -[1 1.5 2.1](z - x*)"
    s = System(name, f"Liu et al. 2024 section 5.2 motor with clamp fault on [10, 20) s, {title}; "
                     "communication step 2e-3 s (fast pole -(c0+k)/mu = -100 1/s, h k/mu = 0.2)",
               stop=30.0, step=2e-3, master="gauss-seidel")
    s.component("plant", "StepperMotor", {})
    if law == "liu":
        s.component("ctrl", "Liu2024Controller3", {"mu": 0.01, "x_ref": [math.pi / 3, 0.0, 0.0]})
    else:
        s.component("ctrl", "StateFeedbackController", {"K": [1.0, 1.5, 2.1], "x_ref": [math.pi / 3, 0.0, 0.0]})
    # f = (1 + 0.2 sin t + 0.1 sin 0.3t + d1) x (10 during the clamp)
    s.component("f0", "SineSum", {"offset": 1.0, "amplitude": _six(0.2, 0.1), "omega": _six(1.0, 0.3)})
    s.component("d", "WhiteNoise4", {"power": [1e-3, 1e-4, 1e-4, 1e-6], "Ts": 0.1, "seed": SEEDS[0]})
    s.component("fsum", "Sum", {})
    s.component("clamp", "Window", {"t_on": 10.0, "t_off": 20.0, "gain_on": 10.0, "gain_off": 1.0})
    s.connect("f0.y", "fsum.u1").connect("d.y[1]", "fsum.u2").connect("fsum.y", "clamp.u")
    s.connect("clamp.y", "plant.f")
    # xi: normal [0.1 + 0.1 sin 0.8t, 0.2 + 0.1 sin 1.1t, 0.02 + 0.01 sin 0.7t] + [d2, d3, d4]
    #     clamp  [1 + 0.9 sin 0.9t, 3 + 2 sin 1.1t, 0.03 + 0.02 sin 0.8t] + [10 d2, 10 d3, d4]
    s.component("xinormal", "Window3", {"gain_on": 0.0, "gain_off": 1.0, "offset_off": [0.1, 0.2, 0.02]})
    s.component("xiclamp", "Window3", {"gain_on": 1.0, "gain_off": 0.0, "offset_on": [1.0, 3.0, 0.03]})
    for j, (a, w) in enumerate([(0.1, 0.8), (0.1, 1.1), (0.01, 0.7)], 1):
        s.component(f"xin{j}", "SineSum", {"amplitude": _six(a), "omega": _six(w)})
        s.connect(f"xin{j}.y", f"xinormal.u[{j}]")
    for j, (a, w) in enumerate([(0.9, 0.9), (2.0, 1.1), (0.02, 0.8)], 1):
        s.component(f"xic{j}", "SineSum", {"amplitude": _six(a), "omega": _six(w)})
        s.connect(f"xic{j}.y", f"xiclamp.u[{j}]")
    s.component("dclamp", "Window3", {"gain_on": 9.0, "gain_off": 0.0})   # extra 9 d2, 9 d3 in the clamp
    s.component("xi", "Sum3", {})
    s.component("z", "Sum3", {})
    s.connect("d.y[2]", "dclamp.u[1]").connect("d.y[3]", "dclamp.u[2]")
    s.connect("xinormal.y", "xi.u1").connect("xiclamp.y", "xi.u2")
    for j in (1, 2, 3):
        s.connect(f"d.y[{j + 1}]", f"xi.u3[{j}]")
    s.connect("plant.y", "z.u1").connect("xi.y", "z.u2").connect("dclamp.y", "z.u3")
    s.connect("z.y", "ctrl.z").connect("ctrl.u", "plant.u")
    return s


def systems():
    return [
        arm_system("s0", "S0: u = 0 (controller disconnected), Fig. 3", 0.0, 1e-3, controller=False),
        arm_system("s1", "S1: deterministic signals, Fig. 4", 0.0, 2e-3),
        arm_system("s1b", "S1b: deterministic signals", 10.0, 1.25e-4),
        arm_system("s2", "S2: random d1 (phi), d2 (xi1), d3 (xi2), Fig. 5", 10.0, 1e-4, noise=True),
        arm_system("s3", "S3: phi + d1, z = quantized y, Fig. 6", 10.0, 1e-4, quantized=True),
        arm_system("s4", "S4: xi2 = 0, mu from the .ssv sets (0.01, 0.001, 0.0001), Figs. 7-9", 0.0, 5e-5,
                   xi2=False, mu=1e-4),
        motor_system("motor_liu", "liu"),
        motor_system("motor_ref22", "ref22"),
    ]


def parameter_sets():
    """{file name: (set name, values)}."""
    sets = {}
    for seed in SEEDS[1:]:
        vals = {"d1.seed": seed, "d2.seed": seed, "d3.seed": seed}
        sets[f"s2_seed{seed}.ssv"] = (f"S2 noise seeds {seed}", vals)
        sets[f"s3_seed{seed}.ssv"] = (f"S3 noise seed {seed}", {"d1.seed": seed})
        sets[f"motor_seed{seed}.ssv"] = (f"motor noise seed {seed}", {"d.seed": seed})
    sets["s2_c0_0.ssv"] = ("S2 with c0 = 0 (not claimed by the paper)", {"plant.c0": 0.0})
    sets["s2_no_d1.ssv"] = ("S2 without d1", {"d1.power": 0.0})
    sets["s3_no_d1.ssv"] = ("S3 without d1", {"d1.power": 0.0})
    for mu in ("0.01", "0.001", "0.0001"):
        sets[f"s4_mu{mu}.ssv"] = (f"S4 mu = {mu}", {"ctrl.mu": float(mu)})
    sets["s1_gamma_theta_matched.ssv"] = (
        "S1 with gamma, theta matched to the initial state (y_hat(0) = y(0), u(0) = 0)",
        {"ctrl.gamma": [-1.0], "ctrl.theta": [1.0, 1.0]})
    sets["s1_gamma_theta_other.ssv"] = ("S1 with other gamma, theta", {"ctrl.gamma": [2.0], "ctrl.theta": [-1.0, 0.5]})
    return sets


def main(out_dir=HERE):
    out_dir = Path(out_dir)
    written = []
    for s in systems():
        written.append(s.write(out_dir / f"{s.name}.ssd"))
    for fname, (name, values) in parameter_sets().items():
        written.append(write_ssv(out_dir / fname, name, values))
    return written


if __name__ == "__main__":  # pragma: no cover
    for p in main():
        print(f"wrote {p}")
