"""Per-step cost of the FMI 3.0 build of a system against its FMI 2.0 build, side by side in one run.

The same system (same SSD, same components' Python code) packed twice by ``dobsim build``:
``ssp/<name>.ssp`` with FMI 2.0 FMUs (pythonfmu) and ``ssp3/<name>.ssp`` with FMI 3.0 FMUs
(pythonfmu3), stepped by dobsim's compiled kernel (Gauss-Seidel, every signal recorded in
memory). Method and child processes are those of bench_engines.py: each run in its own fresh
Python process pinned to one core, CPU time of the stepping loop alone ("step") and including
loading ("total"), best of --repeat runs per build, the runs of the two builds interleaved
(2.0, 3.0, 2.0, 3.0, ...) so that a change in the machine's load hits both.

    python benchmarks/bench_fmi3.py --build BUILD [--repeat 3] [--steps 10000]
        [--paper-steps 2000] [--systems example/msd_pd,oadp/oadp,...] [--kernels compiled,python]

BUILD is a folder made by ``dobsim build --out BUILD`` (it has ssp/ and ssp3/).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from bench_engines import PAPERS, measure

SYSTEMS = ("example/msd_pd", *PAPERS.values())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build", help="folder made by `dobsim build --out`")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--steps", type=int, default=10000, help="macro steps of the example")
    ap.add_argument("--paper-steps", type=int, default=2000, help="macro steps of each paper system")
    ap.add_argument("--systems", default=",".join(SYSTEMS))
    ap.add_argument("--kernels", default="compiled", help="compiled and/or python")
    ap.add_argument("--timeout", type=float, default=900.0, help="per child process [s]")
    a = ap.parse_args()
    build = Path(a.build)
    if not (build / "ssp3").is_dir():
        raise SystemExit(f"{build}/ssp3 not found: run `dobsim build --out {build}` first")
    from dobsim.orchestrator.system import open_system
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {os.uname().machine}, "
          f"{os.cpu_count()} cores, Python {sys.version.split()[0]}; each run in a fresh process "
          f"on core 0, best of {a.repeat} interleaved runs per build; CPU us per macro step")
    print(f"{'system':22s} {'kernel':9s} {'steps':>6s} {'FMI 2.0':>9s} {'FMI 3.0':>9s} {'3.0/2.0':>8s}"
          f" {'incl. load 2.0':>15s} {'3.0':>9s} {'3.0/2.0':>8s}")
    with tempfile.TemporaryDirectory(prefix="bench_fmi3_") as tmp:
        for name in a.systems.split(","):
            n = a.steps if name.startswith("example/") else a.paper_steps
            h = open_system(build / "ssp" / f"{name}.ssp", Path(tmp) / name.replace("/", "_"))[0].experiment.step
            for kernel in a.kernels.split(","):
                runs = {"ssp": [], "ssp3": []}
                for _ in range(a.repeat):  # interleaved, so that a change in load hits both builds
                    for folder, out in runs.items():
                        out.append(measure({"engine": f"dobsim-{kernel}", "ssp": build / folder / f"{name}.ssp",
                                            "h": h, "n": n, "repeat": 1}, a.timeout))
                failed = [r for out in runs.values() for r in out if not isinstance(r, dict)]
                if failed:
                    print(f"{name:22s} {kernel:9s} {n:6d} {failed[0]}")
                    continue
                res = [{key: min(r[key] for r in out) for key in ("step", "total")} for out in runs.values()]
                (s2, s3), (t2, t3) = ([r[key] / n * 1e6 for r in res] for key in ("step", "total"))
                print(f"{name:22s} {kernel:9s} {n:6d} {s2:9.2f} {s3:9.2f} {s3 / s2:8.2f}"
                      f" {t2:15.1f} {t3:9.1f} {t3 / t2:8.2f}")


if __name__ == "__main__":
    main()
