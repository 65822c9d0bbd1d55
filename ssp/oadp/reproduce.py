"""`dobsim reproduce oadp`: the OADP + DOB study of Trinh, Vu & Nguyen (2021) through FMUs + SSP.

    dobsim reproduce oadp [--out DIR] [--jobs N] [--quick] [--stop T]

Runs (all 300 s, 1 ms, Gauss-Seidel, through the orchestrator): the default scenario (A = 10 N m),
the probing-amplitude study (A = 0.3, 1, 30), the variants without the dPhi/dt term, with plant
friction and with plant parameters +20 %, and the AC2NN baseline (A = 10 and A = 1). Prints the
numbers of spec section 8 next to ours and the paper's Table 1; writes Figs 3-7 analogues as PNGs.
--quick runs only the default scenario and AC2NN (A = 10).
"""
from __future__ import annotations

import argparse
import sys
import time as _time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MODELS = ("PlanarArm2", "HarmonicSource2", "OadpProbing", "Window2", "NonlinearDob", "OadpController",
          "Ac2nnController")

# name, system, .ssv files, description, scoring options
SCENARIOS = [
    ("default", "oadp", [], "OADP, A = 10 N m", {}),
    ("A=0.3", "oadp", ["resources/probing_A0.3.ssv"], "OADP, A = 0.3 N m", {}),
    ("A=1", "oadp", ["resources/probing_A1.ssv"], "OADP, A = 1 N m", {}),
    ("A=30", "oadp", ["resources/probing_A30.ssv"], "OADP, A = 30 N m", {}),
    ("no dPhi/dt", "oadp", ["resources/no_time_term.ssv"], "OADP without the time term (B4)", {}),
    ("friction", "oadp", ["resources/friction.ssv"], "OADP, plant friction (B6)", {"with_friction": True}),
    ("plant +20%", "oadp", ["resources/plant_plus20.ssv"], "OADP, plant a_i +20 % (B8)", {"a_scale": 1.2}),
    ("AC2NN", "ac2nn", [], "AC2NN baseline, A = 10 N m", {}),
    ("AC2NN A=1", "ac2nn", ["resources/probing_A1.ssv"], "AC2NN baseline, A = 1 N m", {}),
]
QUICK = ("default", "AC2NN")

PAPER_OADP = (197, 135, 175, 85, 184, 118, 141, 96)
PAPER_AC2NN = (694, 871, 854, 672, 754, 397, 600, 222)
SPEC_W200 = (5.48, -4.88, 7.54, 4.96, 1.99, 1.00, 2.03, 1.99)
SPEC_CONV = (68, 68, 46, 161, 137, 180, 161, 161)
SPEC_AMPLITUDE = {0.3: (199, 0.38), 1.0: (199, 0.34), 10.0: (180, 0.31), 30.0: (182, 0.30)}


def build(out):
    """Build this study's FMUs and pack its two systems into out/; returns {system: .ssp path}."""
    from fmus.build import build_all
    from orchestrator.pack import pack
    out = Path(out)
    build_all(out / "fmus", MODELS, progress=lambda m: None)
    return {name: pack(HERE / f"{name}.ssd", out / "fmus", out / "ssp" / f"{name}.ssp") for name in ("oadp", "ac2nn")}


def run_scenario(args):
    """Run one scenario through the orchestrator; metrics and decimated series (every 10 ms)."""
    from orchestrator import SimulationError, simulate
    from plants.planar_arm2 import A_NOMINAL
    from ssp.oadp.metrics import score
    name, ssp, ssv, stop, opts = args
    t0 = _time.perf_counter()
    failure = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            res = simulate(ssp, ssv=ssv, stop=stop)
        except SimulationError as err:
            res, failure = err.result, str(err)
    wall = _time.perf_counter() - t0
    wname = "controller.Wc" if "controller.Wc[1]" in res.names else "controller.W"

    def get(sig, n):
        return np.column_stack([res[f"{sig}[{i}]"] for i in range(1, n + 1)])
    t = res.time
    series = dict(time=t, W=get(wname, 8), q=get("plant.q", 2), qdot=get("plant.qdot", 2),
                  qd=get("reference.y", 2), qd_dot=get("reference.dy", 2), qd_ddot=get("reference.ddy", 2),
                  d0=get("disturbance.y", 2), d_hat=get("observer.d_hat", 2), tau=get("controller.tau", 2))
    a = tuple(opts.get("a_scale", 1.0) * v for v in A_NOMINAL)
    metrics = None
    if failure is None or t[-1] >= 200.0:
        metrics = score(t, series["W"], series["q"], series["qdot"], series["qd"], series["qd_dot"],
                        series["qd_ddot"], series["d0"], series["d_hat"],
                        with_friction=opts.get("with_friction", False), a=a)
        from ssp.oadp.metrics import disturbance_error
        series["d_tilde"] = disturbance_error(series["q"], series["qdot"], series["qd"], series["qd_dot"],
                                              series["qd_ddot"], series["d0"], series["d_hat"], a=a,
                                              with_friction=opts.get("with_friction", False))
    keep = slice(None, None, 10)
    series = {k: v[keep] for k, v in series.items()}
    return dict(name=name, wall=wall, failure=failure, t_end=float(t[-1]), metrics=metrics, series=series,
                steps=len(t) - 1)


def _fmt(v, f="{:.3g}"):
    return "—" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f.format(v)


def report(results, print_=print):
    from controllers.oadp import W_STAR
    r = results["default"]
    m = r["metrics"]
    print_("Trinh, Vu & Nguyen (2021), 2-DOF arm: critic-only OADP + nonlinear DOB, through FMUs + SSP")
    print_("(300 s, 1 ms sample, Gauss-Seidel; W(0) ~ U[0,1) from default_rng(7); probing off at 200 s)\n")
    ac = results.get("AC2NN")
    acm = ac["metrics"] if ac else None
    print_("Table 1 analogue: weights at 200 s and 5 % convergence times [s] (spec section 7)")
    print_(f"{'':4s}{'W*':>6s}{'W(200) ours':>13s}{'spec':>8s}{'conv ours':>11s}{'spec':>6s}"
           f"{'paper OADP':>12s}{'AC2NN ours':>12s}{'paper AC2NN':>13s}")
    for i in range(8):
        ac_c = "—"
        if acm:   # a time only where W_c settled near W*; elsewhere it settled on a wrong value
            near = abs(acm["W_end"][i] - W_STAR[i]) <= 0.05 * abs(W_STAR[i])
            ac_c = _fmt(acm["conv_times"][i], "{:.0f}") if near else "n.c."
        print_(f"W{i + 1:<3d}{W_STAR[i]:6.1f}{m['W_end'][i]:13.3f}{SPEC_W200[i]:8.2f}{m['conv_times'][i]:11.0f}"
               f"{SPEC_CONV[i]:6d}{PAPER_OADP[i]:12d}{ac_c:>12s}{PAPER_AC2NN[i]:13d}")
    print_("(conv = 5 % settling time to the run's own W(200); AC2NN n.c.: W_c(200) not within 5 % of W*)")
    print_("storage (weights): OADP 8, AC2NN 16 (paper: 8 vs 16)")
    print_(f"max convergence time: {m['conv_times'].max():.0f} s (acceptance <= 200 s; spec 180 s; paper 197 s)")
    print_(f"s-block W4..W8 vs W*: max relative error {m['s_block_rel_error'].max() * 100:.2f} % (acceptance < 5 %)")
    print_(f"||W(200) - W*|| / ||W*|| = {m['param_error']:.3f} (spec 0.305; e1-block W1..W3 weakly excited)")
    print_(f"max |e1| for t >= 220 s = {m['max_e1_after']:.2e} rad (acceptance < 5e-3; spec 2.2e-3)")
    print_(f"RMS ||e1|| over 100-200 s (probing on) = {m['rms_e1_probing']:.2f} rad (spec ~1)")
    print_(f"RMS ||d_tilde|| for t >= 220 s = {m['rms_d_tilde']:.4f} N m (acceptance 0.01-0.03; spec 0.018), "
           f"max |d_tilde| = {m['max_d_tilde']:.4f} N m (spec 0.034)")
    ok = (m["s_block_rel_error"].max() < 0.05 and m["conv_times"].max() <= 200 and m["max_e1_after"] < 5e-3
          and 0.01 <= m["rms_d_tilde"] <= 0.03)
    print_(f"acceptance (1): {'PASS' if ok else 'FAIL'}")

    amp = [(A, results.get(k)) for A, k in ((0.3, "A=0.3"), (1.0, "A=1"), (10.0, "default"), (30.0, "A=30"))]
    if any(v is not None for A, v in amp if A != 10.0):
        print_("\nProbing amplitude study (spec section 8: max conv / parameter error)")
        print_(f"{'A [N m]':>8s}{'max conv':>10s}{'spec':>6s}{'||dW||/||W*||':>15s}{'spec':>6s}"
               f"{'s-block err':>13s}{'W7(200)':>9s}{'max|e1|>=220':>14s}{'RMS d~':>9s}")
        for A, v in amp:
            if v is None or v["metrics"] is None:
                continue
            mm = v["metrics"]
            sc, sp = SPEC_AMPLITUDE[A]
            print_(f"{A:8.1f}{mm['conv_times'].max():10.0f}{sc:6d}{mm['param_error']:15.3f}{sp:6.2f}"
                   f"{mm['s_block_rel_error'].max() * 100:12.1f}%{mm['W_end'][6]:9.2f}{mm['max_e1_after']:14.2e}"
                   f"{mm['rms_d_tilde']:9.4f}")

    var = [k for k in ("no dPhi/dt", "friction", "plant +20%") if k in results]
    if var:
        print_("\nVariants (A = 10)")
        print_(f"{'':12s}{'max conv':>10s}{'s-block err':>13s}{'||dW||/||W*||':>15s}{'max|e1|>=220':>14s}{'RMS d~':>9s}")
        for k in var:
            v = results[k]
            if v["metrics"] is None:
                print_(f"{k:12s} failed at t = {v['t_end']:.2f} s: {v['failure']}")
                continue
            mm = v["metrics"]
            print_(f"{k:12s}{mm['conv_times'].max():10.0f}{mm['s_block_rel_error'].max() * 100:12.1f}%"
                   f"{mm['param_error']:15.3f}{mm['max_e1_after']:14.2e}{mm['rms_d_tilde']:9.4f}")

    print_("\nAC2NN baseline (spec section 6: F2 = I, alpha_a = 1; the paper gives no actor parameters)")
    for k in ("AC2NN", "AC2NN A=1"):
        v = results.get(k)
        if v is None:
            continue
        if v["failure"] is not None:
            print_(f"{k:10s}: diverged, run stopped at t = {v['t_end']:.2f} s ({v['failure'][:120]})")
        else:
            mm = v["metrics"]
            print_(f"{k:10s}: ran to {v['t_end']:.0f} s; max |e1| for t >= 220 s = {mm['max_e1_after']:.3g} rad, "
                   f"||Wc(200) - W*||/||W*|| = {mm['param_error']:.2f}, RMS ||d_tilde|| (t >= 220 s) = "
                   f"{mm['rms_d_tilde']:.3g} N m")
    print_("paper Table 1: AC2NN converges after 222-871 s. Not reproduced: with the spec's actor law the "
           "two-network scheme\nwithout a stabilising term loses tracking (A = 10) or diverges (A = 1) from the "
           "same random start on which\nthe critic-only scheme with W_RB stays stable (spec section 8 reports "
           "the same). Storage: 16 vs 8 weights.")
    print_("\nwall time per run [s]: " + ", ".join(f"{k} {v['wall']:.0f}" for k, v in results.items()))


def figures(results, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from controllers.oadp import W_STAR
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = results["default"]["series"]
    t = s["time"]
    paths = []

    def save(fig, name):
        fig.tight_layout()
        p = out / name
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)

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


def main(argv=None):
    p = argparse.ArgumentParser(prog="dobsim reproduce oadp", description=__doc__.split("\n")[0])
    p.add_argument("--out", default="results/oadp", help="folder for the PNGs and the built FMUs")
    p.add_argument("--jobs", type=int, default=2, help="runs in parallel (processes)")
    p.add_argument("--quick", action="store_true", help="only the default scenario and AC2NN (A = 10)")
    p.add_argument("--stop", type=float, default=300.0, help="stop time [s] (>= 220 for the post-probing scores)")
    p.add_argument("--replot", action="store_true", help="re-print and re-plot OUT/results.pkl of an earlier run")
    args = p.parse_args(argv)
    import pickle
    if args.replot:
        with open(Path(args.out) / "results.pkl", "rb") as f:
            results = pickle.load(f)
        report(results)
        print("\nfigures: " + ", ".join(str(p) for p in figures(results, args.out)))
        return 0
    if args.stop < 220.0:
        raise SystemExit("--stop must be >= 220 s (the scores use 200 s and t >= 220 s)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"building the study's FMUs and systems into {out / 'build'} ...", flush=True)
    ssp = build(out / "build")
    chosen = [sc for sc in SCENARIOS if not args.quick or sc[0] in QUICK]
    jobs = [(name, str(ssp[system]), ssv, args.stop, opts) for name, system, ssv, _, opts in chosen]
    print(f"running {len(jobs)} scenarios ({args.jobs} in parallel) ...", flush=True)
    t0 = _time.perf_counter()
    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            done = list(pool.map(run_scenario, jobs))
    else:
        done = [run_scenario(j) for j in jobs]
    results = {r["name"]: r for r in done}
    print(f"done in {_time.perf_counter() - t0:.0f} s\n")
    with open(out / "results.pkl", "wb") as f:   # metrics + decimated series, to re-plot without re-running
        pickle.dump(results, f)
    report(results)
    paths = figures(results, out)
    print("\nfigures: " + ", ".join(str(p) for p in paths))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
