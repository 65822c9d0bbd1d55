"""`dobsim reproduce qcm`: EKF-DOB control of quasi continuum manipulators (Müller, Veil & Sawodny,
IFAC 2020; spec qcm-ekf-dob.md) through FMUs + SSP.

    dobsim reproduce qcm [--out DIR] [--jobs N] [--quick] [--build DIR] [--stop T]

Runs through the orchestrator (Gauss-Seidel, 1 ms): S1 (robot A, steps, 40 s) and S2 (robot B,
minimum-jerk trajectory, 40 s), each with the DOB (bench and authors' tuning) and the PID-like
baseline; S2 with a 50 ms actuator lag (DOB and PID-like); the S3 tuning variants (.ssv sets over
s1_dob, 20 s); the hold-back clamp (clamp.ssv, 8 s). Prints E_SD / E_CA (eqs. 19-22) next to the
spec's values and the paper's, the improvements, the S3 table; writes Fig. 4-8 analogues (PNG).
--quick: S1 and S2 with bench DOB and PID-like only.
"""
from __future__ import annotations

import argparse
import tempfile
import time as _time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MODELS = ("QcmPlantA", "QcmPlantB", "EkfDob4", "EkfDob7", "QcmController4", "QcmController7", "PidLike4",
          "PidLike7", "QcmReference4", "QcmReference7", "WhiteNoise4", "WhiteNoise7", "Sum4", "Sum7", "Window2")
SYSTEMS = ("s1_dob", "s1_pid", "s2_dob", "s2_pid")
# Normal signals of these systems stay below ~100 (q in rad or 1/m, q' per s, tau in N m): a value of
# 1e3 means a physically meaningless state (a continuum segment bent by > 100 rad), i.e. divergence.
DIVERGENCE_LIMIT = 1e3

# name: (system, .ssv files, stop, description)
RUNS = {
    "S1 DOB bench": ("s1_dob", [], 40.0, "S1 DOB, bench tuning"),
    "S1 DOB paper": ("s1_dob", ["s1_paper.ssv"], 40.0, "S1 DOB, authors' SCARA tuning"),
    "S1 PID": ("s1_pid", [], 40.0, "S1 PID-like"),
    "S2 DOB bench": ("s2_dob", [], 40.0, "S2 DOB, bench tuning"),
    "S2 DOB paper": ("s2_dob", ["s2_paper.ssv"], 40.0, "S2 DOB, authors' 7-DOF tuning"),
    "S2 PID": ("s2_pid", [], 40.0, "S2 PID-like"),
    "S2 DOB lag50": ("s2_dob", ["lag50.ssv"], 40.0, "S2 DOB, bench tuning, T_a = 50 ms"),
    "S2 PID lag50": ("s2_pid", ["lag50.ssv"], 40.0, "S2 PID-like, T_a = 50 ms"),
    "clamp DOB": ("s1_dob", ["clamp.ssv"], 8.0, "S1 DOB, arm held back 3-5 s"),
}
S3_NAMES = ("none", "qxi_1e-4", "qxi_0.01", "qxi_0.1", "qxi_10", "qxi_100", "r_0.1", "r_100", "published_sign",
            "cmax_0.02")
for _v in S3_NAMES[1:]:
    RUNS[f"S3 {_v}"] = ("s1_dob", [f"s3_{_v}.ssv"], 20.0, f"S3 {_v}")
QUICK = ("S1 DOB bench", "S1 PID", "S2 DOB bench", "S2 PID")

# spec section 8 (true-q values; q^ values in brackets where given)
SPEC = {"S1 DOB bench": (None, 0.0548), "S1 DOB paper": (None, 0.0637), "S1 PID": (None, 0.3771),
        "S2 DOB bench": (0.0008, 0.0087), "S2 DOB paper": (0.0082, 0.0253), "S2 PID": (0.1559, 1.597),
        "S2 DOB lag50": ("diverges", "diverges"), "S2 PID lag50": (0.1553, 1.619)}
SPEC_QHAT = {"S1 DOB bench": 0.0569, "S1 DOB paper": 0.0692, "S1 PID": 0.3777}
SPEC_S3 = {"none": 0.0714, "qxi_1e-4": 0.1220, "qxi_0.01": 0.0826, "qxi_0.1": 0.0751, "qxi_10": 0.0692,
           "qxi_100": 0.0723, "r_0.1": 0.0678, "r_100": 0.0826, "published_sign": 0.0714, "cmax_0.02": 0.0977}
SPEC_S3_PID = 0.3625
PAPER = {"PID": (0.0458, 0.6388), "DOB": (0.0205, 0.2716)}   # real 7-DOF arm, Table in section 4.2


def build(out):
    """Build this study's FMUs and pack its systems into out/; returns {system: .ssp path}."""
    from fmus.build import build_all
    from orchestrator.pack import pack
    out = Path(out)
    build_all(out / "fmus", MODELS, progress=lambda m: None)
    return {name: pack(HERE / f"{name}.ssd", out / "fmus", out / "ssp" / f"{name}.ssp") for name in SYSTEMS}


def run_case(args):
    """One run through the orchestrator: errors, failure message, decimated series (every 10 ms)."""
    from orchestrator import SimulationError, simulate
    from ssp.qcm.metrics import errors, group_errors
    name, ssp, ssv, stop = args
    t0 = _time.perf_counter()
    failure = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            res = simulate(ssp, ssv=[f"resources/{f}" for f in ssv], stop=stop, divergence_limit=DIVERGENCE_LIMIT)
        except SimulationError as err:
            res, failure = err.result, str(err)
    wall = _time.perf_counter() - t0
    dob = "ekf.q_hat[1]" in res.names
    q, q_des = res.vector("plant.q"), res.vector("reference.q_des")
    n = q.shape[1]
    kind = np.array([1] * 4 if n == 4 else [0, 0, 0, 1, 1, 1, 1])
    K = len(q) - 1 if failure is None else len(q)      # samples k = 0 .. K-1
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
    return dict(name=name, E=E, E20=E20, E_hat=E_hat, failure=failure, t_end=float(res.time[-1]), wall=wall,
                steps=len(res.time) - 1, series=series)


def _f(v, fmt="{:.4g}"):
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    return "—" if not np.isfinite(v) else fmt.format(v)


def _ratio(ours, spec):
    if ours is None or spec is None or isinstance(spec, str) or not np.isfinite(ours):
        return ""
    r = ours / spec - 1
    return f"{r * 100:+5.1f} %{'' if abs(r) <= 0.15 else '  (outside ±15 %)'}"


def report(results, print_=print):
    r = results
    print_("Müller, Veil & Sawodny (IFAC 2020): EKF-DOB control of quasi continuum manipulators, through FMUs + SSP")
    print_("(Gauss-Seidel, 1 ms; plant RK4 2 x 0.5 ms; noise WhiteNoise seed 1; E = mean over samples, true q)\n")
    print_("E_SD [rad] / E_CA [1/m] (eqs. 19-22)          ours                 spec              ours vs spec")
    for name in ("S1 DOB bench", "S1 DOB paper", "S1 PID", "S2 DOB bench", "S2 DOB paper", "S2 PID",
                 "S2 DOB lag50", "S2 PID lag50"):
        if name not in r:
            continue
        x = r[name]
        spec = SPEC[name]
        if x["failure"]:
            ours = f"diverged at t = {x['t_end']:.3f} s"
            cmp = ""
        else:
            ours = f"{_f(x['E'][0]):>8s} / {_f(x['E'][1]):<8s}"
            cmp = "  ".join(c for c in (_ratio(x["E"][0], spec[0]), _ratio(x["E"][1], spec[1])) if c)
        print_(f"  {RUNS[name][3]:<36s} {ours:<22s} {_f(spec[0]):>8s} / {_f(spec[1]):<8s} {cmp}")
        if x["E_hat"] is not None and not x["failure"]:
            sq = SPEC_QHAT.get(name)
            print_(f"  {'   (scored with q^)':<36s} {_f(x['E_hat'][0]):>8s} / {_f(x['E_hat'][1]):<8s}"
                   f"{'':>6s}{'' if sq is None else '       — / ' + _f(sq)}")
        if x["failure"]:
            print_(f"      orchestrator: {x['failure']}")
            print_(f"      ({x['steps']} steps kept up to the fault)")
    print_("\nImprovement 1 - E_DOB / E_PID (identical PD gains K_P = 400, K_D = 40 in both controllers)")
    print_(f"  {'':<30s}{'E_SD':>8s}{'E_CA':>8s}   spec (SD / CA)     paper, real 7-DOF arm (SD / CA)")
    paper = "55 % / 57 %"
    for dob, pid, spec in (("S1 DOB bench", "S1 PID", (None, 85.5)), ("S1 DOB paper", "S1 PID", (None, 83.1)),
                           ("S2 DOB bench", "S2 PID", (99.5, 99.5)), ("S2 DOB paper", "S2 PID", (94.7, 98.4))):
        if dob not in r or pid not in r or r[dob]["failure"]:
            continue
        imp = [100 * (1 - a / b) if np.isfinite(a) else np.nan for a, b in zip(r[dob]["E"], r[pid]["E"])]
        sp = " / ".join("—" if s is None else f"{s:.1f} %" for s in spec)
        print_(f"  {RUNS[dob][3]:<30s}{_f(imp[0], '{:.1f} %'):>8s}{_f(imp[1], '{:.1f} %'):>8s}   "
               f"{sp:<19s}{paper if dob.startswith('S2') else '— (SCARA: no PID-like run in the paper)'}")
    print_(f"  paper: E_SD {PAPER['PID'][0]} -> {PAPER['DOB'][0]}, E_CA {PAPER['PID'][1]} -> {PAPER['DOB'][1]} "
           "on the real arm; our stand-in plant differs from its nominal model only by parameters,")
    print_("  Coriolis, friction and a 10 ms lag, which a fast EKF-DOB captures: the benchmark improvements are"
           " much larger than the paper's.")
    if "S2 PID lag50" in r and "S2 PID" in r and not r["S2 PID lag50"]["failure"]:
        a, b = r["S2 PID lag50"]["E"], r["S2 PID"]["E"]
        print_(f"  T_a = 50 ms: PID-like E changes by {100 * (a[0] / b[0] - 1):+.1f} % (SD) / "
               f"{100 * (a[1] / b[1] - 1):+.1f} % (CA); the bench-tuned DOB loop "
               f"{'diverges' if r.get('S2 DOB lag50', {}).get('failure') else 'does not diverge'}.")

    s3 = [(v, r.get(f"S3 {v}") if v != "none" else r.get("S1 DOB bench")) for v in S3_NAMES]
    s3 = [(v, x) for v, x in s3 if x is not None]
    if len(s3) > 1:
        pid20 = r["S1 PID"]["E20"][1] if "S1 PID" in r else np.nan
        print_(f"\nS3: EKF tuning sensitivity (robot A steps, first 20 s), E_CA [1/m]; PID-like: "
               f"{_f(pid20)} (spec {SPEC_S3_PID})")
        print_(f"  {'change to bench tuning':<34s}{'ours':>8s}{'spec':>8s}  {'ours vs spec':<14s}{'vs PID-like':>12s}")
        for v, x in s3:
            e = x["E20"][1] if v == "none" else x["E"][1]
            label = RUNS[f"S3 {v}"][3][3:] if v != "none" else "none"
            print_(f"  {label:<34s}{_f(e):>8s}{SPEC_S3[v]:8.4f}  {_ratio(e, SPEC_S3[v]):<14s}"
                   f"{_f(100 * (1 - e / pid20), '{:.1f} %'):>12s}")
        qxi = [(f, r[f"S3 qxi_{f}"]["E"][1] if f != "1" else r["S1 DOB bench"]["E20"][1])
               for f in ("1e-4", "0.01", "0.1", "1") if f == "1" or f"S3 qxi_{f}" in r]
        mono = all(a[1] >= b[1] for a, b in zip(qxi, qxi[1:]))
        print_(f"  degradation as Q_xi shrinks (x1 -> x0.1 -> x0.01 -> x1e-4) monotone: {'yes' if mono else 'NO'}")

    if "clamp DOB" in r and r["clamp DOB"]["t_end"] >= 8.0 - 1e-9:
        x = r["clamp DOB"]["series"]
        t, xi = x["t"], x["xi_hat"]
        hold = (t >= 3.5) & (t < 5.0)
        after = (t >= 5.2) & (t < 8.0)
        pinned = np.mean(np.any(np.isclose(np.abs(xi[hold]), 0.2), axis=1))
        print_(f"\nHold-back (tip load (8, 8) N on 3-5 s, c_max = 0.2): some xi^_i at +-c_max in {100 * pinned:.0f} % "
               f"of the samples of 3.5-5 s; after release max |xi^| (5.2-8 s) = {np.abs(xi[after]).max():.4f}; "
               f"mean e_CA 2-3 s {x['e_ca'][(t >= 2) & (t < 3)].mean():.4f}, 3.5-5 s {x['e_ca'][hold].mean():.4f}, "
               f"6-8 s {x['e_ca'][(t >= 6) & (t < 8)].mean():.4f} 1/m")
    walls = [(k, x["wall"], x["steps"]) for k, x in r.items()]
    print_("\nRun times (wall, this machine): " + ", ".join(f"{k} {w:.0f} s" for k, w, _ in walls[:6])
           + (" ..." if len(walls) > 6 else ""))


def plots(results, out):
    """Fig. 4-8 analogues as PNG files in out/; returns their paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []

    def save(fig, name):
        p = out / name
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)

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


def main(argv=None):
    ap = argparse.ArgumentParser(prog="dobsim reproduce qcm", description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="results/qcm", help="folder for the PNGs (default results/qcm)")
    ap.add_argument("--jobs", type=int, default=2, help="parallel runs (default 2)")
    ap.add_argument("--quick", action="store_true", help="S1 and S2, bench DOB and PID-like only")
    ap.add_argument("--stop", type=float, help="cap every run at this time [s] (smoke runs; E values then differ)")
    ap.add_argument("--build", help="folder with fmus/ and ssp/qcm/*.ssp from `dobsim build` (default: build now)")
    args = ap.parse_args(argv)
    names = QUICK if args.quick else tuple(RUNS)
    with tempfile.TemporaryDirectory(prefix="dobsim_qcm_") as tmp:
        if args.build:
            ssps = {s: Path(args.build) / "ssp" / "qcm" / f"{s}.ssp" for s in SYSTEMS}
        else:
            print("building FMUs and SSPs ...", flush=True)
            ssps = build(tmp)
        cap = np.inf if args.stop is None else args.stop
        jobs = [(k, ssps[RUNS[k][0]], RUNS[k][1], min(RUNS[k][2], cap)) for k in names]
        jobs.sort(key=lambda j: -j[3])                           # long runs first
        t0 = _time.perf_counter()
        print(f"running {len(jobs)} scenarios on {args.jobs} process(es) ...", flush=True)
        if args.jobs > 1:
            with ProcessPoolExecutor(args.jobs) as ex:
                results = {res["name"]: res for res in ex.map(run_case, jobs)}
        else:
            results = {res["name"]: res for res in map(run_case, jobs)}
        print(f"done in {_time.perf_counter() - t0:.0f} s\n", flush=True)
    report(results)
    for p in plots(results, args.out):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
