"""Cost of one FMI call round (fmi2SetReal + fmi2DoStep + fmi2GetReal) of a dobsim FMU, run on
demand, side by side in one run:

* dobsim's MassSpringDamper FMU against a stock pythonfmu FMU with the same arithmetic
  (benchmarks/StockMassSpringDamper.py, built here with pythonfmu and given the native shim);
* each in a Python host (fmpy's ctypes bindings, preallocated arrays) and in a native host
  (tests/native_host.c, compiled here), with one instance, and with two instances stepped
  from two threads.

    python benchmarks/bench_fmu_calls.py [--fmu build/fmus/MassSpringDamper.fmu] [--steps 50000]

Every measurement is a fresh process pinned to one core (taskset), best of --repeat. In the
Python host the loop is timed inside the process; in the native host (which has no clock of
its own) a long and a short run are timed and the difference divided by the difference in
calls. Times are CPU time (user + system, all threads) -- on a shared machine wall time also
counts other processes -- and wall time, in µs per round per instance. Prints the ratios the
targets are stated in: dobsim / stock <= 1.3 (Python host), native / Python host <= 1.5.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STEP = 1e-3
STOCK = ROOT / "benchmarks" / "StockMassSpringDamper.py"


# --- worker: the Python host, run in its own process ------------------------------------------
def python_host(unzipped, model, guid, steps, threads):
    """Step `threads` instances, one per Python thread; returns CPU and wall time [s] and the
    last (t, x, v) of every instance."""
    import ctypes

    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(Path(unzipped) / "modelDescription.xml"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmus = []
    for i in range(threads):
        f = FMU2Slave(guid=guid, unzipDirectory=unzipped, modelIdentifier=model, instanceName=f"{model}.{i + 1}")
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        fmus.append(f)
    last = [None] * threads
    start = threading.Barrier(threads + 1)

    def loop(i):
        f = fmus[i]
        c, set_real, do_step, get_real = f.component, f.fmi2SetReal, f.fmi2DoStep, f.fmi2GetReal
        outs, values = (ctypes.c_uint * 2)(vr["x"], vr["v"]), (ctypes.c_double * 2)()
        ins, inputs = (ctypes.c_uint * 1)(vr["F"]), (ctypes.c_double * 1)()
        get_real(c, outs, 2, values)
        start.wait()
        t = 0.0
        for k in range(steps):  # the same calls as native_host -u
            inputs[0] = 1.0 - values[0]
            set_real(c, ins, 1, inputs)
            do_step(c, t, STEP, 1)
            get_real(c, outs, 2, values)
            t = (k + 1) * STEP
        last[i] = [t, values[0], values[1]]

    workers = [threading.Thread(target=loop, args=(i,)) for i in range(threads)]
    for w in workers:
        w.start()
    start.wait()
    cpu0, wall0 = time.process_time(), time.perf_counter()
    for w in workers:
        w.join()
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    for f in fmus:
        f.terminate()
        f.freeInstance()
    return {"cpu": cpu, "wall": wall, "last": last}


# --- driver --------------------------------------------------------------------------------
def pinned(cpu):
    return ["taskset", "-c", str(cpu)] if shutil.which("taskset") else []


def run_python_host(fmu, steps, threads, cpu):
    args = [*pinned(cpu), sys.executable, __file__, "--worker", json.dumps([*fmu, steps, threads])]
    proc = subprocess.run(args, capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    if proc.returncode != 0:
        raise SystemExit(f"Python host failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.splitlines()[-1])


def child_times(args):
    """(CPU, wall) [s] and stdout of one native process under `env -i`, CPU time from wait4."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        wall0 = time.perf_counter()
        pid = os.posix_spawnp("env", ["env", "-i", *args], os.environ, file_actions=[
            (os.POSIX_SPAWN_DUP2, out.fileno(), 1), (os.POSIX_SPAWN_DUP2, err.fileno(), 2)])
        _, status, usage = os.wait4(pid, 0)
        wall = time.perf_counter() - wall0
        out.seek(0)
        err.seek(0)
        if os.waitstatus_to_exitcode(status) != 0:
            raise SystemExit(f"{args[0]} failed ({status}):\n{err.read()[-2000:]}")
        return usage.ru_utime + usage.ru_stime, wall, out.read()


def native_times(exe, fmu, steps, threads, cpu):
    """(CPU, wall) [s] and last rows of one native-host process."""
    unzipped, model, guid = fmu
    args = [*pinned(cpu), str(exe), "-q", "-u", *(["-t"] if threads > 1 else []), repr(STEP), str(steps)]
    for _ in range(threads):
        args += [unzipped, model, guid, "2", "6", "7", "1", "5"]
    cpu_s, wall, out = child_times(args)
    return cpu_s, wall, [[float(v) for v in line.split()[1:]] for line in out.splitlines()]


def marginal(run, steps, repeat):
    """(CPU, wall) [s] per step of run(n): best of `repeat` long and short runs, differenced."""
    short = max(steps // 20, 1)
    long_cpu, long_wall = best([run(steps) for _ in range(repeat)])
    short_cpu, short_wall = best([run(short) for _ in range(repeat)])
    return (long_cpu - short_cpu) / (steps - short), (long_wall - short_wall) / (steps - short)


# --- ecos: the same engine in a Python host (ecospy) and as a native host (its CLI) -----------
def ecospy_host(fmu, steps):
    """CPU and wall time [s] of `steps` ecos steps of one FMU, in this (Python) process."""
    from ecospy import EcosSimulation, EcosSimulationStructure
    structure = EcosSimulationStructure()
    structure.add_model("msd", fmu)
    with EcosSimulation(structure=structure, step_size=STEP) as sim:
        sim.init()
        sim.step(10)
        cpu0, wall0 = time.process_time(), time.perf_counter()
        sim.step(steps)
        return {"cpu": time.process_time() - cpu0, "wall": time.perf_counter() - wall0}


def measure_ecos(fmu, steps, repeat, cpu, tmp):
    """µs per step of one FMU in ecospy (Python host) and the ecos CLI (native), or None when
    ecospy is not installed or cannot load its library."""
    try:
        import ecospy
    except (ImportError, OSError):
        return None
    cli = Path(tmp) / "ecos"
    shutil.copytree(Path(ecospy.__file__).parent / "binaries", cli)
    (cli / "ecos").chmod(0o755)  # the wheel drops the exec bit
    py = []
    for _ in range(repeat):
        proc = subprocess.run([*pinned(cpu), sys.executable, __file__, "--worker-ecos", json.dumps([fmu, steps])],
                              capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
        if proc.returncode != 0:
            raise SystemExit(f"ecospy failed:\n{proc.stderr[-2000:]}")
        r = json.loads(proc.stdout.splitlines()[-1])
        py.append((r["cpu"], r["wall"]))

    def run(n):
        return child_times([*pinned(cpu), str(cli / "ecos"), "simulate", "--path", fmu, "--stopTime",
                            repr(n * STEP), "--stepSize", repr(STEP), "--noCsv", "-l", "err"])[:2]
    native = marginal(run, steps, repeat)
    return {"python": tuple(v / steps * 1e6 for v in best(py)), "native": tuple(v * 1e6 for v in native)}


def best(samples):
    return min(s[0] for s in samples), min(s[1] for s in samples)


def measure(exe, fmu, steps, threads, repeat, cpu):
    """µs per round per instance: {"python": (cpu, wall), "native": (cpu, wall)}, and whether
    both hosts ended in the same state bit for bit."""
    py = [run_python_host(fmu, steps, threads, cpu) for _ in range(repeat)]
    n = steps * threads
    py_best = best([(r["cpu"], r["wall"]) for r in py])
    native = marginal(lambda s: native_times(exe, fmu, s, threads, cpu)[:2], steps, repeat)
    agree = native_times(exe, fmu, steps, threads, cpu)[2] == py[0]["last"]
    return {"python": tuple(v / n * 1e6 for v in py_best), "native": tuple(v / threads * 1e6 for v in native),
            "agree": agree, "last": py[0]["last"]}


def stock_fmu(tmp):
    """Build the stock pythonfmu FMU (bundling plants/) with the native shim; its path."""
    from pythonfmu.builder import FmuBuilder

    from dobsim.fmus.tooling import native
    built = Path(FmuBuilder.build_FMU(STOCK, dest=tmp, project_files=[ROOT / "plants"]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        native.add_shim(built)
    return built


def unzip(fmu, tmp):
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    d = Path(tmp) / md.coSimulation.modelIdentifier
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d)
    return str(d), md.coSimulation.modelIdentifier, md.guid


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fmu", default=str(ROOT / "build" / "fmus" / "MassSpringDamper.fmu"),
                    help="dobsim's MassSpringDamper FMU (default: build/fmus/)")
    ap.add_argument("--steps", type=int, default=50000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cpu", type=int, default=0, help="core to pin every process to")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--worker-ecos", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        unzipped, model, guid, steps, threads = json.loads(a.worker)
        print(json.dumps(python_host(unzipped, model, guid, steps, threads)))
        return
    if a.worker_ecos:
        print(json.dumps(ecospy_host(*json.loads(a.worker_ecos))))
        return
    if not Path(a.fmu).exists():
        raise SystemExit(f"{a.fmu} not found: run `dobsim build` first, or pass --fmu")
    cc = shutil.which(os.environ.get("CC", "cc"))
    if cc is None:
        raise SystemExit("no C compiler (cc) to build tests/native_host.c")
    with tempfile.TemporaryDirectory(prefix="bench_fmu_calls_") as tmp:
        tmp = Path(tmp)
        exe = tmp / "native_host"
        subprocess.run([cc, "-O2", "-o", str(exe), str(ROOT / "tests" / "native_host.c"), "-ldl", "-lpthread"],
                       check=True)
        fmus = {"dobsim": unzip(a.fmu, tmp / "dobsim"), "stock": unzip(stock_fmu(tmp / "stock"), tmp / "stock")}
        res = {(name, threads): measure(exe, fmu, a.steps, threads, a.repeat, a.cpu)
               for threads in (1, 2) for name, fmu in fmus.items()}
        ecos = measure_ecos(str(Path(a.fmu).resolve()), a.steps, a.repeat, a.cpu, tmp)
    same = all(res[("dobsim", n)]["last"] == res[("stock", n)]["last"] for n in (1, 2))
    print(f"{a.fmu}: set+doStep+get rounds, {a.steps} per instance, best of {a.repeat}, pinned to core {a.cpu}")
    print(f"dobsim and stock FMU end in the same state (bit for bit): {'yes' if same else 'NO'}")
    print(f"{'FMU':8s} {'threads':>7s} {'host':>7s} {'cpu us':>8s} {'wall us':>8s}  {'hosts agree':>11s}")
    for (name, threads), r in res.items():
        for host in ("python", "native"):
            c, w = r[host]
            print(f"{name:8s} {threads:7d} {host:>7s} {c:8.2f} {w:8.2f}  {'yes' if r['agree'] else 'NO':>11s}")
    print("\nratios (cpu / wall)                          target")
    for threads in (1, 2):
        d, s = res[("dobsim", threads)], res[("stock", threads)]
        rows = [(f"dobsim / stock, Python host, {threads} thread(s)", d["python"], s["python"], "<= 1.3"),
                (f"dobsim / stock, native host, {threads} thread(s)", d["native"], s["native"], ""),
                (f"dobsim native / Python host, {threads} thread(s)", d["native"], d["python"], "<= 1.5")]
        for label, num, den, target in rows:
            print(f"{label:44s} {num[0] / den[0]:5.2f} / {num[1] / den[1]:5.2f}  {target}")
    if ecos is None:
        print("\necos: ecospy not importable (pip install ecospy; apt-get install libtbb12), skipped")
        return
    print("\necos 0.7 stepping the dobsim FMU alone (doStep per step), µs per step (cpu / wall):")
    print(f"  ecospy in-process (Python host) {ecos['python'][0]:6.2f} / {ecos['python'][1]:6.2f}")
    print(f"  ecos simulate CLI (native host) {ecos['native'][0]:6.2f} / {ecos['native'][1]:6.2f}")
    print(f"  ecos CLI / ecospy               {ecos['native'][0] / ecos['python'][0]:6.2f} / "
          f"{ecos['native'][1] / ecos['python'][1]:6.2f}  target <= 1.5")


if __name__ == "__main__":
    main()
