"""Müller, Veil & Sawodny 2020 (EKF disturbance-observer control of quasi continuum manipulators):
every scenario through the packed systems of ssp/qcm/, checked against our spec reading and the paper
(docs/papers/qcm.md).

Runs (Gauss-Seidel, 1 ms): S1 (robot A, steps, 40 s) and S2 (robot B, minimum-jerk trajectory, 40 s),
each with the DOB (bench and authors' tuning) and the PID-like baseline; S2 with a 50 ms actuator lag
(DOB and PID-like); the S3 tuning variants (.ssv sets over s1_dob, 20 s); the hold-back clamp
(clamp.ssv, 8 s). Checks E_SD / E_CA (eqs. 19-22), the improvements over the PID-like baseline and
the S3 table. ``--quick`` runs S1 and S2 with the bench DOB and the PID-like baseline only (the same
runs as the full study, so the same tolerances).
"""
from __future__ import annotations

import sys
from functools import partial
from pathlib import Path

import numpy as np

from dobsim.studies._harness import Case, Tol, main as _main
from dobsim.studies.metrics import errors, group_errors

TITLE = "Müller, Veil & Sawodny 2020 — EKF disturbance observer for quasi continuum manipulators"
PAPER = "qcm"
# Normal signals of these systems stay below ~100 (q in rad or 1/m, q' per s, tau in N m): a value of
# 1e3 means a physically meaningless state (a continuum segment bent by > 100 rad), i.e. divergence.
DIVERGENCE_LIMIT = 1e3

# name: (system, .ssv files, stop, description)
RUNS = {
    "S1 DOB bench": ("s1_dob", (), 40.0, "S1 DOB, bench tuning"),
    "S1 DOB paper": ("s1_dob", ("s1_paper.ssv",), 40.0, "S1 DOB, authors' SCARA tuning"),
    "S1 PID": ("s1_pid", (), 40.0, "S1 PID-like"),
    "S2 DOB bench": ("s2_dob", (), 40.0, "S2 DOB, bench tuning"),
    "S2 DOB paper": ("s2_dob", ("s2_paper.ssv",), 40.0, "S2 DOB, authors' 7-DOF tuning"),
    "S2 PID": ("s2_pid", (), 40.0, "S2 PID-like"),
    "S2 DOB lag50": ("s2_dob", ("lag50.ssv",), 40.0, "S2 DOB, bench tuning, T_a = 50 ms"),
    "S2 PID lag50": ("s2_pid", ("lag50.ssv",), 40.0, "S2 PID-like, T_a = 50 ms"),
    "clamp DOB": ("s1_dob", ("clamp.ssv",), 8.0, "S1 DOB, arm held back 3-5 s"),
}
S3_NAMES = ("none", "qxi_1e-4", "qxi_0.01", "qxi_0.1", "qxi_10", "qxi_100", "r_0.1", "r_100", "published_sign",
            "cmax_0.02")
for _v in S3_NAMES[1:]:
    RUNS[f"S3 {_v}"] = ("s1_dob", (f"s3_{_v}.ssv",), 20.0, f"S3 {_v}")
QUICK = ("S1 DOB bench", "S1 PID", "S2 DOB bench", "S2 PID")

# spec section 8 (true-q values; q^ values where given)
SPEC = {"S1 DOB bench": (None, 0.0548), "S1 DOB paper": (None, 0.0637), "S1 PID": (None, 0.3771),
        "S2 DOB bench": (0.0008, 0.0087), "S2 DOB paper": (0.0082, 0.0253), "S2 PID": (0.1559, 1.597),
        "S2 DOB lag50": ("diverges", "diverges"), "S2 PID lag50": (0.1553, 1.619)}
SPEC_QHAT = {"S1 DOB bench": 0.0569, "S1 DOB paper": 0.0692, "S1 PID": 0.3777}
SPEC_S3 = {"none": 0.0714, "qxi_1e-4": 0.1220, "qxi_0.01": 0.0826, "qxi_0.1": 0.0751, "qxi_10": 0.0692,
           "qxi_100": 0.0723, "r_0.1": 0.0678, "r_100": 0.0826, "published_sign": 0.0714, "cmax_0.02": 0.0977}
SPEC_S3_PID = 0.3625
SPEC_IMPROVEMENT = {"S1 DOB bench": (None, 85.5), "S1 DOB paper": (None, 83.1), "S2 DOB bench": (99.5, 99.5),
                    "S2 DOB paper": (94.7, 98.4)}
PAPER_E = {"PID": (0.0458, 0.6388), "DOB": (0.0205, 0.2716)}   # real 7-DOF arm, the table of section 4.2
PAPER_IMPROVEMENT = (55.0, 57.0)
TOL = {"E": Tol("rel", 0.15), "improvement": Tol("abs", 3.0), "paper improvement": Tol("min", 55.0),
       "paper E": Tol("rel", 0.15)}
QUICK_TOL = {}


def _tol(name, quick):
    """The tolerance of a check under the full study or --quick."""
    return QUICK_TOL.get(name, TOL[name]) if quick else TOL[name]


def _reduce(res, error=None):
    """Errors over the run (up to a fault), the 20 s errors, decimated series (every 10 ms)."""
    dob = "ekf.q_hat[1]" in res.names
    q, q_des = res.vector("plant.q"), res.vector("reference.q_des")
    n = q.shape[1]
    kind = np.array([1] * 4 if n == 4 else [0, 0, 0, 1, 1, 1, 1])
    K = len(q) - 1 if error is None else len(q)      # samples k = 0 .. K-1
    E = errors(q_des[:K], q[:K], kind)
    E20 = errors(q_des[:20000], q[:20000], kind) if K >= 20000 else (np.nan, np.nan)
    E_hat = errors(q_des[:K], res.vector("ekf.q_hat")[:K], kind) if dob else None
    e_sd, e_ca = group_errors(q_des, q, kind)
    keep = slice(None, None, 10)
    series = dict(t=res.time[keep], q=q[keep], q_des=q_des[keep], tau_ctrl=res.vector("controller.tau_ctrl")[keep],
                  e_sd=e_sd[keep], e_ca=e_ca[keep], F_tip=res.vector("tip.y")[keep])
    if dob:
        series["xi_hat"] = res.vector("ekf.xi_hat")[keep]
        series["q_hat"] = res.vector("ekf.q_hat")[keep]
    return dict(E=E, E20=E20, E_hat=E_hat, t_end=float(res.time[-1]), steps=len(res.time) - 1, series=series)


def cases(quick):
    """The study's runs (``quick``: S1 and S2, bench DOB and PID-like).

    Parameters
    ----------
    quick : bool

    Returns
    -------
    list of Case
    """
    names = QUICK if quick else tuple(RUNS)
    return [Case(k, RUNS[k][0], _reduce, ssv=RUNS[k][1], stop=RUNS[k][2], divergence_limit=DIVERGENCE_LIMIT)
            for k in names]


def evaluate(results, rep, quick, out):
    """Checks, tables and figures of the QCM study.

    Parameters
    ----------
    results : dict
        ``run_cases`` output.
    rep : studies._harness.Report
    quick : bool
    out : pathlib.Path
        Folder for the figures.
    """
    r = {k: {**v["data"], "failure": v["error"]} for k, v in results.items()}
    T = partial(_tol, quick=quick)
    figs = _plots(r, out)
    rep.section("E_SD / E_CA of S1 and S2 (eqs. 19-22)",
                "Mean absolute tracking errors of the swivel drives (E_SD, rad) and the continuum actuators "
                "(E_CA, 1/m) over the run, scored with the true q (and, for S1, with the EKF's q^). Robot A "
                "has no swivel drive. Spec values: our reading's runs of the same benchmark plants.")
    for name in ("S1 DOB bench", "S1 DOB paper", "S1 PID", "S2 DOB bench", "S2 DOB paper", "S2 PID",
                 "S2 DOB lag50", "S2 PID lag50"):
        if name not in r:
            continue
        x, spec = r[name], SPEC[name]
        if isinstance(spec[0], str):
            rep.claim(name, "the bench-tuned DOB loop diverges with a 50 ms actuator lag", bool(x["failure"]),
                      f"stopped at t = {x['t_end']:.3f} s: {x['failure']}" if x["failure"] else "ran to the end",
                      "spec: diverges", source="spec")
            continue
        if x["failure"]:
            rep.claim(name, "runs to the end", False, f"stopped at t = {x['t_end']:.3f} s: {x['failure']}",
                      "spec: runs", source="spec")
            continue
        for j, label in ((0, "E_SD [rad]"), (1, "E_CA [1/m]")):
            if spec[j] is not None:
                rep.check(name, label, x["E"][j], spec[j], T("E"))
        if x["E_hat"] is not None and name in SPEC_QHAT:
            rep.check(name, "E_CA scored with q^ [1/m]", x["E_hat"][1], SPEC_QHAT[name], T("E"))
    fig = lambda key, cap: rep.figure(figs[key], cap) if key in figs else None
    fig("fig4", "Fig. 4 analogue: robot A (SCARA-like QCM) step responses (grey: tip push)")
    fig("fig5", "Fig. 5 analogue: robot B, swivel drives")
    fig("fig6", "Fig. 6 analogue: robot B, continuum actuators")
    fig("fig7", "Fig. 7 analogue: mean absolute errors e_SD, e_CA (eqs. 19-20)")
    fig("fig8", "Fig. 8 analogue: tau_ctrl of the continuum actuators")

    rep.section("Improvement over the PID-like baseline",
                "1 - E_DOB / E_PID with identical PD gains (K_P = 400, K_D = 40) in both controllers. The paper "
                "reports 55 % (E_SD) and 57 % (E_CA) on its real 7-DOF arm; our stand-in plant differs from "
                "its nominal model only by parameters, Coriolis terms, friction and a 10 ms lag, which a fast "
                "EKF-DOB captures, so the benchmark improvements are much larger.")
    for dob, pid in (("S1 DOB bench", "S1 PID"), ("S1 DOB paper", "S1 PID"), ("S2 DOB bench", "S2 PID"),
                     ("S2 DOB paper", "S2 PID")):
        if dob not in r or pid not in r or r[dob]["failure"] or r[pid]["failure"]:
            continue
        imp = [100 * (1 - a / b) for a, b in zip(r[dob]["E"], r[pid]["E"])]
        for j, label in ((0, "improvement E_SD [%]"), (1, "improvement E_CA [%]")):
            if SPEC_IMPROVEMENT[dob][j] is not None:
                rep.check(f"{dob} vs {pid}", label, imp[j], SPEC_IMPROVEMENT[dob][j], T("improvement"))
            if dob.startswith("S2") and np.isfinite(imp[j]):
                rep.check(f"{dob} vs {pid}", label + " (paper: at least)", imp[j], PAPER_IMPROVEMENT[j],
                          T("paper improvement"), source="paper")
    if "S2 DOB bench" in r and "S2 PID" in r:
        for kind, key in (("DOB", "S2 DOB bench"), ("PID", "S2 PID")):
            if r[key]["failure"]:
                continue
            for j, label in ((0, "E_SD [rad]"), (1, "E_CA [1/m]")):
                rep.check(key, f"{label} vs the paper's real arm", r[key]["E"][j], PAPER_E[kind][j], T("paper E"),
                          source="paper", not_reproduced="the paper measured its real 7-DOF arm; dobsim runs the "
                          "spec's benchmark stand-in, whose absolute errors are not comparable")
    if "S2 PID lag50" in r and "S2 PID" in r and not r["S2 PID lag50"]["failure"]:
        a, b = r["S2 PID lag50"]["E"], r["S2 PID"]["E"]
        rep.measure("S2 PID lag50 vs S2 PID", "change of E_SD / E_CA with T_a = 50 ms",
                    f"{100 * (a[0] / b[0] - 1):+.1f} % / {100 * (a[1] / b[1] - 1):+.1f} %")

    s3 = [(v, r.get(f"S3 {v}") if v != "none" else r.get("S1 DOB bench")) for v in S3_NAMES]
    s3 = [(v, x) for v, x in s3 if x is not None]
    if len(s3) > 1:
        rep.section("S3: sensitivity to the EKF tuning (robot A steps, first 20 s)",
                    "E_CA of the bench DOB with one tuning change each (.ssv sets over s1_dob).")
        for v, x in s3:
            e = x["E20"][1] if v == "none" else x["E"][1]
            rep.check(f"S3 {v}", "E_CA over 20 s [1/m]", e, SPEC_S3[v], T("E"))
        if "S1 PID" in r:
            rep.check("S3 PID-like", "E_CA over 20 s [1/m]", r["S1 PID"]["E20"][1], SPEC_S3_PID, T("E"))
        qxi = [(f, r[f"S3 qxi_{f}"]["E"][1] if f != "1" else r["S1 DOB bench"]["E20"][1])
               for f in ("1e-4", "0.01", "0.1", "1") if (f == "1" and "S1 DOB bench" in r) or f"S3 qxi_{f}" in r]
        if len(qxi) > 1:
            rep.claim("S3 Q_xi x1 -> x0.1 -> x0.01 -> x1e-4", "E_CA degrades monotonically as Q_xi shrinks",
                      all(a[1] >= b[1] for a, b in zip(qxi, qxi[1:])),
                      ", ".join(f"x{f}: {e:.4f}" for f, e in qxi), "spec section 8", source="spec")

    if "clamp DOB" in r and r["clamp DOB"]["t_end"] >= 8.0 - 1e-9:
        rep.section("Hold-back: tip load (8, 8) N on 3-5 s, c_max = 0.2",
                    "The saturation of xi^ at +-c_max keeps the observer from winding up while the arm is held.")
        x = r["clamp DOB"]["series"]
        t, xi = x["t"], x["xi_hat"]
        hold, after = (t >= 3.5) & (t < 5.0), (t >= 5.2) & (t < 8.0)
        rep.measure("clamp DOB", "share of 3.5-5 s samples with some xi^_i at +-c_max",
                    f"{100 * np.mean(np.any(np.isclose(np.abs(xi[hold]), 0.2), axis=1)):.0f} %")
        rep.measure("clamp DOB", "max |xi^| on 5.2-8 s (after release)", float(np.abs(xi[after]).max()))
        rep.measure("clamp DOB", "mean e_CA 2-3 s / 3.5-5 s / 6-8 s [1/m]",
                    " / ".join(f"{x['e_ca'][(t >= a) & (t < b)].mean():.4f}" for a, b in ((2, 3), (3.5, 5), (6, 8))))
        fig("clamp", "Hold-back: xi^ pinned at +-c_max, no wind-up after release")
    _sensitivity(rep, quick)


def _sensitivity(rep, quick):
    """The measured spread of the checked quantities (studies/qcm/sensitivity.py), in a section of its own."""
    from dobsim.studies.qcm import sensitivity as sens
    rep.section("Sensitivity of the checked quantities to the last bit", sens.TEXT)
    rep.stored_sensitivity(sens.table(quick), sens.PERTURBATIONS, sens.WHERE)


def _plots(results, out):
    """Fig. 4-8 analogues as PNG files in out/; returns their paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}

    def save(fig, name):
        p = out / name
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths[name.split("_")[0]] = p

    r = results
    if "S1 DOB bench" in r:
        s = r["S1 DOB bench"]["series"]
        pid = r.get("S1 PID", {}).get("series")
        fig, axs = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
        for i, ax in enumerate(axs):
            ax.plot(s["t"], s["q_des"][:, i], "k-", lw=1, label="reference")
            ax.plot(s["t"], s["q"][:, i], "b--", lw=1, label="DOB")
            if pid is not None:
                ax.plot(pid["t"], pid["q"][:, i], "r:", lw=0.8, label="PID-like")
            ax.axvspan(20, 28, color="0.9", zorder=0)
            ax.set_ylabel(f"q{i + 1} [1/m]")
        axs[0].legend(loc="upper right", fontsize=8)
        axs[0].set_title("Fig. 4 analogue: robot A (SCARA-like QCM) step responses (grey: tip push)")
        axs[-1].set_xlabel("t [s]")
        save(fig, "fig4_scara_steps.png")
    if "S2 DOB bench" in r and "S2 PID" in r:
        d, p = r["S2 DOB bench"]["series"], r["S2 PID"]["series"]
        for fig_no, idx, unit, fname in ((5, range(3), "rad", "fig5_bsa_swivel.png"),
                                         (6, range(3, 7), "1/m", "fig6_bsa_continuum.png")):
            fig, axs = plt.subplots(len(idx), 1, figsize=(9, 2.2 * len(idx)), sharex=True)
            for ax, i in zip(axs, idx):
                ax.plot(d["t"], d["q_des"][:, i], "k-", lw=1, label="reference")
                ax.plot(d["t"], d["q"][:, i], "b--", lw=1, label="DOB")
                ax.plot(p["t"], p["q"][:, i], "r-.", lw=0.8, label="PID-like")
                ax.axvspan(20, 30, color="0.9", zorder=0)
                ax.set_ylabel(f"q{i + 1} [{unit}]")
            axs[0].legend(loc="upper right", fontsize=8)
            kind = "swivel drives" if fig_no == 5 else "continuum actuators"
            axs[0].set_title(f"Fig. {fig_no} analogue: robot B (Bionic Soft Arm stand-in), {kind}")
            axs[-1].set_xlabel("t [s]")
            save(fig, fname)
        fig, axs = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
        for ax, key, unit in ((axs[0], "e_sd", "rad"), (axs[1], "e_ca", "1/m")):
            ax.semilogy(d["t"], d[key], "b-", lw=0.8, label="DOB")
            ax.semilogy(p["t"], p[key], "r-", lw=0.8, label="PID-like")
            ax.set_ylabel(f"{key} [{unit}]")
        axs[0].legend(fontsize=8)
        axs[0].set_title("Fig. 7 analogue: mean absolute error of swivel drives / continuum actuators (eqs. 19-20)")
        axs[-1].set_xlabel("t [s]")
        save(fig, "fig7_mean_abs_error.png")
        fig, axs = plt.subplots(4, 1, figsize=(9, 8), sharex=True)
        for ax, i in zip(axs, range(3, 7)):
            ax.plot(p["t"], p["tau_ctrl"][:, i], "r-", lw=0.8, label="PID-like")
            ax.plot(d["t"], d["tau_ctrl"][:, i], "b-", lw=0.8, label="DOB")
            ax.set_ylabel(f"tau_ctrl,{i + 1} [N m m]")
        axs[0].legend(fontsize=8)
        axs[0].set_title("Fig. 8 analogue: tau_ctrl of the continuum actuators")
        axs[-1].set_xlabel("t [s]")
        save(fig, "fig8_tau_ctrl.png")
    if "clamp DOB" in r:
        s = r["clamp DOB"]["series"]
        fig, axs = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
        axs[0].plot(s["t"], s["xi_hat"])
        axs[0].axhline(0.2, color="k", ls=":")
        axs[0].axhline(-0.2, color="k", ls=":")
        axs[0].set_ylabel("xi^ [N m m]")
        axs[0].set_title("Hold-back: tip load (8, 8) N on 3-5 s; xi^ pinned at +-c_max, no wind-up after release")
        axs[1].plot(s["t"], s["q_des"], "k-", lw=0.8)
        axs[1].plot(s["t"], s["q"], "--", lw=1)
        axs[1].set_ylabel("q [1/m]")
        axs[1].set_xlabel("t [s]")
        save(fig, "clamp_xi_saturation.png")
    return paths


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main([PAPER] + sys.argv[1:]))
