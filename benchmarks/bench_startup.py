"""Start-up time: ``import dobsim``, ``dobsim --help`` and ``from dobsim import simulate`` against a
bare interpreter, each in a fresh process (best of N, from a folder outside the checkout so it
cannot shadow the installed package).

    python benchmarks/bench_startup.py [--repeat 7]

Targets (issue 21): ``import dobsim`` and ``dobsim --help`` <= 0.15 s on the 2-core machine.
``python -X importtime -c "import dobsim"`` shows where the rest goes.
"""
import argparse
import shutil
import subprocess
import sys
import tempfile
import time

CASES = [
    ("python -c pass", [sys.executable, "-c", "pass"]),
    ("import dobsim", [sys.executable, "-c", "import dobsim"]),
    ("dobsim --help", [sys.executable, "-m", "dobsim", "--help"]),
    ("from dobsim import simulate", [sys.executable, "-c", "from dobsim import simulate; simulate"]),
]


def best(cmd, repeat, cwd):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=cwd, capture_output=True, check=True)
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)
    script = shutil.which("dobsim")
    cases = CASES + ([("dobsim --help (console script)", [script, "--help"])] if script else [])
    with tempfile.TemporaryDirectory() as cwd:
        print("| command | best [ms] |\n|---|---|")
        for label, cmd in cases:
            print(f"| {label} | {best(cmd, args.repeat, cwd) * 1000:.0f} |")


if __name__ == "__main__":
    main()
