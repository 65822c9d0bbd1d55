"""Write the paper-001 (flexible joint, DO-based finite-time SMC) systems and parameter sets.

    python -m ssp.flexjoint.make

Systems (spec section 4): c1 (case 1 base, literal law), baseline_smc (the same plant and disturbance
under the plain SMC without observer), c2 (2nd-order DO; the other orders/poles/gains are .ssv sets),
c3 (the base loop at the step the stiffest sweep point needs; the sweeps are .ssv sets), c4 (exact
transform of (12)), c5 (case 2, adaptive law (7)-(8); its variants are .ssv sets).

Communication step. Every loop is Gauss-Seidel with the order plant -> source -> controller: the
plant steps with u_k, v(t_k) held, then the controller reads x_{k+1} and integrates its observers
along the line x_k -> x_{k+1} (first-order hold) with u_k held, exactly (matrix exponential), so the
observer poles (-50 .. -100) and gains (up to 1.25e5) set no step limit and cost no accuracy. What
remains is the zero-order hold of u: the sliding variable's fastest closed-loop rate is
lambda = k_l + k_s / eps inside the boundary layer (k_l + k_s/eps for case 1, k2 + k1/eps for case 2),
and we keep h lambda <= ~0.15 where the metric needs accuracy, h lambda <= 1 (stable; ZOH deadbeat
at 1) at the extreme sweep points:
    c1, c4, baseline       h = 1e-3 s   lambda = 150   (k_l = 500 in c4: 600, h lambda = 0.6)
    c2 (DO orders/poles)   h = 5e-4 s   lambda = 150; DO poles up to 100: h s_j <= 0.05, which the
                                        1e-5-level RMS DO error of the 3rd-order DO with poles -100
                                        needs (at 1e-3 s it reads 5.8e-6 instead of 6.9e-6)
    c3 (sweeps)            h = 1e-4 s   lambda up to 1.0e4 (k_s = 500): h lambda = 1.0
    c5 (case 2)            h = 1e-4 s   lambda = k2 + k1/eps + c1 = 1e3 .. 1e4 (k1 = 100): h lambda <= 1.0
Against the spec's continuous RK4 reference (dt = 1e-4), h = 1e-3 changes the case-1 base metrics by
< 1 % (see tests/test_flexjoint_fmu.py).
"""
from __future__ import annotations

from pathlib import Path

from dobsim.ssp._writer import System, write_ssv

HERE = Path(__file__).resolve().parent
STOP = 10.0
INTEGER_PARAMETERS = ("order", "full_cancel", "adaptive", "cos_known", "input_hold")
ORDER = ["plant", "disturbance", "controller"]  # plant steps with v(t_k); controller sees x_{k+1}


def _six(*vals):
    return list(vals) + [0.0] * (6 - len(vals))


V_SINE = {"amplitude": _six(0.5), "omega": _six(1.0)}   # v(t) = 0.5 sin t (spec's choice, T8)
W_SINE = {"amplitude": _six(1.0), "omega": _six(1.0)}   # w(t) = sin t in d1 = x2 sin t + x1^2


def case1(name, title, step=1e-3, controller="FlexjointSmcDo", plant=None, ctrl=None):
    s = System(name, f"Paper 001 case 1 (flexible joint), {title}; Gauss-Seidel, step {step:g} s",
               stop=STOP, step=step, master="gauss-seidel", order=ORDER)
    s.component("plant", "FlexibleJoint", {"Delta": 0.1, "x0": [0.5, 0.0, 0.0, 0.0], **(plant or {})})
    s.component("disturbance", "SineSum", V_SINE)
    s.component("controller", controller, ctrl or {})
    s.connect("plant.x", "controller.x")
    s.connect("controller.u", "plant.u")
    s.connect("disturbance.y", "plant.v")
    return s


def case2(name="c5", step=1e-4):
    s = System(name, f"Paper 001 case 2 (partly unknown 2-state system, adaptive law (7)-(8)), theta = (2, 1), "
               f"rho = 10, k1 = 10, k2 = 0, c1 = 10, alpha = 1, eps = 0.01; Gauss-Seidel, step {step:g} s",
               stop=STOP, step=step, master="gauss-seidel", order=ORDER)
    s.component("plant", "StrictFeedback2", {"theta": [2.0, 1.0], "x0": [0.1, 0.0]})
    s.component("disturbance", "SineSum", W_SINE)
    s.component("controller", "AdaptiveSmcDo", {"c1": 10.0, "alpha": 1.0, "k1": 10.0, "k2": 0.0,
                                                "eps": 0.01, "l1": [100.0, 20.0], "rho": 10.0})
    s.connect("plant.x", "controller.x")
    s.connect("controller.u", "plant.u")
    s.connect("disturbance.y", "plant.w")
    return s


def systems():
    return [
        case1("c1", "base: Delta = 0.1, 3rd-order DOs with poles -50, surface poles -5, k_l = 50, k_s = 5, "
              "alpha = 5, eps = 0.05, literal law (4), v = 0.5 sin t"),
        case1("baseline_smc", "plain SMC without observer (estimates fixed at 0), otherwise as c1",
              controller="FlexjointSmc"),
        case1("c2", "2nd-order DOs with poles -50, -50, otherwise as c1", step=5e-4, ctrl={"order": 2}),
        case1("c3", "base loop of the one-parameter sweeps (k_l, k_s, surface poles, alpha, eps)", step=1e-4),
        case1("c4", "exact transform of (12) (variant C4), controller nominal model of the same transform "
              "(a1 = K^2/(IJ), a3 = -K/J, b = K/(IJ))", plant={"exact": 1},
              ctrl={"a1": 5000.0, "a3": -50.0, "b": 50.0}),
        case2(),
    ]


def _pad(*vals):
    return list(vals) + [0.0] * (4 - len(vals))


def parameter_sets():
    """{file stem: {component.variable: value}} -- each a variation of one system (the stem's prefix)."""
    sets = {
        "c1_delta_minus": {"plant.Delta": -0.1},
        "c1_delta_zero": {"plant.Delta": 0.0},
        "c1_full_cancel": {"controller.full_cancel": 1},
        # C2 over c2 (order 2, poles 50 50)
        "c2_r3_p50": {"controller.order": 3},
        "c2_r2_p25_75": {"controller.do_poles": _pad(25.0, 75.0, 0.0)},
        "c2_r3_p25_75": {"controller.order": 3, "controller.do_poles": _pad(25.0, 75.0, 75.0)},
        "c2_r2_p100": {"controller.do_poles": _pad(100.0, 100.0, 0.0)},
        "c2_r3_p100": {"controller.order": 3, "controller.do_poles": _pad(100.0, 100.0, 100.0)},
        "c2_paper_100_20": {"controller.l2": _pad(100.0, 20.0), "controller.l4": _pad(100.0, 20.0)},
        "c2_paper_100_1875": {"controller.l2": _pad(100.0, 1875.0), "controller.l4": _pad(100.0, 1875.0)},
        # C4
        "c4_kl_500": {"controller.k_l": 500.0},
        # C5 over c5
        "c5_no_adaptation": {"controller.adaptive": 0},
        "c5_cos_known": {"controller.cos_known": 1},
        "c5_k1_100": {"controller.k1": 100.0},
        "c5_c1_100": {"controller.c1": 100.0},
        "c5_c1_1000": {"controller.c1": 1000.0},
        "c5_alpha_10": {"controller.alpha": 10.0},
        "c5_alpha_100": {"controller.alpha": 100.0},
    }
    # C3 over c3: one parameter at a time from the base
    for v in (10, 200, 1000):
        sets[f"c3_kl_{v}"] = {"controller.k_l": float(v)}
    for v in (0, 50, 500):
        sets[f"c3_ks_{v}"] = {"controller.k_s": float(v)}
    for v in (2, 10, 20):
        sets[f"c3_poles_{v}"] = {"controller.surface_poles": [float(v)] * 3}
    for v in (1, 20, 100):
        sets[f"c3_alpha_{v}"] = {"controller.alpha": float(v)}
    for v in ("0.005", "0.5"):
        sets[f"c3_eps_{v}"] = {"controller.eps": float(v)}
    return sets


def main():
    for s in systems():
        s.write(HERE / f"{s.name}.ssd")
    integers = {f"controller.{k}" for k in INTEGER_PARAMETERS}
    for stem, values in parameter_sets().items():
        write_ssv(HERE / f"{stem}.ssv", stem, values, integers=integers)


if __name__ == "__main__":
    main()
