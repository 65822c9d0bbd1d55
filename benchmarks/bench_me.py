"""Model Exchange: dobsim's ME path against FMPy's on the Van der Pol C test FMU (tests/cfmu,
mu = 1), 100 s with output every 10 ms: CVODE at FMPy's default tolerances (rtol 1e-5, atol rtol
x nominal; both use the SUNDIALS libraries fmpy ships), and explicit Euler at 1 ms. Each (case,
engine) runs in a fresh process (pinned to one core with taskset when there is one), best of N;
the table gives the simulation time inside the process (after imports), the whole process and
x0 at the end (the engines agree). A third row is the stiff case (mu = 1000 over 30 times the
time, output every 1 s), where the right-hand side (compiled in dobsim, Python in FMPy) weighs
more than the communication points.

    python benchmarks/bench_me.py [--stop 100] [--repeat 3]

FMPy's Euler steps at its output interval (``step_size`` only has to divide it), so its Euler
row records every 1 ms; dobsim's records every 10 ms and takes ten Euler steps in between.
Targets (issue 25): dobsim 3x faster than FMPy with CVODE, 5x with Euler at 1 ms.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import json, sys, time
engine, solver, fmu, stop = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
if engine == "fmpy":
    import fmpy
    t0 = time.perf_counter()
    if solver == "stiff":
        r = fmpy.simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", stop_time=30 * stop, output_interval=1.0,
                              start_values={"mu": 1000.0}, record_events=False)
    elif solver == "cvode":
        r = fmpy.simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", stop_time=stop, output_interval=0.01,
                              record_events=False)
    else:
        r = fmpy.simulate_fmu(fmu, fmi_type="ModelExchange", solver="Euler", step_size=1e-3, output_interval=1e-3,
                              stop_time=stop, record_events=False)
    x = float(r["x0"][-1])
else:
    from dobsim.orchestrator import simulate
    t0 = time.perf_counter()
    if solver == "stiff":
        r = simulate(fmu, interface="me", stop=30 * stop, step=1.0, parameters={"VanDerPol.mu": 1000.0})
    else:
        kw = {} if solver == "cvode" else dict(solver="euler", solver_step=1e-3)
        r = simulate(fmu, interface="me", stop=stop, step=0.01, **kw)
    x = float(r["VanDerPol.x0"][-1])
print(json.dumps({"sim": time.perf_counter() - t0, "x0": x}))
"""

CASES = (("CVODE rtol 1e-5", "cvode"), ("Euler 1 ms", "euler"), ("CVODE stiff: mu 1000, 30x longer, output 1 s", "stiff"))
ENGINES = ("dobsim", "fmpy")


def run(engine, solver, fmu, stop, repeat):
    """Best of ``repeat`` fresh processes: (simulation s, process s, x0 at stop)."""
    # one core: the first this process may use (run it under `taskset -c N` to choose)
    pin = ["taskset", "-c", str(min(os.sched_getaffinity(0)))] if shutil.which("taskset") else []
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        proc = subprocess.run([*pin, sys.executable, "-c", CHILD, engine, solver, str(fmu), str(stop)],
                              capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
        out = json.loads(proc.stdout.strip().splitlines()[-1])
        if best is None or out["sim"] < best[0]:
            best = (out["sim"], wall, out["x0"])
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stop", type=float, default=100.0, help="simulated time [s] (default 100)")
    ap.add_argument("--repeat", type=int, default=3, help="fresh processes per (case, engine), best taken")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    from tests.cfmu import build
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build("VanDerPol", tmp)
        if args.stop < 1:  # the stiff row needs whole output seconds
            CASES_RUN = CASES[:2]
        else:
            CASES_RUN = CASES
        print(f"Van der Pol (mu = 1), {args.stop:g} s, output every 10 ms; best of {args.repeat}\n")
        print("| case | dobsim sim [s] | FMPy sim [s] | FMPy / dobsim | dobsim process [s] | FMPy process [s] "
              "| x0 dobsim | x0 FMPy |")
        print("|---|---|---|---|---|---|---|---|")
        for label, solver in CASES_RUN:
            d, f = (run(e, solver, fmu, args.stop, args.repeat) for e in ENGINES)
            print(f"| {label} | {d[0]:.3f} | {f[0]:.3f} | {f[0] / d[0]:.2f} | {d[1]:.3f} | {f[1]:.3f} "
                  f"| {d[2]:.6f} | {f[2]:.6f} |")


if __name__ == "__main__":
    main()
