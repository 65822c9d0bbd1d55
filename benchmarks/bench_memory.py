"""Peak memory of `dobsim run` against the simulated length (run on demand).

Each run is a fresh `dobsim run` process writing CSV and MCAP; its peak resident set size comes
from the kernel's accounting of the finished child (ru_maxrss). Results stream to disk and the
command line keeps no rows in memory, so the peak should not grow with the run length.

    python benchmarks/bench_memory.py [--build build] [--system oadp/oadp] [--stops 10 300]
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def peak_rss_mb(ssp, stop):
    """(peak RSS of one `dobsim run` child [MiB], wall time [s])."""
    with tempfile.TemporaryDirectory() as out:
        script = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True); "
                  "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-c", script, sys.executable, "-m", "dobsim", "run",
                               str(ssp), "--stop", str(stop), "--out", out, "-q"],
                              capture_output=True, text=True, check=True)
        return int(proc.stdout.split()[-1]) / 1024, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--system", default="oadp/oadp")
    ap.add_argument("--stops", type=float, nargs="+", default=[10.0, 300.0])
    args = ap.parse_args(argv)
    ssp = Path(args.build) / "ssp" / f"{args.system}.ssp"
    rows = [(stop, *peak_rss_mb(ssp, stop)) for stop in args.stops]
    print(f"{'stop [s]':>9} {'peak RSS [MiB]':>15} {'wall [s]':>9}")
    for stop, rss, wall in rows:
        print(f"{stop:9g} {rss:15.1f} {wall:9.1f}")
    print(f"peak RSS ratio longest/shortest: {rows[-1][1] / rows[0][1]:.3f} (target <= 1.10)")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONWARNINGS", "ignore")
    sys.exit(main())
