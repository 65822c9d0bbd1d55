"""Per-step cost of dobsim against other co-simulation engines, side by side in one run.

Cases: (a) a closed loop of two stock pythonfmu FMUs (first-order plant, P controller), built
here with pythonfmu; (a2) the same loop and arithmetic as two dobsim FMUs (dobsim.Component),
built here; (b) dobsim's example (5 FMUs); (c) a loop of two C FMUs (Gain + Lag from
tests/cfmu), compiled here; (d) the main system of each paper (oadp/oadp, qcm/s2_dob,
flexjoint/c3, liu2024/s2). Engines: dobsim with the Python and the compiled kernel, ecos
in-process (ecospy), libcosim (libcosimpy), FMPy ``simulate_ssp``, and the direct loop without
FMI where one exists: the studies' direct loops (studies/*/direct.py) for oadp, qcm and
flexjoint, bench_example.direct and bench_liu2024.direct_s2, which call every component's own
algorithm as its FMU does (tests/test_benchmarks.py checks their plant trajectories against the
FMU runs, bit for bit).

Method: every (case, engine) runs in its own fresh Python process pinned to one core
(``taskset -c 0``), best of --repeat runs in that process; the ratios come from this one run.
"step" is the stepping loop alone (for FMPy, whose runner has no separate loading, the marginal
cost between a run of n and of n/10 steps); "total" includes loading, instantiation and
initialisation. Times are the CPU time of the child process (all its threads), which a loaded
machine disturbs less than wall time; the last column is the wall-clock stepping time (on an
idle machine the two agree, the process being pinned to one core). dobsim records every signal at every step in memory; ecos and libcosim run
without observers; FMPy records its outputs. An engine that crashes (ecos has been seen to
segfault on dobsim FMUs) is reported as "crashed" with the signal.

    python benchmarks/bench_engines.py --build BUILD [--repeat 3] [--steps 10000]
        [--paper-steps 2000] [--cases a,b,c,d] [--engines dobsim-python,dobsim-compiled,...]

BUILD is a folder made by ``dobsim build --out BUILD``. The dobsim engines step an Execution
directly (``Execution.step()``; ``plan.for_execution(ex).run`` in chunks), so "step" leaves
out the observers.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import warnings
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ENGINES = ("direct", "dobsim-python", "dobsim-compiled", "ecos", "libcosim", "fmpy")
PAPERS = {"oadp": "oadp/oadp", "qcm": "qcm/s2_dob", "flexjoint": "flexjoint/c3", "liu2024": "liu2024/s2"}

# --- case (a): two stock pythonfmu FMUs -----------------------------------------------------

STOCK_PLANT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Plant(Fmi2Slave):
    """First-order plant y' = (u - y) / tau, explicit Euler."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau, self.u, self.y = 0.5, 0.0, 0.0
        self.register_variable(Real("tau", causality=Fmi2Causality.parameter, variability="fixed"))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y += step_size * (self.u - self.y) / self.tau
        return True
'''

STOCK_CONTROLLER = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Controller(Fmi2Slave):
    """P controller u = kp (r - y)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.kp, self.r, self.y, self.u = 2.0, 1.0, 0.0, 0.0
        self.register_variable(Real("kp", causality=Fmi2Causality.parameter, variability="fixed"))
        self.register_variable(Real("r", causality=Fmi2Causality.parameter, variability="fixed"))
        self.register_variable(Real("y", causality=Fmi2Causality.input))
        self.register_variable(Real("u", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.u = self.kp * (self.r - self.y)
        return True
'''


# case (a'): the same loop and arithmetic as two dobsim FMUs (dobsim.Component), built here
DOBSIM_LOOP = '''
from dobsim import Component, Input, Output, Parameter


class LoopPlant(Component):
    """First-order plant y' = (u - y) / tau, explicit Euler (the stock Plant's arithmetic)."""
    output_reads_inputs = False
    parameters = (Parameter("tau", 0.5),)
    inputs = (Input("u"),)
    outputs = (Output("y"),)

    def setup(self):
        self.state = 0.0

    def output(self):
        self.y["y"][...] = self.state

    def step(self, t, h):
        self.state += h * (float(self.u["u"]) - self.state) / float(self.p["tau"])


class LoopController(Component):
    """P controller u = kp (r - y), its output the last step's (the stock Controller's)."""
    output_reads_inputs = False
    parameters = (Parameter("kp", 2.0), Parameter("r", 1.0))
    inputs = (Input("y"),)
    outputs = (Output("u"),)

    def setup(self):
        self.u_now = 0.0

    def output(self):
        self.y["u"][...] = self.u_now

    def step(self, t, h):
        self.u_now = float(self.p["kp"]) * (float(self.p["r"]) - float(self.u["y"]))
'''


def make_dobsim_loop(work, stop):
    """The two dobsim FMUs of DOBSIM_LOOP in a plain SSP 1.0 archive."""
    from cfmu.system import make_ssp
    from dobsim.fmus.tooling.fmi2 import build_fmu
    from dobsim.fmus.tooling.user import classes_of
    src = work / "dobsim_loop.py"
    src.write_text(DOBSIM_LOOP)
    classes = classes_of([src])
    fmus = {name: build_fmu(model, work / "dobsim_loop", classes)
            for name, model in (("plant", "LoopPlant"), ("controller", "LoopController"))}
    return make_ssp(work / "dobsim_loop.ssp", fmus, [("plant.y", "controller.y"), ("controller.u", "plant.u")],
                    stop=stop)


def make_stock_loop(work, stop):
    """The two stock pythonfmu FMUs in a plain SSP 1.0 archive (no dobsim annotation)."""
    from pythonfmu.builder import FmuBuilder
    from cfmu.system import make_ssp
    fmus = {}
    for name, cls, src in (("plant", "Plant", STOCK_PLANT), ("controller", "Controller", STOCK_CONTROLLER)):
        script = work / f"{cls.lower()}.py"
        script.write_text(textwrap.dedent(src))
        fmus[name] = FmuBuilder.build_FMU(script, dest=work)
    return make_ssp(work / "stock_loop.ssp", fmus, [("plant.y", "controller.y"), ("controller.u", "plant.u")],
                    stop=stop)


def make_c_loop(work, stop):
    """Lag and Gain (tests/cfmu) closing a loop, in a plain SSP 1.0 archive."""
    from cfmu import build
    from cfmu.system import make_ssp
    return make_ssp(work / "c_loop.ssp", {"lag": build("Lag", work), "gain": build("Gain", work)},
                    [("lag.y", "gain.u"), ("gain.y", "lag.u")], stop=stop)


BARE_C_LOOP = r"""
/* The Lag + Gain loop with no master: the FMUs' own cost per macro step (SetReal, DoStep,
 * GetReal on each, Gauss-Seidel order Lag then Gain). argv: lag.so lag_guid gain.so gain_guid n */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                   fmi2String m, ...) { (void)e; (void)n; (void)s; (void)c; (void)m; }

typedef struct {
    fmi2Component c;
    fmi2SetRealTYPE *set; fmi2GetRealTYPE *get; fmi2DoStepTYPE *step;
} Fmu;

static Fmu load(const char *so, const char *guid, const fmi2CallbackFunctions *cb) {
    void *h = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!h) { fprintf(stderr, "%s\n", dlerror()); exit(1); }
    fmi2InstantiateTYPE *inst = (fmi2InstantiateTYPE *)dlsym(h, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)dlsym(h, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)dlsym(h, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *leave = (fmi2ExitInitializationModeTYPE *)dlsym(h, "fmi2ExitInitializationMode");
    Fmu f = {inst("x", fmi2CoSimulation, guid, "file:///tmp", cb, fmi2False, fmi2False),
             (fmi2SetRealTYPE *)dlsym(h, "fmi2SetReal"), (fmi2GetRealTYPE *)dlsym(h, "fmi2GetReal"),
             (fmi2DoStepTYPE *)dlsym(h, "fmi2DoStep")};
    if (!f.c || setup(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0) || enter(f.c) || leave(f.c)) exit(2);
    return f;
}

int main(int argc, char **argv) {
    if (argc != 6) return 3;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    Fmu lag = load(argv[1], argv[2], &cb), gain = load(argv[3], argv[4], &cb);
    long n = atol(argv[5]);
    const fmi2ValueReference U = 1, Y = 2;
    double y_lag = 0.0, y_gain = 0.0, h = 1e-3;
    struct timespec t0, t1, c0, c1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
    for (long k = 0; k < n; k++) {
        if (lag.set(lag.c, &U, 1, &y_gain) || lag.step(lag.c, k * h, h, fmi2True) ||
            lag.get(lag.c, &Y, 1, &y_lag) || gain.set(gain.c, &U, 1, &y_lag) ||
            gain.step(gain.c, k * h, h, fmi2True) || gain.get(gain.c, &Y, 1, &y_gain)) return 4;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
    printf("%.9f %.9f\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec),
           (c1.tv_sec - c0.tv_sec) + 1e-9 * (c1.tv_nsec - c0.tv_nsec));
    return 0;
}
"""


def make_bare_c_loop(work):
    """Compile BARE_C_LOOP against the Lag and Gain FMUs make_c_loop built; its command line."""
    import fmpy
    from fmpy import read_model_description
    exe, src = work / "bare_c_loop", work / "bare_c_loop.c"
    src.write_text(BARE_C_LOOP)
    subprocess.run(["cc", "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-o", str(exe), str(src),
                    "-ldl"], check=True)
    args = []
    for name in ("Lag", "Gain"):
        fmu = work / f"{name}.fmu"
        with zipfile.ZipFile(fmu) as f:
            f.extract(f"binaries/linux64/{name}.so", work / name)
        args += [str(work / name / "binaries" / "linux64" / f"{name}.so"),
                 read_model_description(str(fmu)).guid]
    return [str(exe), *args]


# --- the engines (each runs in a child process) ---------------------------------------------

class Clock(tuple):
    """(wall, CPU) seconds; differences and scaling apply to both."""

    def __sub__(self, other):
        return Clock((self[0] - other[0], self[1] - other[1]))

    def __mul__(self, f):
        return Clock((self[0] * f, self[1] * f))


def now():
    return Clock((time.perf_counter(), time.process_time()))


def _dobsim_sim(ssp, h, n, order):
    from dobsim.orchestrator.execution import Execution, RunOptions
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ex = Execution(ssp, RunOptions(master="gauss-seidel", step=h, start=0.0, stop=n * h,
                                       order=list(order or [])))
    ex.initialize()
    return ex


def run_dobsim_python(spec, n):
    import numpy as np
    t0 = now()
    sim = _dobsim_sim(spec["ssp"], spec["h"], n, spec.get("order"))
    rows = np.empty((n + 1, len(sim.sig)))
    rows[0] = sim.sig
    t1 = now()
    for k in range(1, n + 1):
        sim.step()
        rows[k] = sim.sig
    t2 = now()
    sim.close()
    return t2 - t1, now() - t0


def run_dobsim_compiled(spec, n):
    import numpy as np
    from dobsim.orchestrator import plan
    t0 = now()
    sim = _dobsim_sim(spec["ssp"], spec["h"], n, spec.get("order"))
    K = plan.for_execution(sim)
    rows, times = np.empty((n + 1, len(sim.sig))), np.empty(n + 1)
    rows[0] = sim.sig
    chunk = max(1, n // 200)  # the master returns to Python per chunk (progress, file output)
    t1 = now()
    k = 0
    while k < n:
        code, k_reached, n_rows, comp, detail = K.run(k, min(k + chunk, n), n, 1, times[k + 1:],
                                                      rows[k + 1:])
        if code:
            raise RuntimeError(f"kernel stopped at k={k_reached}: code {code}, component {comp}, {detail}")
        k = k_reached
    t2 = now()
    sim.close()
    return t2 - t1, now() - t0


def run_ecos(spec, n):
    from ecospy import EcosSimulation
    t0 = now()
    sim = EcosSimulation(ssp_path=str(spec["ssp"]), step_size=spec["h"])
    sim.init()
    t1 = now()
    sim.step(n)
    t2 = now()
    sim.terminate()
    sim.free()
    return t2 - t1, now() - t0


def run_libcosim(spec, n):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    t0 = now()
    ex = CosimExecution.from_ssp_file(str(spec["ssp"]), step_size=int(round(spec["h"] * 1e9)))
    ex.step(1)  # libcosim initialises on its first step; count it as loading
    t1 = now()
    if not ex.step(n - 1):
        raise RuntimeError("libcosim step failed")
    t2 = now()
    del ex
    return (t2 - t1) * (n / (n - 1)), now() - t0


def run_fmpy(spec, n):
    from fmpy.ssp.simulation import simulate_ssp
    h = spec["h"]

    def total(steps):
        t0 = now()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            simulate_ssp(str(spec["ssp"]), stop_time=steps * h, step_size=h)
        return now() - t0
    small = max(1, n // 10)
    total(1)  # the first run of a process pays FMPy's lazy imports
    t_small, t_n = total(small), total(n)
    return (t_n - t_small) * (n / (n - small)), t_n


def run_direct(spec, n):
    h, case = spec["h"], spec["case"]
    stop = n * h
    if case == "c":
        out = subprocess.run([*spec["bare"], str(n)], check=True, capture_output=True, text=True).stdout
        t = Clock(map(float, out.split()))
        return t, t
    if case in ("a", "a2"):  # the same arithmetic
        from pythonfmu.fmi2slave import Fmi2Slave  # noqa: F401  (the classes need pythonfmu)
        namespace = {}
        exec(textwrap.dedent(STOCK_PLANT), namespace)
        exec(textwrap.dedent(STOCK_CONTROLLER), namespace)
        plant, ctrl = namespace["Plant"](instance_name="p"), namespace["Controller"](instance_name="c")

        def fn():
            for k in range(n):
                ctrl.y = plant.y
                ctrl.do_step(k * h, h)
                plant.u = ctrl.u
                plant.do_step(k * h, h)
    elif case == "b":
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from bench_example import direct
        def fn(): direct(stop, h)
    elif case == "oadp":
        from dobsim.studies.oadp.direct import simulate_direct
        def fn(): simulate_direct(stop=stop, h=h)
    elif case == "qcm":
        from dobsim.studies.qcm.direct import run
        def fn(): run("S2", stop=stop)
    elif case == "flexjoint":
        from dobsim.studies.flexjoint.direct import run_case1
        def fn(): run_case1(step=h, stop=stop)
    elif case == "liu2024":  # the ten components' algorithms (the study's loop computes its signals with math)
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from bench_liu2024 import direct_s2
        def fn(): direct_s2(stop, h)
    else:
        raise LookupError(f"no direct loop for case {case!r}")
    t0 = now()
    fn()
    t = now() - t0
    return t, t


RUNNERS = {"direct": run_direct, "dobsim-python": run_dobsim_python,
           "dobsim-compiled": run_dobsim_compiled, "ecos": run_ecos, "libcosim": run_libcosim,
           "fmpy": run_fmpy}


def child(spec_json):
    spec = json.loads(spec_json)
    spec["ssp"] = spec.get("ssp") and Path(spec["ssp"])
    runner = RUNNERS[spec["engine"]]
    runs = [runner(spec, spec["n"]) for _ in range(spec["repeat"])]
    print(json.dumps({"step": min(r[0][1] for r in runs), "total": min(r[1][1] for r in runs),
                      "step_wall": min(r[0][0] for r in runs), "total_wall": min(r[1][0] for r in runs)}))


# --- the parent: prepare, run every child, print --------------------------------------------

def measure(spec, timeout):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests"),
                                                        os.environ.get("PYTHONPATH", "")]),
               OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    cmd = ["taskset", "-c", "0", sys.executable, __file__, "--child", json.dumps(spec, default=str)]
    try:
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return "timeout"
    if run.returncode < 0:
        return f"crashed ({signal.Signals(-run.returncode).name})"
    if run.returncode != 0:
        last = (run.stderr.strip().splitlines() or ["?"])[-1]
        return f"failed: {last[:60]}"
    return json.loads(run.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build", help="folder made by `dobsim build --out`")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--steps", type=int, default=10000, help="macro steps of cases a, b, c")
    ap.add_argument("--paper-steps", type=int, default=2000, help="macro steps of each paper system")
    ap.add_argument("--cases", default="a,a2,b,c,d")
    ap.add_argument("--engines", default=",".join(ENGINES))
    ap.add_argument("--timeout", type=float, default=900.0, help="per child process [s]")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        return child(a.child)
    sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
    build = Path(a.build)
    if not (build / "ssp").is_dir():
        raise SystemExit(f"{build}/ssp not found: run `dobsim build --out {build}` first")
    with tempfile.TemporaryDirectory(prefix="bench_engines_") as tmp:
        run_all(a, build, Path(tmp))


def run_all(a, build, work):
    """Prepare the cases in `work`, measure every (case, engine), print the tables."""
    cases, wanted = a.cases.split(","), a.engines.split(",")
    plan = []  # (label, spec without engine)
    if "a" in cases:
        plan.append(("(a) 2 stock pythonfmu FMUs", {"case": "a", "ssp": make_stock_loop(work, a.steps * 1e-3),
                                                    "h": 1e-3, "n": a.steps, "order": ["plant", "controller"]}))
    if "a2" in cases:
        plan.append(("(a') the same loop, 2 dobsim FMUs", {"case": "a2", "ssp": make_dobsim_loop(work, a.steps * 1e-3),
                                                          "h": 1e-3, "n": a.steps, "order": ["plant", "controller"]}))
    if "b" in cases:
        plan.append(("(b) example msd_pd", {"case": "b", "ssp": build / "ssp/example/msd_pd.ssp",
                                            "h": 1e-3, "n": a.steps}))
    if "c" in cases:
        ssp = make_c_loop(work, a.steps * 1e-3)
        plan.append(("(c) 2 C FMUs (Lag+Gain); direct: the FMUs' calls from a bare C loop",
                     {"case": "c", "ssp": ssp, "h": 1e-3, "n": a.steps, "bare": make_bare_c_loop(work)}))
    if "d" in cases:
        from dobsim.orchestrator.system import open_system
        for case, name in PAPERS.items():
            ssp = build / "ssp" / f"{name}.ssp"
            h = open_system(ssp, work / case)[0].experiment.step
            plan.append((f"(d) {name}", {"case": case, "ssp": ssp, "h": h, "n": a.paper_steps}))
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {os.uname().machine}, "
          f"{os.cpu_count()} cores, Python {sys.version.split()[0]}; each engine in a fresh process "
          f"on core 0, best of {a.repeat}")
    for label, spec in plan:
        res = {}
        for engine in ENGINES:
            if engine not in wanted:
                continue
            res[engine] = measure({**spec, "engine": engine, "repeat": a.repeat}, a.timeout)
        report(label, spec, res)


def report(label, spec, res):
    """One table: us per macro step (stepping, incl. loading) and the ratios."""
    ok = {e: r for e, r in res.items() if isinstance(r, dict)}
    ref, direct, n = ok.get("dobsim-compiled"), ok.get("direct"), spec["n"]
    print(f"\n{label}: {n} steps of {spec['h']:g} s")
    print(f"  {'engine':16s} {'us/step':>8s} {'x compiled':>10s} {'x direct':>9s} "
          f"{'incl. load':>10s} {'x compiled':>10s} {'wall us/step':>12s}")
    for engine, r in res.items():
        if engine not in ok:
            print(f"  {engine:16s} {r}")
            continue

        def ratio(key, base, width):
            return f"{r[key] / base[key]:{width}.2f}" if base else f"{'-':>{width}s}"
        total = f"{r['total'] / n * 1e6:10.1f}" if engine != "direct" else f"{'-':>10s}"
        print(f"  {engine:16s} {r['step'] / n * 1e6:8.2f} {ratio('step', ref, 10)} "
              f"{ratio('step', direct, 9)} {total} "
              f"{ratio('total', ref, 10) if engine != 'direct' else '-':>10s} "
              f"{r['step_wall'] / n * 1e6:12.2f}")


if __name__ == "__main__":
    main()
