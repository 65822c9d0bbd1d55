"""`dobsim reproduce liu2024`: every scenario of Liu et al. 2024 through the real FMUs and SSPs.

    dobsim reproduce liu2024 [--out DIR] [--build DIR] [--jobs N] [--quick] [--only S1,S2,...] [--reuse]

Runs the packed systems of build/ssp/liu2024/ (building the FMUs and packing the systems when
missing) with orchestrator.simulate, prints a table (scenario, measured figure, our spec's value, the
paper's claim, pass/fail) and writes paper-style PNG plots (Figs. 3-9, 11-12 analogues) to DIR
(default results/liu2024). Steps: the SSDs' communication steps (see ssp/liu2024/make.py); --quick
uses the larger test steps of tests/test_liu2024_fmi.py (S3 is then ~30 % high).
Measured figures: max over t in [4, 20] s of the Euclidean norm |y(t)| (arm); max |theta - pi/3|
over the stated window (motor). Seeds 1, 2, 3 (recorded in the .ssd/.ssv files).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent


@dataclass
class Run:
    key: str
    system: str
    ssv: tuple = ()
    step: float | None = None     # None: the SSD's
    quick_step: float | None = None
    stop: float | None = None
    params: dict = field(default_factory=dict)


RUNS = [
    Run("S0", "s0"),
    Run("S1", "s1"),
    Run("S1b", "s1b", quick_step=4e-4),
    *[Run(f"S2/seed{s}", "s2", () if s == 1 else (f"resources/s2_seed{s}.ssv",), quick_step=5e-4) for s in (1, 2, 3)],
    Run("S2/no d1", "s2", ("resources/s2_no_d1.ssv",), quick_step=5e-4),
    *[Run(f"S2 c0=0/seed{s}", "s2", ("resources/s2_c0_0.ssv",) + (() if s == 1 else (f"resources/s2_seed{s}.ssv",)),
          step=1e-3) for s in (1, 2, 3)],
    *[Run(f"S3/seed{s}", "s3", () if s == 1 else (f"resources/s3_seed{s}.ssv",), quick_step=4e-4) for s in (1, 2, 3)],
    Run("S3/no d1", "s3", ("resources/s3_no_d1.ssv",), quick_step=4e-4),
    Run("S3 c0=0", "s3", step=1e-4, quick_step=1e-3, params={"plant.c0": 0.0}),
    Run("S4/mu=0.01", "s4", ("resources/s4_mu0.01.ssv",), step=2e-3),
    Run("S4/mu=0.001", "s4", ("resources/s4_mu0.001.ssv",), step=2.5e-4, quick_step=1e-3),
    Run("S4/mu=0.0001", "s4", ("resources/s4_mu0.0001.ssv",), quick_step=1e-4),
    Run("S4 c0=10/mu=0.01", "s4", ("resources/s4_mu0.01.ssv",), step=1e-4, quick_step=4e-4, params={"plant.c0": 10.0}),
    Run("gamma,theta matched", "s1", ("resources/s1_gamma_theta_matched.ssv",)),
    Run("gamma,theta other", "s1", ("resources/s1_gamma_theta_other.ssv",)),
    Run("motor proposed", "motor_liu"),
    Run("motor [22]", "motor_ref22"),
]


def models_needed():
    from ssp.liu2024.make import systems
    return sorted({model for s in systems() for model, _, _ in s.components.values()})


def ensure_built(build_dir, rebuild=False):
    """Pack build_dir/ssp/liu2024/*.ssp (and build the FMUs they need) when missing."""
    from fmus.build import build_all
    from orchestrator.pack import pack
    ssp_dir = build_dir / "ssp" / "liu2024"
    ssds = sorted(HERE.glob("*.ssd"))
    if not rebuild and all((ssp_dir / f"{p.stem}.ssp").is_file() for p in ssds):
        return ssp_dir
    fmu_dir = build_dir / "fmus"
    missing = [m for m in models_needed() if rebuild or not (fmu_dir / f"{m}.fmu").is_file()]
    if missing:
        print(f"building {len(missing)} FMUs into {fmu_dir} ...", flush=True)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            build_all(fmu_dir, missing, progress=lambda m: None)
    for ssd in ssds:
        pack(ssd, fmu_dir, ssp_dir / f"{ssd.stem}.ssp")
    return ssp_dir


def _simulate(args):
    """Worker: one run; returns the arrays the table and the plots need."""
    run, ssp_dir, quick, cache = args
    from orchestrator import SimulationError, simulate
    fname = None
    if cache is not None:
        fname = cache / (run.key.replace("/", "_").replace(" ", "_").replace(",", "_") + (".quick" if quick else "") + ".npz")
        if fname.is_file():
            with np.load(fname, allow_pickle=True) as z:
                return z["out"].item()
    step = (run.quick_step or run.step) if quick else run.step
    t0 = time.perf_counter()
    error = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            res = simulate(ssp_dir / f"{run.system}.ssp", step=step, stop=run.stop, ssv=list(run.ssv),
                           parameters=dict(run.params))
        except SimulationError as err:
            res, error = err.result, str(err)
    out = {"key": run.key, "time": res.time.copy(), "error": error, "seconds": time.perf_counter() - t0,
           "step": res.meta["step"], "seeds": res.meta["seeds"]}
    for name in ("plant.y", "plant.e", "ctrl.u"):
        if name in res or f"{name}[1]" in res:
            out[name] = res.vector(name).copy()
    if fname is not None:
        fname.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(fname, out=np.array(out, dtype=object))
    return out


def max_y(r, t0=4.0, t1=20.0):
    t, y = r["time"], r["plant.y"]
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    return float(np.linalg.norm(y[m], axis=1).max())


def max_comp(r, j, t0=4.0, t1=20.0):
    t, y = r["time"], r["plant.y"]
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    return float(np.abs(y[m, j]).max())


def motor_windows(r):
    t, e = r["time"], r["plant.e"][:, 0]

    def w(a, b):
        m = (t >= a - 1e-9) & (t < b - 1e-9)
        return float(np.abs(e[m]).max())
    return w(6, 10), w(10, 20), w(20, 30 + 1e-6), w(24, 30 + 1e-6)


def rows(R):
    """(scenario, measured, spec, paper, verdict) from the runs."""
    out = []

    def ok(b):
        return "pass" if b else "FAIL"

    def within(v, ref, rel):
        return abs(v - ref) <= rel * abs(ref)

    if "S0" in R:
        r = R["S0"]
        ny = np.linalg.norm(r["plant.y"], axis=1)
        t_big = r["time"][np.argmax(ny > 1e3)] if (ny > 1e3).any() else math.nan
        out.append(("S0 u=0", f"|y|>1e3 at t={t_big:.2f} s; stopped: {'diverged' if r['error'] else 'no'}",
                    "unstable, |y|>1e3 at 1.84 s", "Fig.3: growing response", ok(abs(t_big - 1.84) < 0.05)))
    if "S1" in R:
        r = R["S1"]
        m, u0 = max_y(r), abs(r["ctrl.u"][0, 0])
        umax = float(np.abs(r["ctrl.u"][r["time"] >= 4, 0]).max())
        out.append(("S1 c0=0 mu=0.005", f"{m:.4f} (y1 {max_comp(r, 0):.4f}, y2 {max_comp(r, 1):.4f})",
                    "0.0272 (0.0272, 0.0113)", "<= 0.3 after 4 s", ok(within(m, 0.0272, 0.03) and m <= 0.3)))
        out.append(("S1 |u(0)|, max|u| t>=4", f"{u0:.1f}, {umax:.3f}", "99, 0.30", "-",
                    ok(within(u0, 99, 0.01) and within(umax, 0.30, 0.05))))
    if "S1b" in R:
        m = max_y(R["S1b"])
        out.append(("S1b c0=10", f"{m:.4f}", "0.0143", "<= 0.3", ok(within(m, 0.0143, 0.03) and m <= 0.3)))

    def seeds(prefix, spec_med, spec_lo, spec_hi, paper, claim_ok):
        vals = [max_y(R[k]) for k in sorted(R) if k.startswith(prefix + "/seed")]
        if not vals:
            return
        med = float(np.median(vals))
        out.append((f"{prefix} ({len(vals)} seeds)", f"median {med:.3f} ({min(vals):.3f}-{max(vals):.3f})",
                    f"median {spec_med} ({spec_lo}-{spec_hi})", paper,
                    ok(spec_lo * 0.8 <= med <= spec_hi * 1.2 and claim_ok(vals))))

    seeds("S2", 0.089, 0.068, 0.116, "<= 0.3", lambda v: max(v) <= 0.3)
    if "S2/no d1" in R:   # d3 is random: judged against the spec's S2 seed spread, not its single draw
        m = max_y(R["S2/no d1"])
        out.append(("S2 without d1 (seed 1)", f"{m:.3f}", "0.084 (one draw; S2 spread 0.068-0.116)", "-",
                    ok(0.068 <= m <= 0.116)))
    seeds("S2 c0=0", 0.62, 0.49, 0.66, "not claimed (> 0.3 expected)", lambda v: min(v) > 0.3)
    seeds("S3", 0.048, 0.043, 0.049, "<= 0.3", lambda v: max(v) <= 0.3)
    if "S3/no d1" in R:
        m = max_y(R["S3/no d1"])
        out.append(("S3 without d1", f"{m:.3f}", "0.031", "-", ok(within(m, 0.031, 0.15))))
    if "S3 c0=0" in R:
        m = max_y(R["S3 c0=0"])
        out.append(("S3 c0=0", f"{m:.3f}", "0.50", "not claimed", ok(within(m, 0.50, 0.2))))
    s4 = [(mu, R.get(f"S4/mu={mu}")) for mu in ("0.01", "0.001", "0.0001")]
    s4 = [(mu, r) for mu, r in s4 if r is not None]
    if s4:
        ms = [max_y(r) for _, r in s4]
        y2 = [max_comp(r, 1) for _, r in s4]
        spec_m = {"0.01": 0.0282, "0.001": 0.0283, "0.0001": 0.0283}
        spec_y2 = {"0.01": 0.0054, "0.001": 0.0005, "0.0001": 0.0001}
        mus = [mu for mu, _ in s4]
        out.append((f"S4 xi2=0 mu={'/'.join(mus)}", " / ".join(f"{v:.4f}" for v in ms),
                    " / ".join(str(spec_m[m]) for m in mus), "shrinks ~ mu: NOT for |y|",
                    ok(all(within(v, spec_m[m], 0.03) for v, m in zip(ms, mus)))))
        out.append(("S4 y2 alone", " / ".join(f"{v:.4f}" for v in y2), " / ".join(str(spec_y2[m]) for m in mus),
                    "shrinks ~ mu: holds for y2",
                    # spec values printed to one digit: allow half a unit of the last digit
                    ok(all(abs(v - spec_y2[m]) <= max(0.05 * spec_y2[m], 5e-5) for v, m in zip(y2, mus))
                       and all(a > b for a, b in zip(y2, y2[1:])))))
    if "S4 c0=10/mu=0.01" in R:
        m = max_y(R["S4 c0=10/mu=0.01"])
        out.append(("S4 c0=10 mu=0.01", f"{m:.4f}", "0.0111", "-", ok(within(m, 0.0111, 0.05))))
    if "S1" in R:
        base = max_y(R["S1"])
        for k in ("gamma,theta matched", "gamma,theta other"):
            if k in R:
                m, u0 = max_y(R[k]), R[k]["ctrl.u"][0, 0]
                out.append((k, f"{m:.4f} (u(0) = {u0:.1f})", f"= S1 {base:.4f}; u(0) changes",
                            "only the transient changes", ok(within(m, base, 0.01))))
    spec_motor = {"motor proposed": (0.017, 0.025, 0.023, 0.014), "motor [22]": (0.036, 0.24, 0.12, 0.046)}
    for k, ref in spec_motor.items():
        if k in R:
            w = motor_windows(R[k])
            claim = "<= 0.05 after 6 s" if k == "motor proposed" else "does not compensate"
            good = all(within(a, b, 0.15) for a, b in zip(w, ref))
            good &= max(w) <= 0.05 if k == "motor proposed" else w[1] > 0.05
            out.append((f"{k} |th-pi/3| [6,10)/[10,20)/[20,30]/[24,30]", " / ".join(f"{v:.3f}" for v in w),
                        " / ".join(str(v) for v in ref), claim, ok(good)))
    return out


def lmi_row():
    from controllers import liu2024_synth as syn
    res = [syn.check_lmi(mu, beta=0.1) for mu in (2e-5, 5e-3, 5.7e-3)]
    feas = any(r.feasible for r in res)
    return ("LMI (24), alpha=2sqrt3, c0 in [0,4.25]", "feasible" if feas else "infeasible at mu=2e-5, 5e-3, 5.7e-3",
            "infeasible for every mu", "feasible for mu in [2e-5, 0.0057]", "pass" if not feas else "FAIL")


def print_table(table, file=sys.stdout):
    heads = ("scenario", "measured", "spec", "paper claim", "result")
    widths = [max(len(str(r[i])) for r in [heads] + table) for i in range(5)]
    line = "  ".join("-" * w for w in widths)
    print("  ".join(h.ljust(w) for h, w in zip(heads, widths)), file=file)
    print(line, file=file)
    for r in table:
        print("  ".join(str(c).ljust(w) for c, w in zip(r, widths)), file=file)


def plots(R, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out.mkdir(parents=True, exist_ok=True)
    written = []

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
        written.append(p)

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
        written.append(p)
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(prog="dobsim reproduce liu2024", description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="results/liu2024", help="folder for the plots and table.txt")
    ap.add_argument("--build", default=str(ROOT / "build"), help="build folder (FMUs, packed SSPs)")
    ap.add_argument("--rebuild", action="store_true", help="rebuild the FMUs and repack the systems")
    ap.add_argument("--jobs", type=int, default=1, help="parallel simulations (processes)")
    ap.add_argument("--quick", action="store_true", help="larger test steps for the stiff cases")
    ap.add_argument("--only", help="comma-separated scenario prefixes, e.g. S1,S4,motor")
    ap.add_argument("--reuse", action="store_true",
                    help="reuse the runs saved in OUT/runs/*.npz by an earlier call (same code and steps)")
    args = ap.parse_args(argv)
    ssp_dir = ensure_built(Path(args.build), args.rebuild)
    runs = RUNS
    if args.only:
        pre = [p.strip() for p in args.only.split(",")]
        runs = [r for r in runs if any(r.key.startswith(p) for p in pre)]
    t0 = time.perf_counter()
    cache = Path(args.out) / "runs"
    if not args.reuse and cache.is_dir():
        for f in cache.glob("*.npz"):
            f.unlink()
    jobs = [(r, ssp_dir, args.quick, cache) for r in runs]
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as ex:
            results = list(ex.map(_simulate, jobs))
    else:
        results = [_simulate(j) for j in jobs]
    R = {r["key"]: r for r in results}
    for r in results:
        print(f"  ran {r['key']:<22} step {r['step']:g} s  {r['seconds']:7.1f} s"
              + (f"  [{r['error'].split(': ', 1)[-1]}]" if r["error"] else ""), flush=True)
    table = rows(R)
    if not args.only or "LMI" in args.only:
        table.append(lmi_row())
    print()
    print(f"Liu, Meng, Wang 2024 (Actuators 13, 452) -- {'quick steps' if args.quick else 'SSD steps'}, "
          f"total {time.perf_counter() - t0:.0f} s")
    print_table(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "table.txt", "w") as fh:
        print_table(table, fh)
    for p in plots(R, out):
        print(f"plot: {p}")
    return 0 if all(r[4] == "pass" for r in table) else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
