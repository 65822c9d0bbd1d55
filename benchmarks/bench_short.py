"""Short runs: one FMU, 10 steps, wall clock from process start, in each tool's own command line
(issue 27 item 4; run on demand):

    python benchmarks/bench_short.py [--build build] [--fmu FMU] [--steps 10] [--repeat 5]

Every run is a fresh process started by this script (so unpacking the FMU, loading its binary,
instantiation and the tool's imports all count), each writing its results file as it does by
default: ``dobsim run FMU --out DIR`` (results.csv and results.mcap), ``fmpy simulate FMU
--output-file F.csv`` and ecos's CLI ``ecos simulate --path FMU`` (the native executable the
ecospy wheel ships in ``ecospy/binaries``; its CSV). Best of --repeat, interleaved, on the cores
given by --cores: wall time and the process's CPU time (user + system, steadier on a loaded
machine). An engine that is not installed is reported as such. Each tool runs as installed:
one untimed run first, with Python allowed to write bytecode (PYTHONDONTWRITEBYTECODE removed),
so an editable checkout's modules are not compiled in every timed run as they would not be after
``pip install``.
"""
import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ENGINES = ("dobsim", "fmpy", "ecos")


def commands(engine, fmu, steps, h, out, ecos):
    """The command line of one run, or None when the engine is not installed."""
    stop = repr(steps * h)
    bindir = Path(sys.executable).parent
    if engine == "dobsim":
        exe = bindir / "dobsim"
        return [str(exe) if exe.exists() else sys.executable] + ([] if exe.exists() else ["-m", "dobsim"]) + [
            "run", fmu, "--stop", stop, "--step", repr(h), "--out", str(out / "dobsim"), "-q"]
    if engine == "fmpy":
        exe = bindir / "fmpy"
        if not exe.exists():
            return None
        return [str(exe), "simulate", fmu, "--stop-time", stop, "--output-interval", repr(h),
                "--output-file", str(out / "fmpy.csv")]
    if ecos is None:
        return None
    return [str(ecos), "simulate", "--path", fmu, "--stopTime", stop, "--stepSize", repr(h), "-l", "err"]


def ecos_cli(tmp):
    """ecos's native CLI copied out of the ecospy wheel (which drops its exec bit), or None."""
    try:
        import ecospy
    except (ImportError, OSError):
        return None
    binaries = Path(ecospy.__file__).parent / "binaries"
    if not (binaries / "ecos").exists():
        return None
    shutil.copytree(binaries, Path(tmp) / "ecos")
    exe = Path(tmp) / "ecos" / "ecos"
    exe.chmod(0o755)
    return exe


def wall(cmd, cwd, cores):
    """(seconds from the process start to its end, its CPU seconds): on a loaded machine the
    CPU time is the steadier of the two."""
    pinned = ["taskset", "-c", cores] if cores and shutil.which("taskset") else []
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    proc = subprocess.run(pinned + cmd, cwd=cwd, capture_output=True, text=True, env=env)
    seconds = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{cmd[0]} failed ({proc.returncode}):\n{proc.stdout[-1500:]}\n{proc.stderr[-1500:]}")
    return seconds, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build", help="folder made by `dobsim build --out`")
    ap.add_argument("--fmu", help="the FMU (default: BUILD/fmus/MassSpringDamper.fmu)")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--step", type=float, default=1e-3, help="step size [s]")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--engines", default=",".join(ENGINES))
    ap.add_argument("--cores", default="0", help="taskset's core list ('' for none; default: %(default)s)")
    args = ap.parse_args()
    fmu = str(Path(args.fmu or Path(args.build) / "fmus" / "MassSpringDamper.fmu").resolve())
    engines = args.engines.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        ecos = ecos_cli(tmp) if "ecos" in engines else None
        best = {}
        for engine in engines:  # untimed: the bytecode an installed tool has
            cmd = commands(engine, fmu, args.steps, args.step, Path(tmp), ecos)
            if cmd is not None:
                wall(cmd, tmp, args.cores)
        for i in range(args.repeat):
            for engine in engines:
                out = Path(tmp) / f"{engine}-{i}"
                out.mkdir()
                cmd = commands(engine, fmu, args.steps, args.step, out, ecos)
                if cmd is None:
                    best[engine] = None
                    continue
                w, c = wall(cmd, out, args.cores)
                old = best.get(engine) or (float("inf"), float("inf"))
                best[engine] = (min(old[0], w), min(old[1], c))
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {os.uname().machine}, {os.cpu_count()} cores, "
          f"Python {sys.version.split()[0]}; {Path(fmu).name}, {args.steps} steps of {args.step:g} s, "
          f"fresh process per run (cores {args.cores or 'any'}), best of {args.repeat}")
    ref = best.get("dobsim")
    print(f"  {'engine':28s} {'wall [s]':>9s} {'x dobsim':>9s} {'CPU [s]':>9s} {'x dobsim':>9s}")
    labels = {"dobsim": "dobsim run", "fmpy": "fmpy simulate", "ecos": "ecos simulate (native CLI)"}
    for engine in engines:
        s = best.get(engine)
        if s is None:
            print(f"  {labels[engine]:28s} {'not installed':>9s}")
            continue
        print(f"  {labels[engine]:28s} {s[0]:9.3f} {s[0] / ref[0] if ref else float('nan'):9.2f} "
              f"{s[1]:9.3f} {s[1] / ref[1] if ref else float('nan'):9.2f}")


if __name__ == "__main__":
    main()
