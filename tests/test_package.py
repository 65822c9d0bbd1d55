"""One import package with rooms: what is installed, what imports what, what starts fast.

The layering rules are read from the source with :mod:`ast` (every import statement, at module
level or inside a function), so a forbidden import fails here wherever it hides.
"""
import ast
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PACKAGE_DIR = PYPROJECT["tool"]["setuptools"]["package-dir"]  # dobsim.<room> -> folder


def _modules():
    """{dotted module name: source path} of every module that installs."""
    found = {}
    for package, folder in PACKAGE_DIR.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("")
            found[".".join((package, *rel.parts)).removesuffix(".__init__")] = path
    return found


MODULES = _modules()


def _imports(path):
    """The dobsim modules the file's import statements name (``from a.b import c``: ``a.b.c`` when
    that is a module, else ``a.b``; the packages on the way are Python's business, not an edge)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names if a.name in MODULES}
        elif isinstance(node, ast.ImportFrom) and node.module in MODULES:
            subs = {f"{node.module}.{a.name}" for a in node.names} & set(MODULES)
            names |= subs if subs else {node.module}
            if len(subs) < len(node.names):
                names.add(node.module)
    return names


def test_every_package_folder_installs():
    """Each folder with an __init__.py under a room is listed in pyproject's packages."""
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    folders = {}
    for package, folder in PACKAGE_DIR.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder)
            folders[".".join((package, *rel.parts))] = init.parent
    assert sorted(set(folders) - listed) == []
    assert sorted(listed - set(folders)) == []


@pytest.mark.parametrize("room, forbidden", [
    ("dobsim.orchestrator", ("dobsim.studies", "dobsim.ssp", "dobsim.fmus", "dobsim.controllers",
                             "dobsim.plants", "dobsim.cli")),
    ("dobsim.controllers", ("dobsim.orchestrator", "dobsim.fmus", "dobsim.studies", "dobsim.ssp", "dobsim.cli")),
    ("dobsim.plants", ("dobsim.orchestrator", "dobsim.fmus", "dobsim.studies", "dobsim.ssp",
                       "dobsim.controllers", "dobsim.cli")),
    ("dobsim.fmus", ("dobsim.studies", "dobsim.cli")),
    ("dobsim.studies", ("dobsim.cli",)),
])
def test_rooms_import_only_what_they_may(room, forbidden):
    """The general tool knows FMUs and SSPs, never a paper; the algorithms know no FMI."""
    bad = [f"{name} imports {target}" for name, path in MODULES.items()
           if name == room or name.startswith(room + ".")
           for target in sorted(_imports(path)) if target.startswith(forbidden)]
    assert bad == []


def test_no_import_cycles():
    """No two modules import each other, directly or around a loop (function-level imports count)."""
    graph = {name: {t for t in _imports(path) if t != name and not name.startswith(t + ".")}
             for name, path in MODULES.items()}
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert cycles == []


def _fresh(code):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd="/", timeout=120)


def test_import_dobsim_and_the_cli_parser_load_no_numpy():
    """``import dobsim`` and ``dobsim --help`` import only the standard library (the start-up
    budget; the times are measured in benchmarks/bench_startup.py)."""
    code = ("import sys, dobsim, dobsim.cli\n"
            "try:\n    dobsim.cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
            "import json; print(json.dumps(sorted(m.split('.')[0] for m in sys.modules)))")
    proc = _fresh(code)
    assert proc.returncode == 0, proc.stderr
    loaded = set(json.loads(proc.stdout.splitlines()[-1]))
    assert not loaded & {"numpy", "lxml", "fmpy", "dask", "pandas", "pyarrow", "matplotlib", "scipy"}


def test_public_api_and_version():
    proc = _fresh("import dobsim; from dobsim import simulate, Result, RunOptions, check, errors; "
                  "print(dobsim.__version__, simulate.__module__, Result.__module__, errors.SSPError.__mro__[1].__name__)")
    assert proc.returncode == 0, proc.stderr
    version, *rest = proc.stdout.split()
    assert version == PYPROJECT["project"].get("version", version) and version.count(".") == 2
    assert rest == ["dobsim.orchestrator.execution", "dobsim.orchestrator.results", "DobsimError"]
    cli = subprocess.run([sys.executable, "-m", "dobsim", "--version"], capture_output=True, text=True, cwd="/")
    assert cli.returncode == 0 and cli.stdout.strip() == f"dobsim {version}"


def test_exceptions_live_in_one_module():
    """Every exception class dobsim defines outside an FMU's own code is in dobsim.errors."""
    defined = []
    for name, path in MODULES.items():
        if name == "dobsim.errors":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and any(
                    isinstance(b, ast.Name) and (b.id.endswith(("Error", "Exception")) or b.id == "Warning")
                    for b in node.bases):
                defined.append(f"{name}.{node.name}")
    # inside FMUs (bundled with them, so not dobsim.errors): the wrapper's step failure and the
    # Liu 2024 controller's assumption check
    assert sorted(defined) == ["dobsim.controllers.liu2024.AssumptionError", "dobsim.fmus._component.StepFailed"]


def test_startup_benchmark_runs():
    """benchmarks/bench_startup.py (the start-up measurement) runs and prints its table."""
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_startup.py"), "--repeat", "1"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    rows = [line for line in proc.stdout.splitlines() if line.startswith("| ") and "[ms]" not in line]
    assert {r.split(" | ")[0].lstrip("| ") for r in rows} >= {"python -c pass", "import dobsim", "dobsim --help"}


def test_model_exchange_benchmark_runs():
    """benchmarks/bench_me.py (dobsim ME against FMPy ME) runs at a tiny size and prints both rows."""
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_me.py"), "--stop", "0.1", "--repeat", "1"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    rows = [line.split(" | ") for line in proc.stdout.splitlines() if line.startswith("| ") and "[s]" not in line]
    assert [r[0].lstrip("| ") for r in rows] == ["CVODE rtol 1e-5", "Euler 1 ms"]  # (the stiff row from 1 s on)
    for r in rows:  # the two engines reach the same x0(0.1)
        assert abs(float(r[-2]) - float(r[-1].rstrip(" |"))) < 1e-4


def test_session_benchmark_runs(example_built, tmp_path):
    """benchmarks/bench_session.py (maps and RSS against simulate() calls) runs, prints its
    table and draws its plot."""
    png, samples = tmp_path / "session.png", tmp_path / "samples.json"
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_session.py"), "--ssp",
                           str(example_built / "ssp" / "example" / "msd_pd.ssp"), "--runs", "3", "--every", "1",
                           "--plot", str(png), "--json", str(samples)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "| runs | maps | RSS [MiB] |" in proc.stdout and "growth per run" in proc.stdout, proc.stdout
    assert [s[0] for s in json.loads(samples.read_text())] == [0, 1, 2, 3]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow  # about 30 s: 1,000 simulate() calls in one process
def test_a_thousand_simulate_calls_keep_maps_and_rss_flat(example_built, tmp_path):
    """Issue 26: a long session (a notebook, an optimiser) calling simulate() in a loop. Each
    FMU is loaded once per process, so after the first runs neither the memory maps nor the RSS
    grow. 1,000 runs of the 5-FMU example (not the issue's 20,000: 30 ms each would take 10 min
    of the slow lane) bound a leak at 2 maps and 4 MiB over the last 800 runs: a map or 5 KiB per
    run would show (before: 75 maps and 53 KiB of RSS per run; pythonfmu alone leaks about
    10 KiB per fmi2Instantiate of its 5 FMUs)."""
    samples = tmp_path / "samples.json"
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_session.py"), "--ssp",
                           str(example_built / "ssp" / "example" / "msd_pd.ssp"), "--runs", "1000", "--every", "50",
                           "--json", str(samples)], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    by_run = {n: (maps, rss) for n, maps, rss in json.loads(samples.read_text())}
    (m0, r0), (m1, r1) = by_run[200], by_run[1000]
    assert m1 - m0 <= 2, f"memory maps grew from {m0} to {m1} over runs 200..1000\n{proc.stdout}"
    assert r1 - r0 <= 4.0, f"RSS grew from {r0:.1f} to {r1:.1f} MiB over runs 200..1000\n{proc.stdout}"


@pytest.mark.slow  # about 3-5 min on a shared 2-core machine: 20,000 simulate() calls (~10-15 ms each)
def test_twenty_thousand_simulate_calls_keep_maps_and_rss_flat(c_fmus, tmp_path):
    """Issue 26's long session at its full count: 20,000 simulate() calls in one process of the
    cheapest real system, one C FMU (tests/cfmu's Lag) for one 1 ms step, where the per-call cost
    is all loading, instantiating and freeing. The FMU is unpacked and its library loaded once per
    process, so over runs 2,000..20,000 the memory maps may grow by at most 2 (a library mapped
    again per run would add 4 or more each time: 70,000 maps, past vm.max_map_count 65530) and
    the RSS by at most 8 MiB (0.45 KiB per run: a leaked fmpy wrapper or result per call would
    show). Per call ~10-15 ms, half of it fmpy building its function table per instance."""
    from cfmu.system import make_ssp
    ssp = make_ssp(tmp_path / "lag.ssp", {"lag": c_fmus["Lag"]}, stop=0.001, step=0.001)
    samples = tmp_path / "samples.json"
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_session.py"), "--ssp", str(ssp),
                           "--runs", "20000", "--stop", "0.001", "--every", "500", "--json", str(samples)],
                          capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr
    by_run = {n: (maps, rss) for n, maps, rss in json.loads(samples.read_text())}
    (m0, r0), (m1, r1) = by_run[2000], by_run[20000]
    assert m1 - m0 <= 2, f"memory maps grew from {m0} to {m1} over runs 2,000..20,000\n{proc.stdout}"
    assert r1 - r0 <= 8.0, f"RSS grew from {r0:.1f} to {r1:.1f} MiB over runs 2,000..20,000\n{proc.stdout}"
