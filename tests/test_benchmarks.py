"""Every script in benchmarks/ runs on a tiny size and prints its table (issue 27: benchmarks
that cannot rot). The measurements themselves are not checked here: speed targets live in the
scripts, measured side by side in one run, never in timed tests. The scripts that need only the
example system run in the fast lane; those that need the paper systems take the `built`
fixture (the full lane).
"""
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks"


def run(script, *args, timeout=300):
    proc = subprocess.run([sys.executable, str(BENCH / script), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=BENCH)
    assert proc.returncode == 0, f"{script} failed:\n{proc.stdout[-1500:]}\n{proc.stderr[-3000:]}"
    return proc.stdout


def test_every_benchmark_script_has_a_smoke_run():
    scripts = {p.name for p in BENCH.glob("*.py")} - {"timing.py", "StockMassSpringDamper.py", "tables.py"}
    # test_package.py runs bench_startup, bench_session and bench_me on a tiny size
    covered = {s for s, *_ in FAST} | {s for s, *_ in FULL} | {"bench_startup.py", "bench_session.py", "bench_me.py"}
    assert scripts == covered


FAST = [  # (script, arguments, a line the table must have); {build}: a `dobsim build --out` folder
    ("bench_example.py", ("--build", "{build}", "--stop", 0.02, "--repeat", 1), "dobsim gauss-seidel"),
    ("bench_fmi3.py", ("--build", "{build}", "--repeat", 1, "--steps", 20, "--paper-steps", 10,
                       "--systems", "example/msd_pd"), "example/msd_pd"),
    ("bench_memory.py", ("--build", "{build}", "--system", "example/msd_pd", "--stops", 0.02, 0.04),
     "peak RSS ratio"),
    ("bench_short.py", ("--build", "{build}", "--repeat", 1), "fmpy simulate"),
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


def test_the_example_direct_loop_does_the_systems_work(example_built, monkeypatch):
    """bench_example.direct, the (b) row's loop without FMI, calls the five components'
    algorithms as the FMUs do: the plant's trajectory is the FMU run's, bit for bit (one
    machine, one run)."""
    monkeypatch.syspath_prepend(str(BENCH))
    from bench_example import direct
    from dobsim import simulate
    with pytest.warns(UserWarning, match="not connected"):  # the sensor's third summand
        r = simulate(example_built / "ssp" / "example" / "msd_pd.ssp", stop=0.3)
    assert direct(0.3, 1e-3) == r["plant.x"][-1]


def test_the_liu2024_direct_loop_does_the_systems_work(built, monkeypatch):
    """bench_liu2024.direct_s2, the (d) row's liu2024/s2 loop without FMI, calls the ten
    components' algorithms as the FMUs do: the plant's state is the FMU run's, bit for bit."""
    monkeypatch.syspath_prepend(str(BENCH))
    from bench_liu2024 import direct_s2
    from dobsim import simulate
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the sums' unconnected summands
        r = simulate(built / "ssp" / "liu2024" / "s2.ssp", stop=0.05)
    assert np.array_equal(direct_s2(0.05, 1e-4), r.vector("plant.x")[-1])


def test_tables_rewrites_the_marked_sections_with_the_scripts_output(example_built, tmp_path):
    doc = tmp_path / "performance.md"
    doc.write_text("# Performance\n\ntext kept\n\n<!-- bench:short -->\nold numbers\n<!-- /bench:short -->\n\n"
                   "between\n\n<!-- bench:memory -->\nold\n<!-- /bench:memory -->\nend kept\n")
    out = run("tables.py", "--build", example_built, "--tiny", "--only", "short", "--write", "--doc", doc)
    text = doc.read_text()
    assert "old numbers" not in text and "wrote 1 table(s)" in out
    assert text.startswith("# Performance\n\ntext kept\n") and "\nbetween\n" in text and text.endswith("end kept\n")
    short = text.split("<!-- bench:short -->")[1].split("<!-- /bench:short -->")[0]
    assert "`python benchmarks/bench_short.py --build build" in short and " cores, " in short  # command, machine
    assert re.search(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", short) and re.search(r"dobsim run +\d+\.\d{3}", short)
    assert "<!-- bench:memory -->\nold\n<!-- /bench:memory -->" in text  # not asked for: left as it was


def test_tables_names_a_missing_section_before_running_anything(tmp_path):
    doc = tmp_path / "performance.md"
    doc.write_text("<!-- bench:short -->\n<!-- /bench:short -->\n")
    proc = subprocess.run([sys.executable, str(BENCH / "tables.py"), "--only", "short", "memory", "--write",
                           "--doc", str(doc)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.strip() == (f"error: {doc}: no section <!-- bench:memory --> ... <!-- /bench:memory --> "
                                   "for table 'memory'")


def test_the_performance_page_has_a_section_for_every_table():
    sys.path.insert(0, str(BENCH))
    try:
        import tables
    finally:
        sys.path.remove(str(BENCH))
    text = tables.DOC.read_text()
    for name in tables.TABLES:
        begin, end = tables.markers(name)
        assert text.count(begin) == 1 and text.count(end) == 1 and text.index(begin) < text.index(end), name
