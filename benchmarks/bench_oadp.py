"""Wall and CPU time of the OADP 300 s scenario through FMUs + SSP against the same algorithms
stepped directly in Python (studies/oadp/direct.py), plus where the time goes per FMU call.

    python benchmarks/bench_oadp.py [--stop 300] [--build DIR] [--breakdown-stop 5]

Run on demand (not a test). Prints one table.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def breakdown(ssp, stop):
    """Per component and FMI call: mean wall time per macro step [us]."""
    import dobsim.orchestrator.fmu as F
    from dobsim.orchestrator import RunOptions as Options, Simulation
    acc = defaultdict(float)
    # the FMI 2.0 instance's doStep, and the get/set of every port (the base class's read/write)
    calls = {"do_step": (F.Instance2, "do_step"), "get_outputs": (F.Instance, "read"),
             "set_inputs": (F.Instance, "write")}
    originals = {m: getattr(cls, attr) for m, (cls, attr) in calls.items()}

    def wrap(meth, orig):
        def w(self, *a):
            t = time.perf_counter()
            r = orig(self, *a)
            acc[(self.name, meth)] += time.perf_counter() - t
            return r
        return w
    for m, o in originals.items():
        setattr(calls[m][0], calls[m][1], wrap(m, o))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim = Simulation(ssp, Options(stop=stop))
        sim.initialize()
        acc.clear()
        n = int(round(stop / sim.settings.step))
        t0 = time.perf_counter()
        for _ in range(n):
            sim.step()
        total = time.perf_counter() - t0
        sim.close()
    finally:
        for m, o in originals.items():
            setattr(calls[m][0], calls[m][1], o)
    return total / n * 1e6, {k: v / n * 1e6 for k, v in acc.items()}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--stop", type=float, default=300.0)
    p.add_argument("--build", help="folder to build the FMUs/SSP into (default: a temporary one)")
    p.add_argument("--breakdown-stop", type=float, default=5.0, help="length of the per-call timing run [s]")
    args = p.parse_args(argv)
    from dobsim.orchestrator import simulate
    from dobsim.studies.oadp.direct import simulate_direct
    from dobsim.studies._harness import ensure_build
    out = Path(args.build or tempfile.mkdtemp(prefix="bench_oadp_"))
    ssp = ensure_build(out, progress=lambda m: None) / "ssp" / "oadp" / "oadp.ssp"
    steps = int(round(args.stop / 1e-3))

    def fmu_run():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return simulate(ssp, stop=args.stop)
    _, w_fmu, c_fmu = timed(fmu_run)
    _, w_dir, c_dir = timed(lambda: simulate_direct(stop=args.stop))
    print(f"OADP scenario, {args.stop:g} s at 1 ms = {steps} steps, 7 FMUs (plant, reference, disturbance, "
          "probing, probing switch, observer, controller)")
    print(f"{'':28s}{'wall [s]':>10s}{'CPU [s]':>10s}{'CPU/step [us]':>15s}")
    print(f"{'FMUs + SSP (orchestrator)':28s}{w_fmu:10.1f}{c_fmu:10.1f}{c_fmu / steps * 1e6:15.0f}")
    print(f"{'direct Python, no FMI':28s}{w_dir:10.1f}{c_dir:10.1f}{c_dir / steps * 1e6:15.0f}")
    print(f"ratio FMU / direct: wall {w_fmu / w_dir:.1f}x, CPU {c_fmu / c_dir:.1f}x")
    per_step, calls = breakdown(ssp, args.breakdown_stop)
    inside = sum(calls.values())
    print(f"\nper macro step ({args.breakdown_stop:g} s run): {per_step:.0f} us wall, of which {inside:.0f} us "
          f"in FMU calls, {per_step - inside:.0f} us in the master")
    by_comp = defaultdict(dict)
    for (comp, meth), v in calls.items():
        by_comp[comp][meth] = v
    print(f"{'component':16s}{'do_step':>9s}{'get':>7s}{'set':>7s}  [us per step]")
    for comp, d in sorted(by_comp.items(), key=lambda kv: -sum(kv[1].values())):
        print(f"{comp:16s}{d.get('do_step', 0):9.1f}{d.get('get_outputs', 0):7.1f}{d.get('set_inputs', 0):7.1f}")


if __name__ == "__main__":
    main()
