"""Benchmark (not a test) of the QCM study: EKF step cost and closed-loop run time.

    python -m benchmarks.bench_qcm [--stop T] [--repeat N]

1. EKF cost per sample for n = 4 and n = 7 (spec section 8, S4: 56 / 130 us and 54 / 205 us):
   the filter algebra (prediction + Joseph update) and the total including M^, N^, dM^/dq, dN^/dq.
2. Closed-loop S2 (robot B, DOB, bench tuning) for --stop seconds: the algorithms called directly
   (studies/qcm/direct.py, no FMI) against the same algorithms as FMUs through the orchestrator, with
   the split of the direct loop's time into plant, EKF, control law and reference.
Times are wall-clock (perf_counter) minima over --repeat runs on this machine; other load inflates them.
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
import time
import warnings

import numpy as np


def ekf_cost(n, repeat):
    from dobsim.controllers.ekf_dob import EkfDob, bench_tuning
    from dobsim.plants import qcm
    nom = qcm.robot_a_nominal() if n == 4 else qcm.robot_b_nominal()
    model = qcm.QcmModel(nom)
    ekf = EkfDob(model, *bench_tuning(nom.kind[nom.perm]), c_max=0.2 if n == 4 else 1.0)
    rng = np.random.default_rng(0)
    y = 0.01 * rng.normal(size=(2000, n))
    tau = 0.01 * rng.normal(size=n)
    ekf.sample(y[0])
    ekf.predict(tau)

    def loop(fn, k=1000):
        best = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            for i in range(k):
                fn(i)
            best = min(best, (time.perf_counter() - t0) / k)
        return best * 1e6

    def algebra(i):
        xm, Pm = ekf.prior(tau)
        ekf.update(xm, Pm, y[i])

    def total(i):
        ekf.commit(*ekf.estimate(y[i]))
        ekf.predict(tau)

    def terms(i):
        model.terms(ekf.x[:n])

    return loop(algebra), loop(terms), loop(total)


def direct_split(stop):
    """Direct S2 loop under cProfile: cumulative seconds per algorithm (profiling inflates all)."""
    import cProfile
    import pstats
    from dobsim.studies.qcm import direct
    prof = cProfile.Profile()
    prof.enable()
    direct.run("S2", stop=stop)
    prof.disable()
    st = pstats.Stats(prof)
    total = sum(v[3] for k, v in st.stats.items() if k[2] == "run" and k[0].endswith("direct.py"))
    parts = {}
    for label, file_end, func in (("plant RK4 (QcmPlant.step)", "plants/qcm.py", "step"),
                                  ("EKF (sample + predict)", "controllers/ekf_dob.py", "sample"),
                                  ("", "controllers/ekf_dob.py", "predict"),
                                  ("control law (16)-(18)", "controllers/qcm_control.py", "law"),
                                  ("reference", "plants/qcm_references.py", "reference"),
                                  ("noise", "plants/signals.py", "__call__")):
        cum = sum(v[3] for k, v in st.stats.items() if k[0].endswith(file_end) and k[2] == func)
        key = label or "EKF (sample + predict)"
        parts[key] = parts.get(key, 0.0) + cum
    return total, parts


def closed_loop(stop, repeat, build=None):
    from dobsim.orchestrator import simulate
    from dobsim.studies.qcm import direct
    from dobsim.studies._harness import ensure_build
    t_direct = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        direct.run("S2", stop=stop)
        t_direct = min(t_direct, time.perf_counter() - t0)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(build) if build else ensure_build(tmp, progress=lambda m: None)
        ssps = {"s2_dob": folder / "ssp" / "qcm" / "s2_dob.ssp"}
        t_fmu = np.inf
        for _ in range(repeat):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                simulate(ssps["s2_dob"], stop=stop)
                t_fmu = min(t_fmu, time.perf_counter() - t0)
            # load/instantiate/initialise only
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                simulate(ssps["s2_dob"], stop=1e-3)
                t_setup = time.perf_counter() - t0
    return t_direct, t_fmu, t_setup


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stop", type=float, default=5.0, help="closed-loop horizon [s] (S2 is 40 s)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--build", help="a `dobsim build --out` folder (default: build into a temporary one)")
    args = ap.parse_args(argv)
    print("EKF cost per sample [us] (spec S4: n=4 56 algebra / 130 total; n=7 54 / 205)")
    print(f"  {'n':>3s}{'algebra':>10s}{'M,N,dM,dN':>11s}{'total':>9s}{'spec total':>12s}")
    for n, spec in ((4, 130), (7, 205)):
        a, m, tot = ekf_cost(n, args.repeat)
        print(f"  {n:3d}{a:10.1f}{m:11.1f}{tot:9.1f}{spec:12d}")
    steps = int(round(args.stop / 1e-3))
    t_direct, t_fmu, t_setup = closed_loop(args.stop, args.repeat, args.build)
    print(f"\nClosed-loop S2 (robot B, DOB bench), {args.stop:g} s = {steps} steps of 1 ms, 7 components")
    print(f"  direct (no FMI):        {t_direct:7.2f} s  = {t_direct / steps * 1e6:6.0f} us/step")
    print(f"  FMUs + orchestrator:    {t_fmu:7.2f} s  = {(t_fmu - t_setup) / steps * 1e6:6.0f} us/step "
          f"(+ {t_setup:.2f} s load/initialise)")
    print(f"  FMI + master overhead:  {(t_fmu - t_setup - t_direct) / steps * 1e6:6.0f} us/step "
          f"({(t_fmu - t_setup - t_direct) / steps / 7 * 1e6:.0f} us per component and step)")
    print(f"  full S2 (40 s) estimate: direct {t_direct / args.stop * 40:.0f} s, FMUs {(t_fmu - t_setup) / args.stop * 40 + t_setup:.0f} s")
    total, parts = direct_split(min(args.stop, 2.0))
    print("\nWhere the direct loop's time goes (cProfile, cumulative share):")
    for k, v in parts.items():
        print(f"  {k:<28s}{100 * v / total:5.1f} %")
    print(f"  {'rest (loop, recording)':<28s}{100 * (1 - sum(parts.values()) / total):5.1f} %")


if __name__ == "__main__":
    main()
