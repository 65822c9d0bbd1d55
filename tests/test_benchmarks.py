"""Every script in benchmarks/ runs on a tiny size and prints its table (issue 27: benchmarks
that cannot rot). The measurements themselves are not checked here: speed targets live in the
scripts, measured side by side in one run, never in timed tests. The scripts that need only the
example system run in the fast lane; those that need the paper systems take the `built`
fixture (the full lane).
"""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks"


def run(script, *args, timeout=300):
    proc = subprocess.run([sys.executable, str(BENCH / script), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=BENCH)
    assert proc.returncode == 0, f"{script} failed:\n{proc.stdout[-1500:]}\n{proc.stderr[-3000:]}"
    return proc.stdout


def test_every_benchmark_script_has_a_smoke_run():
    scripts = {p.name for p in BENCH.glob("*.py")} - {"timing.py", "StockMassSpringDamper.py"}
    # test_package.py runs bench_startup, bench_session and bench_me on a tiny size
    covered = {s for s, *_ in FAST} | {s for s, *_ in FULL} | {"bench_startup.py", "bench_session.py", "bench_me.py"}
    assert scripts == covered


FAST = [  # (script, arguments, a line the table must have); {build}: a `dobsim build --out` folder
    ("bench_example.py", ("--build", "{build}", "--stop", 0.02, "--repeat", 1), "dobsim gauss-seidel"),
    ("bench_fmi3.py", ("--build", "{build}", "--repeat", 1, "--steps", 20, "--paper-steps", 10,
                       "--systems", "example/msd_pd"), "example/msd_pd"),
    ("bench_memory.py", ("--build", "{build}", "--system", "example/msd_pd", "--stops", 0.02, 0.04),
     "peak RSS ratio"),
]
FULL = [
    ("bench_engines.py", ("--build", "{build}", "--repeat", 1, "--steps", 50, "--paper-steps", 10), "direct"),
    ("bench_flexjoint.py", ("--build", "{build}", "--stop", 0.01, "--repeat", 1), "dobsim gauss-seidel"),
    ("bench_liu2024.py", ("--build", "{build}", "--stop", 0.02, "--repeat", 1), "direct loop"),
    ("bench_oadp.py", ("--build", "{build}", "--stop", 0.02, "--breakdown-stop", 0.01), "controller"),
    ("bench_qcm.py", ("--build", "{build}", "--stop", 0.01, "--repeat", 1), "Closed-loop S2"),
    ("bench_sweep.py", ("--build", "{build}", "--cases", 2, "--stop", 0.02), "speed-up"),
    ("bench_writers.py", ("--build", "{build}", "--stop", 0.02, "--repeat", 1), "JSON message into MCAP"),
    ("bench_fmu_calls.py", ("--fmu", "{build}/fmus/MassSpringDamper.fmu", "--steps", 2000, "--repeat", 1),
     "ecos CLI / ecospy"),
    ("tools_table.py", ("--build", "{build}", "--steps", 2, "--tools", "dobsim"), "Failures"),
]


def _args(args, build):
    return [str(a).replace("{build}", str(build)) for a in args]


@pytest.mark.parametrize("script, args, line", FAST, ids=[s for s, *_ in FAST])
def test_example_benchmarks_run_on_a_tiny_size(example_built, script, args, line):
    assert line in run(script, *_args(args, example_built))


@pytest.mark.parametrize("script, args, line", FULL, ids=[s for s, *_ in FULL])
def test_paper_benchmarks_run_on_a_tiny_size(built, script, args, line):
    assert line in run(script, *_args(args, built))
