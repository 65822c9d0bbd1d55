"""Liu, Meng, Wang 2024 (continuum arm, anti-interference control): every scenario through the
packed systems of ssp/liu2024/, checked against our spec reading and the paper (docs/papers/liu2024.md).

Measured figures: max over t in [4, 20] s of the Euclidean norm |y(t)| (arm); max |theta - pi/3| over
the stated windows (motor). Seeds 1, 2, 3 (recorded in the .ssd/.ssv files). The full study runs at
the SSDs' communication steps (see ssp/liu2024/make.py). ``--quick`` runs one seed of S2/S3, S4 at
mu = 0.01 and 0.001, and uses the larger steps of tests/test_liu2024_fmi.py, under the same tolerances
(the quantized case S3 moves most: 0.051 at 4e-4 s for seed 1, inside the spec band).
"""
from __future__ import annotations

import math
import sys
from functools import partial

import numpy as np

from dobsim.studies._harness import Case, Tol, main as _main, signals
from dobsim.studies.metrics import max_abs

TITLE = "Liu, Meng & Wang 2024 — anti-interference control of a continuum arm and a stepper motor"
PAPER = "liu2024"

# tolerances by check name; QUICK_TOL replaces some under --quick (larger steps)
TOL = {
    "S0 divergence time": Tol("abs", 0.05), "S1": Tol("rel", 0.03), "S1 u(0)": Tol("rel", 0.01),
    "S1 max u": Tol("rel", 0.05), "S1b": Tol("rel", 0.03), "S2 median": Tol("range", (0.068 * 0.8, 0.116 * 1.2)),
    "S2 no d1": Tol("range", (0.068, 0.116)), "S2 c0=0 median": Tol("range", (0.49 * 0.8, 0.66 * 1.2)),
    "S3 median": Tol("range", (0.043 * 0.8, 0.049 * 1.2)), "S3 no d1": Tol("rel", 0.15), "S3 c0=0": Tol("rel", 0.2),
    "S4": Tol("rel", 0.03), "S4 c0=10": Tol("rel", 0.05), "gamma,theta": Tol("rel", 0.01), "motor": Tol("rel", 0.15),
    "claim 0.3": Tol("max", 0.3), "motor claim": Tol("max", 0.05),
}
QUICK_TOL = {}   # the quick steps move no checked value out of its full-study tolerance (measured)


def _tol(name, quick):
    """The tolerance of a check under the full study or --quick."""
    return QUICK_TOL.get(name, TOL[name]) if quick else TOL[name]


def _reduce(res, error=None):
    return signals(res, ("plant.y", "plant.e", "ctrl.u"), matrix=True)


# key, system, ssv, step, quick step, parameters, in the quick subset
RUNS = [
    ("S0", "s0", (), None, None, {}, True),
    ("S1", "s1", (), None, None, {}, True),
    ("S1b", "s1b", (), None, 4e-4, {}, True),
    *[(f"S2/seed{s}", "s2", () if s == 1 else (f"s2_seed{s}.ssv",), None, 5e-4, {}, s == 1) for s in (1, 2, 3)],
    ("S2/no d1", "s2", ("s2_no_d1.ssv",), None, 5e-4, {}, False),
    *[(f"S2 c0=0/seed{s}", "s2", ("s2_c0_0.ssv",) + (() if s == 1 else (f"s2_seed{s}.ssv",)), 1e-3, None, {}, False)
      for s in (1, 2, 3)],
    *[(f"S3/seed{s}", "s3", () if s == 1 else (f"s3_seed{s}.ssv",), None, 4e-4, {}, s == 1) for s in (1, 2, 3)],
    ("S3/no d1", "s3", ("s3_no_d1.ssv",), None, 4e-4, {}, False),
    ("S3 c0=0", "s3", (), 1e-4, 1e-3, {"plant.c0": 0.0}, False),
    ("S4/mu=0.01", "s4", ("s4_mu0.01.ssv",), 2e-3, None, {}, True),
    ("S4/mu=0.001", "s4", ("s4_mu0.001.ssv",), 2.5e-4, 1e-3, {}, True),
    ("S4/mu=0.0001", "s4", ("s4_mu0.0001.ssv",), None, 1e-4, {}, False),
    ("S4 c0=10/mu=0.01", "s4", ("s4_mu0.01.ssv",), 1e-4, 4e-4, {"plant.c0": 10.0}, False),
    ("gamma,theta matched", "s1", ("s1_gamma_theta_matched.ssv",), None, None, {}, True),
    ("gamma,theta other", "s1", ("s1_gamma_theta_other.ssv",), None, None, {}, True),
    ("motor proposed", "motor_liu", (), None, None, {}, True),
    ("motor [22]", "motor_ref22", (), None, None, {}, True),
]


def cases(quick):
    """The study's runs (the quick subset with its larger steps under ``quick``).

    Parameters
    ----------
    quick : bool

    Returns
    -------
    list of Case
    """
    return [Case(key, system, _reduce, ssv=ssv, parameters=params, step=(qstep or step) if quick else step)
            for key, system, ssv, step, qstep, params, in_quick in RUNS if in_quick or not quick]


def _max_y(r, t0=4.0, t1=20.0):
    """max over [t0, t1] of the Euclidean norm of y (arm)."""
    return max_abs(r["time"], r["plant.y"], t0, t1, norm=True)


def _max_comp(r, j, t0=4.0, t1=20.0):
    """max over [t0, t1] of |y_j|."""
    return max_abs(r["time"], r["plant.y"][:, j], t0, t1)


def _motor_windows(r):
    """max |theta - pi/3| on [6, 10), [10, 20), [20, 30], [24, 30] s."""
    t, e = r["time"], r["plant.e"][:, 0]
    return (max_abs(t, e, 6, 10, closed=False), max_abs(t, e, 10, 20, closed=False), max_abs(t, e, 20, 30),
            max_abs(t, e, 24, 30))


def evaluate(results, rep, quick, out):
    """Checks, tables and figures of the Liu study (see the module docstring).

    Parameters
    ----------
    results : dict
        ``run_cases`` output.
    rep : studies._harness.Report
    quick : bool
    out : pathlib.Path
        Folder for the figures.
    """
    R = {k: {**v["data"], "error": v["error"]} for k, v in results.items()}
    figs = _plots(R, out)

    def fig(key, caption):
        if key in figs:
            rep.figure(figs[key], caption)

    T = partial(_tol, quick=quick)
    rep.section("S0: the open loop", "The arm without control (u = 0) is unstable (paper Fig. 3).")
    if "S0" in R:
        r = R["S0"]
        ny = np.linalg.norm(r["plant.y"], axis=1)
        t_big = float(r["time"][np.argmax(ny > 1e3)]) if (ny > 1e3).any() else math.nan
        rep.check("S0 u=0", "first t with |y| > 1e3 [s]", t_big, 1.84, T("S0 divergence time"))
        rep.claim("S0 u=0", "growing response (Fig. 3)", math.isfinite(t_big),
                  f"|y| > 1e3 at t = {t_big:.2f} s; run stopped: {'diverged' if r['error'] else 'no'}", "Fig. 3")
        fig("S0", "Fig. 3 analogue: u = 0, the run stops at the divergence limit")

    rep.section("S1, S1b: nominal disturbance, law (13) + (22)",
                "Claim: after 4 s the output stays within 0.3 (paper, Fig. 4); spec values from our runs of the "
                "same loop outside FMI.")
    if "S1" in R:
        r = R["S1"]
        m = _max_y(r)
        rep.check("S1 c0=0 mu=0.005", "max|y| on [4, 20] s", m, 0.0272, T("S1"))
        rep.check("S1 c0=0 mu=0.005", "max|y| on [4, 20] s", m, 0.3, T("claim 0.3"), source="paper")
        rep.measure("S1 c0=0 mu=0.005", "max|y1|, max|y2| on [4, 20] s", f"{_max_comp(r, 0):.4f}, {_max_comp(r, 1):.4f}",
                    "spec 0.0272, 0.0113")
        u0, umax = abs(r["ctrl.u"][0, 0]), max_abs(r["time"], r["ctrl.u"][:, 0], 4.0)
        rep.check("S1 |u(0)|, max|u| t>=4", "|u(0)|", u0, 99.0, T("S1 u(0)"))
        rep.check("S1 |u(0)|, max|u| t>=4", "max|u| for t >= 4 s", umax, 0.30, T("S1 max u"))
        fig("S1", "Fig. 4 analogue: S1, law (13)+(22), c0 = 0, mu = 0.005")
    if "S1b" in R:
        m = _max_y(R["S1b"])
        rep.check("S1b c0=10", "max|y| on [4, 20] s", m, 0.0143, T("S1b"))
        rep.check("S1b c0=10", "max|y| on [4, 20] s", m, 0.3, T("claim 0.3"), source="paper")

    rep.section("S2, S3: random disturbances and a quantized measurement",
                "Claim: |y| within 0.3 after 4 s (paper, Figs. 5-6). Medians over the seeds run (the spec "
                "gives median and spread over seeds 1-3); the band is the spec spread widened by 20 %.")

    def seeds(prefix, name, spec_med, spec_lo, spec_hi, paper_claim):
        keys = [k for k in R if k.startswith(prefix + "/seed")]
        if not keys:
            return None
        vals = [_max_y(R[k]) for k in sorted(keys)]
        scen = f"{prefix} ({len(vals)} seed{'s' if len(vals) > 1 else ''})"
        rep.check(scen, f"median max|y| (spec median {spec_med}, {spec_lo}-{spec_hi})", float(np.median(vals)),
                  spec_med, T(name))
        if paper_claim:
            rep.check(scen, "largest max|y| over the seeds", max(vals), 0.3, T("claim 0.3"), source="paper")
        return vals

    seeds("S2", "S2 median", 0.089, 0.068, 0.116, True)
    fig("S2/seed1", "Fig. 5 analogue: S2, random d1-d3, c0 = 10 (seed 1)")
    if "S2/no d1" in R:   # d3 is random: judged against the spec's S2 seed spread, not its single draw
        rep.check("S2 without d1 (seed 1)", "max|y| (spec 0.084, one draw; S2 spread)", _max_y(R["S2/no d1"]),
                  0.084, T("S2 no d1"))
    v = seeds("S2 c0=0", "S2 c0=0 median", 0.62, 0.49, 0.66, False)
    if v:
        rep.claim("S2 c0=0 (3 seeds)", "without c0 the bound 0.3 is lost (spec)", min(v) > 0.3,
                  "max|y| " + ", ".join(f"{x:.3f}" for x in v), "spec: > 0.3 for every seed", source="spec")
    seeds("S3", "S3 median", 0.048, 0.043, 0.049, True)
    fig("S3/seed1", "Fig. 6 analogue: S3, quantized z, c0 = 10 (seed 1)")
    if "S3/no d1" in R:
        rep.check("S3 without d1", "max|y| on [4, 20] s", _max_y(R["S3/no d1"]), 0.031, T("S3 no d1"))
    if "S3 c0=0" in R:
        rep.check("S3 c0=0", "max|y| on [4, 20] s", _max_y(R["S3 c0=0"]), 0.50, T("S3 c0=0"))

    rep.section("S4: xi2 = 0, mu from 0.01 to 0.0001",
                "Paper: the residual shrinks with mu (Figs. 7-9). Spec: that holds for y2 alone; |y| is set by "
                "y1, which mu does not reach.")
    s4 = [(mu, R[f"S4/mu={mu}"]) for mu in ("0.01", "0.001", "0.0001") if f"S4/mu={mu}" in R]
    spec_m = {"0.01": 0.0282, "0.001": 0.0283, "0.0001": 0.0283}
    spec_y2 = {"0.01": 0.0054, "0.001": 0.0005, "0.0001": 0.0001}
    for mu, r in s4:
        rep.check(f"S4 xi2=0 mu={mu}", "max|y| on [4, 20] s", _max_y(r), spec_m[mu], T("S4"))
        # spec values printed to one digit: half a unit of the last digit
        rep.check(f"S4 y2 alone mu={mu}", "max|y2| on [4, 20] s", _max_comp(r, 1), spec_y2[mu],
                  Tol("abs", max(0.05 * spec_y2[mu], 5e-5)))
    if len(s4) > 1:
        ms, y2 = [_max_y(r) for _, r in s4], [_max_comp(r, 1) for _, r in s4]
        mus = "/".join(mu for mu, _ in s4)
        rep.claim(f"S4 mu={mus}", "|y| shrinks with mu (paper)", ms[-1] < 0.5 * ms[0],
                  "max|y| " + " / ".join(f"{v:.4f}" for v in ms), "Figs. 7-9",
                  not_reproduced="|y| is dominated by y1, on which mu does not act (spec: 0.0282-0.0283 for "
                                 "every mu)")
        rep.claim(f"S4 y2 alone mu={mus}", "y2 shrinks with mu", all(a > b for a, b in zip(y2, y2[1:])),
                  "max|y2| " + " / ".join(f"{v:.4f}" for v in y2), "spec: 0.0054 / 0.0005 / 0.0001", source="spec")
    for key, caption in (("S4/mu=0.01", "Fig. 7 analogue: S4, mu = 0.01"), ("S4/mu=0.001", "Fig. 8 analogue: S4, mu = 0.001"),
                         ("S4/mu=0.0001", "Fig. 9 analogue: S4, mu = 0.0001")):
        fig(key, caption)
    if "S4 c0=10/mu=0.01" in R:
        rep.check("S4 c0=10 mu=0.01", "max|y| on [4, 20] s", _max_y(R["S4 c0=10/mu=0.01"]), 0.0111, T("S4 c0=10"))

    rep.section("Observer gains gamma, theta", "Claim: they only change the transient (the paper's remark).")
    if "S1" in R:
        base = _max_y(R["S1"])
        for k in ("gamma,theta matched", "gamma,theta other"):
            if k in R:
                rep.check(k, "max|y| on [4, 20] s (reference: S1)", _max_y(R[k]), base, T("gamma,theta"))
                rep.measure(k, "u(0)", float(R[k]["ctrl.u"][0, 0]), "changes with gamma, theta")

    rep.section("Stepper motor: clamp on [10, 20) s",
                "Claim: the proposed law keeps |theta - pi/3| within 0.05 after 6 s; the law of [22] does not "
                "compensate the clamp (paper, Figs. 11-12).")
    spec_motor = {"motor proposed": (0.017, 0.025, 0.023, 0.014), "motor [22]": (0.036, 0.24, 0.12, 0.046)}
    names = ("[6, 10) s", "[10, 20) s", "[20, 30] s", "[24, 30] s")
    for k, ref in spec_motor.items():
        if k not in R:
            continue
        w = _motor_windows(R[k])
        for name, a, b in zip(names, w, ref):
            rep.check(k, f"max|theta - pi/3| on {name}", a, b, T("motor"))
        if k == "motor proposed":
            rep.check(k, "max|theta - pi/3| after 6 s", max(w), 0.05, T("motor claim"), source="paper")
        else:
            rep.claim(k, "does not compensate the clamp", w[1] > 0.05, f"max on [10, 20) s = {w[1]:.3f}",
                      "Fig. 12")
    fig("motor proposed", "Fig. 11 analogue: motor, proposed law, clamp on [10, 20) s")
    fig("motor [22]", "Fig. 12 analogue: motor, law of [22], clamp on [10, 20) s")

    if not quick or len(results) == len(cases(True)):
        rep.section("LMI (24) of Theorem 2", "Paper: feasible for mu in [2e-5, 0.0057] at alpha = 2 sqrt 3 and c0 in "
                    "[0, 4.25]. Spec: infeasible for every mu (cvxpy/Clarabel, margin form).")
        from dobsim.controllers import liu2024_synth as syn
        res = [syn.check_lmi(mu, beta=0.1) for mu in (2e-5, 5e-3, 5.7e-3)]
        feas = [r.feasible for r in res]
        evidence = "feasible at mu = 2e-5, 5e-3, 5.7e-3: " + ", ".join("yes" if f else "no" for f in feas)
        rep.claim("LMI (24), alpha=2sqrt3, c0 in [0,4.25]", "infeasible at every mu (spec)", not any(feas),
                  evidence, "spec: infeasible for every mu", source="spec")
        rep.claim("LMI (24), alpha=2sqrt3, c0 in [0,4.25]", "feasible for mu in [2e-5, 0.0057] (paper)", any(feas),
                  evidence, "Theorem 2, section 5.1",
                  not_reproduced="the LMI is infeasible at the paper's alpha for every mu tried (spec); "
                                 "the closed loops still meet the 0.3 bound")
    _sensitivity(rep, quick)


def _sensitivity(rep, quick):
    """The measured spread of the checked quantities (studies/liu2024/sensitivity.py), in a section of its own."""
    from dobsim.studies.liu2024 import sensitivity as sens
    rep.section("Sensitivity of the checked quantities to the last bit", sens.TEXT)
    rep.stored_sensitivity(sens.table(quick), sens.PERTURBATIONS, sens.WHERE)


def _plots(R, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out.mkdir(parents=True, exist_ok=True)
    written = {}

    def arm(key, fig, title, t1=20.0):
        if key not in R:
            return
        r = R[key]
        f, ax = plt.subplots(figsize=(7, 3.5))
        t = r["time"]
        m = t <= t1
        ax.plot(t[m], r["plant.y"][m, 0], label="$y_1$")
        ax.plot(t[m], r["plant.y"][m, 1], label="$y_2$")
        if key != "S0":
            ax.set_ylim(-0.35, 1.1)
            ax.axhline(0.3, color="k", lw=0.5, ls=":")
            ax.axhline(-0.3, color="k", lw=0.5, ls=":")
            ax.axvline(4, color="k", lw=0.5, ls="--")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("y")
        ax.set_title(f"{fig}: {title}")
        ax.legend()
        ax.grid(alpha=0.3)
        f.tight_layout()
        p = out / f"{fig.lower().replace('. ', '').replace(' ', '')}_{key.split('/')[0].replace(' ', '_')}.png"
        f.savefig(p, dpi=120)
        plt.close(f)
        written[key] = p

    arm("S0", "Fig. 3", "u = 0 (stops at the divergence limit)", t1=3.0)
    arm("S1", "Fig. 4", "S1, law (13)+(22), c0 = 0, mu = 0.005")
    arm("S2/seed1", "Fig. 5", "S2, random d1-d3, c0 = 10 (seed 1)")
    arm("S3/seed1", "Fig. 6", "S3, quantized z, c0 = 10 (seed 1)")
    arm("S4/mu=0.01", "Fig. 7", "S4, xi2 = 0, mu = 0.01")
    arm("S4/mu=0.001", "Fig. 8", "S4, xi2 = 0, mu = 0.001")
    arm("S4/mu=0.0001", "Fig. 9", "S4, xi2 = 0, mu = 0.0001")
    for key, fig, title in (("motor proposed", "Fig. 11", "motor, proposed law, clamp on [10, 20) s"),
                            ("motor [22]", "Fig. 12", "motor, law of [22], clamp on [10, 20) s")):
        if key not in R:
            continue
        r = R[key]
        f, ax = plt.subplots(figsize=(7, 3.5))
        ax.plot(r["time"], r["plant.e"][:, 0] + math.pi / 3, label=r"$\theta$")
        ax.axhline(math.pi / 3, color="k", lw=0.5)
        for s in (0.05, -0.05):
            ax.axhline(math.pi / 3 + s, color="k", lw=0.5, ls=":")
        ax.axvspan(10, 20, color="r", alpha=0.08, label="clamp")
        ax.set_ylim(0.7, 1.4)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(r"$\theta$ [rad]")
        ax.set_title(f"{fig}: {title}")
        ax.legend(loc="lower right")
        ax.grid(alpha=0.3)
        f.tight_layout()
        p = out / f"fig{fig.split()[-1]}_{'motor_liu' if 'proposed' in key else 'motor_ref22'}.png"
        f.savefig(p, dpi=120)
        plt.close(f)
        written[key] = p
    return written


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main([PAPER] + sys.argv[1:]))
