"""Trinh, Vu & Nguyen 2021 (critic-only online ADP + nonlinear disturbance observer, 2-DOF arm):
every scenario through the packed systems of ssp/oadp/, checked against our spec reading and the paper
(docs/papers/oadp.md).

Runs (all 300 s, 1 ms, Gauss-Seidel): the default scenario (probing amplitude A = 10 N m), the
probing-amplitude study (A = 0.3, 1, 30), the variants without the dPhi/dt term, with plant friction
and with plant parameters +20 %, and the AC2NN baseline (A = 10 and A = 1). ``--quick`` runs the
default scenario and AC2NN (A = 10): the same runs as the full study, so the same tolerances.
"""
from __future__ import annotations

import sys
from functools import partial
from pathlib import Path

import numpy as np

from dobsim.studies._harness import Case, Tol, main as _main

TITLE = "Trinh, Vu & Nguyen 2021 — critic-only online ADP with a disturbance observer for a 2-DOF arm"
PAPER = "oadp"

# name, system, .ssv files, description, scoring options
SCENARIOS = [
    ("default", "oadp", (), "OADP, A = 10 N m", {}),
    ("A=0.3", "oadp", ("probing_A0.3.ssv",), "OADP, A = 0.3 N m", {}),
    ("A=1", "oadp", ("probing_A1.ssv",), "OADP, A = 1 N m", {}),
    ("A=30", "oadp", ("probing_A30.ssv",), "OADP, A = 30 N m", {}),
    ("no dPhi/dt", "oadp", ("no_time_term.ssv",), "OADP without the time term", {}),
    ("friction", "oadp", ("friction.ssv",), "OADP, plant friction", {"with_friction": True}),
    ("plant +20%", "oadp", ("plant_plus20.ssv",), "OADP, plant a_i +20 %", {"a_scale": 1.2}),
    ("AC2NN", "ac2nn", (), "AC2NN baseline, A = 10 N m", {}),
    ("AC2NN A=1", "ac2nn", ("probing_A1.ssv",), "AC2NN baseline, A = 1 N m", {}),
]
QUICK = ("default", "AC2NN")
STOP = 300.0

PAPER_OADP = (197, 135, 175, 85, 184, 118, 141, 96)
PAPER_AC2NN = (694, 871, 854, 672, 754, 397, 600, 222)
SPEC_W200 = (5.48, -4.88, 7.54, 4.96, 1.99, 1.00, 2.03, 1.99)
SPEC_CONV = (68, 68, 46, 161, 137, 180, 161, 161)
SPEC_AMPLITUDE = {0.3: (199, 0.38), 1.0: (199, 0.34), 10.0: (180, 0.31), 30.0: (182, 0.30)}
# acceptance (spec section 9): s-block within 5 % of W*, every weight converged by 200 s, |e1| < 5e-3 rad
# after 220 s, RMS ||d_tilde|| in 0.01-0.03 N m after 220 s
# "W": the band of the former per-weight check of W4..W8(200 s) against our reading, now counted over the
# measured ensembles only (section "Sensitivity"; studies/oadp/sensitivity.py)
TOL = {"W": Tol("abs", 0.05), "param error": Tol("abs", 0.02), "e1": Tol("rel", 0.2),
       "d_tilde": Tol("rel", 0.15), "rms e1": Tol("rel", 0.3),
       "accept s-block": Tol("max", 0.05), "accept conv": Tol("max", 200.0), "accept e1": Tol("max", 5e-3),
       "accept d_tilde": Tol("range", (0.01, 0.03)), "paper conv": Tol("abs", 20.0),
       "paper conv range": Tol("range", (85.0, 197.0))}
QUICK_TOL = {}


def _tol(name, quick):
    """The tolerance of a check under the full study or --quick."""
    return QUICK_TOL.get(name, TOL[name]) if quick else TOL[name]


def _reduce(res, error=None, with_friction=False, a_scale=1.0):
    """Section-7 scores on the full-rate signals, and series decimated to every 10 ms."""
    from dobsim.plants.planar_arm2 import A_NOMINAL
    from dobsim.studies.oadp.metrics import disturbance_error, score
    wname = "controller.Wc" if "controller.Wc[1]" in res.names else "controller.W"
    t = res.time
    series = dict(time=t, W=res.vector(wname), q=res.vector("plant.q"), qdot=res.vector("plant.qdot"),
                  qd=res.vector("reference.y"), qd_dot=res.vector("reference.dy"), qd_ddot=res.vector("reference.ddy"),
                  d0=res.vector("disturbance.y"), d_hat=res.vector("observer.d_hat"), tau=res.vector("controller.tau"))
    a = tuple(a_scale * v for v in A_NOMINAL)
    metrics = None
    if error is None or t[-1] >= 220.0:
        args = [series[k] for k in ("q", "qdot", "qd", "qd_dot", "qd_ddot", "d0", "d_hat")]
        metrics = score(t, series["W"], *args, with_friction=with_friction, a=a)
        series["d_tilde"] = disturbance_error(*args, a=a, with_friction=with_friction)
    keep = slice(None, None, 10)
    return dict(metrics=metrics, t_end=float(t[-1]), series={k: np.asarray(v)[keep].copy() for k, v in series.items()})


def cases(quick):
    """The study's runs (``quick``: the default scenario and AC2NN at A = 10).

    Parameters
    ----------
    quick : bool

    Returns
    -------
    list of Case
    """
    return [Case(name, system, partial(_reduce, **opts), ssv=ssv, stop=STOP)
            for name, system, ssv, _, opts in SCENARIOS if not quick or name in QUICK]


def evaluate(results, rep, quick, out):
    """Checks, tables and figures of the OADP study.

    Parameters
    ----------
    results : dict
        ``run_cases`` output.
    rep : studies._harness.Report
    quick : bool
    out : pathlib.Path
        Folder for the figures.
    """
    from dobsim.controllers.oadp import W_STAR
    R = {k: {**v["data"], "failure": v["error"], "name": k} for k, v in results.items()}
    T = partial(_tol, quick=quick)
    figs = _figures(R, out) if "default" in R else {}
    fig = lambda key, cap: rep.figure(figs[key], cap) if key in figs else None
    if "default" in R:
        m = R["default"]["metrics"]
        rep.section("Critic weights: Table 1 analogue (A = 10 N m)",
                    "Critic weights W(200 s) and their 5 % convergence times (to the run's own W(200)); W(0) ~ "
                    "U[0, 1) from default_rng(7), probing off at 200 s. The spec values come from the same loop "
                    "outside FMI; the paper's convergence times come from its Table 1, whose initial weights "
                    "and probing signal the paper does not give.")
        if m is None:
            rep.claim("default", "runs to 220 s at least", False, R["default"]["failure"], "spec", source="spec")
        else:
            for i in range(8):
                # the spec: the e1-block weights W1..W3 and the exact convergence times depend on the seed and
                # on the integration of the controller -- shown beside the spec's values, not tested. The
                # s-block W4..W8 at 200 s: shown, not tested against one other run's values either -- a
                # one-ulp change of W(0) moves W4 by 0.056 (section "Sensitivity"); the acceptance check
                # against W* below is the claim
                if i >= 3:
                    rep.measure("default", f"W{i + 1}(200 s) (W* = {W_STAR[i]:g})", m["W_end"][i],
                                f"spec {SPEC_W200[i]:g}; sensitive to the last bit: see Sensitivity")
                else:
                    rep.measure("default", f"W{i + 1}(200 s) (W* = {W_STAR[i]:g}, e1-block)", m["W_end"][i],
                                f"spec {SPEC_W200[i]:g}; settles off W*, does not enter the control")
                # shown, not checked: one-ulp changes of W(0) move each convergence time by up to 72 s
                # (section "Sensitivity"), so a per-weight verdict against Table 1 would differ between
                # machines; the range check below (max <= 197 s) holds on every branch measured
                rep.measure("default", f"W{i + 1} convergence time [s]", m["conv_times"][i],
                            f"spec {SPEC_CONV[i]} s; paper (Table 1) {PAPER_OADP[i]} s; sensitive to the last bit: "
                            "see Sensitivity")
            fig("fig6", "Fig. 6 analogue: critic weights (dotted: W*)")
            rep.section("Acceptance (A = 10 N m)",
                        "The spec's acceptance items: s-block W4..W8 within 5 % of W*, every weight converged by "
                        "200 s, max |e1| < 5e-3 rad after 220 s, RMS ||d_tilde|| in 0.01-0.03 N m after 220 s; and "
                        "the spec's measured values of the same quantities.")
            rep.check("default", "max rel. error of W4..W8 vs W*", float(m["s_block_rel_error"].max()), 0.05,
                      T("accept s-block"))
            rep.check("default", "max convergence time [s] (acceptance)", float(m["conv_times"].max()), 200.0,
                      T("accept conv"))
            rep.check("default", "max convergence time [s] (paper: 85-197 s)", float(m["conv_times"].max()), 197.0,
                      T("paper conv range"), source="paper")
            rep.check("default", "max |e1| for t >= 220 s [rad] (acceptance)", m["max_e1_after"], 5e-3, T("accept e1"))
            rep.check("default", "max |e1| for t >= 220 s [rad]", m["max_e1_after"], 2.2e-3, T("e1"))
            rep.check("default", "RMS ||d_tilde|| for t >= 220 s [N m] (acceptance)", m["rms_d_tilde"], 0.018,
                      T("accept d_tilde"))
            rep.check("default", "RMS ||d_tilde|| for t >= 220 s [N m]", m["rms_d_tilde"], 0.018, T("d_tilde"))
            rep.check("default", "max |d_tilde| for t >= 220 s [N m]", m["max_d_tilde"], 0.034, T("d_tilde"))
            rep.check("default", "||W(200) - W*|| / ||W*||", m["param_error"], 0.305, T("param error"))
            rep.check("default", "RMS ||e1|| over 100-200 s, probing on [rad]", m["rms_e1_probing"], 1.0, T("rms e1"))
            rep.measure("default", "learned weights stored", "8 (W); AC2NN: 16 (W_c, W_a)", "paper: 8 vs 16")
            fig("fig3", "Fig. 3 analogue: joint angles vs reference (probing off at 200 s)")
            fig("fig4", "Fig. 4 analogue: the first 20 s")
            fig("fig5", "Fig. 5 analogue: tracking errors")
            fig("observer", "Observer: lumped disturbance and estimate, t >= 220 s")
            _sensitivity(rep, m, T)

    amp = [(A, R.get(k)) for A, k in ((0.3, "A=0.3"), (1.0, "A=1"), (10.0, "default"), (30.0, "A=30"))]
    if any(v is not None for A, v in amp if A != 10.0):
        rep.section("Probing amplitude", "Parameter error (checked; at A = 1 N m shown, see the note in "
                    "docs/papers/oadp.md), max convergence time (shown) and the acceptance bounds on tracking and "
                    "disturbance estimate after 220 s (checked) for A = 0.3 .. 30 N m, against the spec.")
        for A, v in amp:
            if v is None:
                continue
            if v["metrics"] is None:
                rep.claim(f"A={A:g}", "runs to 220 s at least", False, v["failure"], "spec", source="spec")
                continue
            mm, (sc, sp) = v["metrics"], SPEC_AMPLITUDE[A]
            rep.measure(f"A={A:g}", "max convergence time [s]", float(mm["conv_times"].max()), f"spec {sc} s")
            if A == 1.0:
                # W(200) at A = 1 falls on one of two branches (0.27-1.05 over the seed, the hold of
                # d0 within a sample, A +-1 %); the spec's own loop gives 1.05: docs/papers/oadp.md
                rep.measure(f"A={A:g}", "||W(200) - W*|| / ||W*||", mm["param_error"],
                            f"spec {sp}, not reproducible: changes branch at A = 1 "
                            "(0.27-1.05 over seed, d0 hold, A +-1 %)")
            else:
                rep.check(f"A={A:g}", "||W(200) - W*|| / ||W*||", mm["param_error"], sp, T("param error"))
            rep.check(f"A={A:g}", "max |e1| for t >= 220 s [rad] (acceptance)", mm["max_e1_after"], 5e-3,
                      T("accept e1"))
            rep.check(f"A={A:g}", "RMS ||d_tilde|| for t >= 220 s [N m] (acceptance)", mm["rms_d_tilde"], 0.018,
                      T("accept d_tilde"))
            rep.measure(f"A={A:g}", "s-block error / max|e1| >= 220 s / RMS d~",
                        f"{mm['s_block_rel_error'].max() * 100:.1f} % / {mm['max_e1_after']:.2e} / {mm['rms_d_tilde']:.4f}")

    var = [k for k in ("no dPhi/dt", "friction", "plant +20%") if k in R]
    if var:
        rep.section("Variants (A = 10 N m)", "Without the dPhi/dt term, with plant friction, with plant a_i +20 %: "
                    "the spec reports them, without reference numbers; shown for the reader.")
        for k in var:
            v = R[k]
            if v["metrics"] is None:
                rep.measure(k, "run", f"failed at t = {v['t_end']:.2f} s: {v['failure']}")
                continue
            mm = v["metrics"]
            rep.measure(k, "max conv [s] / s-block err / ||dW||/||W*|| / max|e1| >= 220 s / RMS d~",
                        f"{mm['conv_times'].max():.0f} / {mm['s_block_rel_error'].max() * 100:.1f} % / "
                        f"{mm['param_error']:.3f} / {mm['max_e1_after']:.2e} / {mm['rms_d_tilde']:.4f}")

    ac = [k for k in ("AC2NN", "AC2NN A=1") if k in R]
    if ac:
        rep.section("AC2NN baseline",
                    "The spec's actor law (F2 = I, alpha_a = 1; the paper gives no actor parameters), from the same "
                    "random start. Paper, Table 1: AC2NN converges after 222-871 s.")
        for k in ac:
            v = R[k]
            mm = v["metrics"]
            lost = v["failure"] is not None or mm is None or mm["max_e1_after"] > 5e-3
            evidence = (f"diverged, stopped at t = {v['t_end']:.2f} s" if v["failure"] else
                        f"max |e1| for t >= 220 s = {mm['max_e1_after']:.3g} rad, ||Wc(200) - W*||/||W*|| = "
                        f"{mm['param_error']:.2f}")
            rep.claim(k, "without a stabilising term the two-network scheme loses tracking or diverges (spec)",
                      lost, evidence, "spec section 8", source="spec")
            if mm is not None and k == "AC2NN":
                near = [abs(mm["W_end"][i] - W_STAR[i]) <= 0.05 * abs(W_STAR[i]) for i in range(8)]
                rep.claim(k, "W_c converges to W* (paper Table 1: after 222-871 s)", all(near),
                          f"{sum(near)} of 8 weights within 5 % of W* at 200 s", "Table 1",
                          not_reproduced="with the spec's actor law AC2NN loses tracking from the random start on "
                                         "which the critic-only scheme stays stable; the paper's actor parameters "
                                         "are not given")
        fig("fig7", "Fig. 7 analogue: weight norm, OADP vs AC2NN")


def _sensitivity(rep, m, T):
    """The measured spread of W(200 s) and of the checks made of it (studies/oadp/sensitivity.py)."""
    from dobsim.controllers.oadp import W_STAR
    from dobsim.studies.oadp import sensitivity as sens
    from dobsim.studies.oadp.metrics import _parameter_error
    rep.section("Sensitivity of W(200 s) (A = 10 N m)",
                "How far the critic weights at 200 s move under perturbations that do not change the run's "
                "meaning, as measured in issue 26 (studies/oadp/sensitivity.py). Seed 7 is bimodal: one ulp "
                "of W(0), or glibc's libm without FMA, sends it to branch A (W4 = 5.012-5.013, this machine's "
                "default run) or B (W4 = 4.957-4.968, our reading's 4.96). So the s-block weights are shown, "
                "not checked against our reading's values (a +-0.05 band around 4.96 holds 5 of the 11 seed-7 "
                "runs: it tests which branch rounding picks); what the paper claims, the s-block within 5 % of "
                "W*, holds in all 18 runs (worst 1.88 %, seed 8), and the parameter error's check holds for "
                "every seed-7 run. The other checked quantities, from three 300 s runs (seed 7 and two "
                "branch-B variants): those after the probing move by less than 0.5 %, RMS ||e1|| during the "
                "probing by 0.27 (0.76-1.03); the convergence times by up to 72 s, so the per-weight comparisons with the paper's Table 1 differ between the "
                "branches (pass or not reproduced), while the acceptance bound of 200 s holds on both. "
                "Std: sample standard deviation.")
    for i in range(8):
        ref, tol = (SPEC_W200[i], T("W")) if i >= 3 else (None, None)
        rep.sensitivity("default", f"W{i + 1}(200 s)", m["W_end"][i], sens.ensembles(lambda w, i=i: w[i]),
                        sens.PERTURBATIONS, sens.WHERE, ref, tol)
    s_block = lambda w: max(abs(w[i] - W_STAR[i]) / abs(W_STAR[i]) for i in range(3, 8))
    rep.sensitivity("default", "max rel. error of W4..W8 vs W*", float(m["s_block_rel_error"].max()),
                    sens.ensembles(s_block), sens.PERTURBATIONS, sens.WHERE, None, T("accept s-block"))
    rep.sensitivity("default", "||W(200) - W*|| / ||W*||", m["param_error"], sens.ensembles(_parameter_error),
                    sens.PERTURBATIONS, sens.WHERE, 0.305, T("param error"))
    full = partial(_full_sensitivity, rep, sens)
    for i in range(8):
        full(f"W{i + 1} convergence time [s] (paper)", m["conv_times"][i], lambda r, i=i: r["conv_times"][i],
             PAPER_OADP[i], T("paper conv"))
    full("max convergence time [s] (acceptance)", float(m["conv_times"].max()), lambda r: max(r["conv_times"]),
         None, T("accept conv"))
    full("max convergence time [s] (paper: 85-197 s)", float(m["conv_times"].max()), lambda r: max(r["conv_times"]),
         None, T("paper conv range"))
    full("max |e1| for t >= 220 s [rad]", m["max_e1_after"], lambda r: r["max_e1_after"], 2.2e-3, T("e1"))
    full("RMS ||d_tilde|| for t >= 220 s [N m]", m["rms_d_tilde"], lambda r: r["rms_d_tilde"], 0.018, T("d_tilde"))
    full("max |d_tilde| for t >= 220 s [N m]", m["max_d_tilde"], lambda r: r["max_d_tilde"], 0.034, T("d_tilde"))
    full("RMS ||e1|| over 100-200 s, probing on [rad]", m["rms_e1_probing"], lambda r: r["rms_e1_probing"], 1.0,
         T("rms e1"))


def _full_sensitivity(rep, sens, quantity, measured, of, reference, tol):
    rep.sensitivity("default", quantity, measured, sens.full_ensemble(of), sens.FULL_PERTURBATIONS, sens.FULL_WHERE,
                    reference, tol)


def _figures(results, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from dobsim.controllers.oadp import W_STAR
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = results["default"]["series"]
    t = s["time"]
    paths = {}

    def save(fig, name):
        fig.tight_layout()
        p = out / name
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths[name.split("_")[0]] = p

    fig, ax = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for j in range(2):
        ax[j].plot(t, s["qd"][:, j], "k--", lw=1, label=f"q_d{j + 1}")
        ax[j].plot(t, s["q"][:, j], lw=0.8, label=f"q{j + 1}")
        ax[j].axvline(200, color="gray", lw=0.6)
        ax[j].set_ylabel("rad")
        ax[j].legend(loc="upper right")
    ax[1].set_xlabel("t [s]")
    ax[0].set_title("Fig. 3 analogue: joint angles vs reference (probing off at 200 s)")
    save(fig, "fig3_joint_tracking.png")

    sel = t <= 20
    fig, ax = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for j in range(2):
        ax[j].plot(t[sel], s["qd"][sel, j], "k--", lw=1, label=f"q_d{j + 1}")
        ax[j].plot(t[sel], s["q"][sel, j], lw=0.8, label=f"q{j + 1}")
        ax[j].set_ylabel("rad")
        ax[j].legend(loc="upper right")
    ax[1].set_xlabel("t [s]")
    ax[0].set_title("Fig. 4 analogue: the first 20 s")
    save(fig, "fig4_joint_tracking_start.png")

    fig, ax = plt.subplots(1, 1, figsize=(9, 4))
    e1 = s["qd"] - s["q"]
    for j in range(2):
        ax.semilogy(t, np.abs(e1[:, j]) + 1e-12, lw=0.7, label=f"|e1,{j + 1}|")
    ax.axvline(200, color="gray", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("rad")
    ax.legend()
    ax.set_title("Fig. 5 analogue: tracking errors")
    save(fig, "fig5_tracking_errors.png")

    fig, ax = plt.subplots(1, 1, figsize=(9, 5))
    for i in range(8):
        line, = ax.plot(t, s["W"][:, i], lw=0.9, label=f"W{i + 1}")
        ax.axhline(W_STAR[i], color=line.get_color(), ls=":", lw=0.8)
    ax.axvline(200, color="gray", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.legend(ncol=4, fontsize=8)
    ax.set_title("Fig. 6 analogue: critic weights (dotted: W*)")
    save(fig, "fig6_critic_weights.png")

    fig, ax = plt.subplots(1, 1, figsize=(9, 4))
    ax.plot(t, np.linalg.norm(s["W"], axis=1), label="OADP ||W||")
    for k, style in (("AC2NN", "-"), ("AC2NN A=1", "--")):
        if k in results:
            sa = results[k]["series"]
            ax.plot(sa["time"], np.linalg.norm(sa["W"], axis=1), style, lw=0.9, label=f"{k} ||W_c||")
    ax.axhline(np.linalg.norm(W_STAR), color="k", ls=":", label="||W*||")
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.legend()
    ax.set_title("Fig. 7 analogue: weight norm, OADP vs AC2NN")
    save(fig, "fig7_weight_norm_oadp_vs_ac2nn.png")

    if "d_tilde" in s:
        fig, ax = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
        d = s["d_tilde"] + s["d_hat"]
        sel = t >= 220
        for j in range(2):
            ax[j].plot(t[sel], d[sel, j], "k", lw=1, label=f"d{j + 1} (eq. 4)")
            ax[j].plot(t[sel], s["d_hat"][sel, j], "--", lw=1, label=f"d_hat{j + 1}")
            ax[j].legend(loc="upper right")
            ax[j].set_ylabel("N m")
        ax[1].set_xlabel("t [s]")
        ax[0].set_title("Observer: lumped disturbance and estimate, t >= 220 s")
        save(fig, "observer_disturbance.png")
    return paths


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main([PAPER] + sys.argv[1:]))
