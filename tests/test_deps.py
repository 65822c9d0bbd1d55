"""Each FMU carries and imports only what it needs; a missing package is an FMI error with a
message, never a crash — seen from outside, in fresh virtual environments.

Three environments are made once per module with ``python -m venv`` (the packages pinned to
the versions the build used, from pip's cache or PyPI): ``bare`` (ecospy only: no numpy),
``numpy`` (numpy, ecospy and FMPy without its optional dependencies: exactly the union of the
example's requirements plus the hosts) and ``scipy`` (numpy and scipy). Each host runs in a
subprocess of one of them: FMPy (a Python host), the C host tests/native_host.c pointed at
the environment's interpreter with DOBSIM_PYTHON, and ecos (ecospy, in-process).
"""
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import zipfile
from importlib import metadata

import pytest
from fmpy import read_model_description

from dobsim.fmus.tooling import native

pytestmark = [pytest.mark.skipif(bool(native.supported()), reason=native.supported() or ""),
              pytest.mark.slow]  # ~1.5 min, most of it making the three environments

EXAMPLE = ("SineSum", "WhiteNoise", "Sum", "MassSpringDamper", "PdController")
NEEDS_SCIPY = ("QcmPlantA", "AdaptiveSmcDo")


def pinned(dist):
    return f"{dist}=={metadata.version(dist)}"


def make_venv(path, *packages, no_deps=()):
    subprocess.run([sys.executable, "-m", "venv", str(path)], check=True, capture_output=True)
    pip = [str(path / "bin" / "python"), "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
    for pkgs, extra in ((packages, []), (no_deps, ["--no-deps"])):
        if pkgs:
            proc = subprocess.run(pip + extra + list(pkgs), capture_output=True, text=True, timeout=900)
            assert proc.returncode == 0, proc.stderr[-2000:]
    return path / "bin" / "python"


@pytest.fixture(scope="module")
def venvs(tmp_path_factory):
    """{'bare' | 'numpy' | 'scipy': python executable of a fresh virtual environment}."""
    root = tmp_path_factory.mktemp("venvs")
    ecos = pinned("ecospy")
    return {
        "bare": make_venv(root / "bare", ecos),
        "numpy": make_venv(root / "numpy", pinned("numpy"), ecos, pinned("lxml"), pinned("attrs"),
                           no_deps=[pinned("fmpy")]),
        "scipy": make_venv(root / "scipy", pinned("numpy"), pinned("scipy")),
    }


@pytest.fixture(scope="module")
def fmu_dirs(built, tmp_path_factory):
    """{model: (unzipped folder, model description)} of every built FMU."""
    root = tmp_path_factory.mktemp("deps_unpacked")
    out = {}
    for fmu in sorted((built / "fmus").glob("*.fmu")):
        with zipfile.ZipFile(fmu) as z:
            z.extractall(root / fmu.stem)
        out[fmu.stem] = (root / fmu.stem, read_model_description(str(fmu)))
    return out


def requirements(d):
    return (d / "resources" / "requirements.txt").read_text().split()


FMPY_HOST = textwrap.dedent("""
    import json, sys
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    for d in sys.argv[1:]:
        md = read_model_description(d + "/modelDescription.xml")
        f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=md.coSimulation.modelIdentifier)
        try:
            f.instantiate(loggingOn=True)
        except Exception as err:
            print("RESULT", json.dumps([md.coSimulation.modelIdentifier, None, str(err)]), flush=True)
            continue
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        vrs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        for k in range(5):
            f.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
        print("RESULT", json.dumps([md.coSimulation.modelIdentifier, f.getReal(vrs), ""]), flush=True)
        f.terminate()
        f.freeInstance()
    print("host exits normally")
""")


def run_fmpy(python, dirs):
    """{model: outputs after 5 steps, or None when instantiation failed}, and the process."""
    proc = subprocess.run([str(python), "-c", FMPY_HOST, *map(str, dirs)], capture_output=True,
                          text=True, timeout=300)
    results = {}
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT "):
            model, values, _ = json.loads(line[7:])
            results[model] = values
    return results, proc


def run_c_host(exe, python, fmus, steps=5):
    args = [str(exe), "1e-3", str(steps)]
    for d, md in fmus:
        vrs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        args += [str(d), md.coSimulation.modelIdentifier, md.guid, str(len(vrs)), *map(str, vrs)]
    return subprocess.run(["env", "-i", f"DOBSIM_PYTHON={python}", *args], capture_output=True,
                          text=True, timeout=300)


def assert_names_missing(log, model, package):
    lines = [ln for ln in log.splitlines() if f"{model}.fmu needs the Python package {package}" in ln]
    assert lines, f"{model}: no log line naming {package}:\n{log[-3000:]}"
    assert "resources/requirements.txt" in lines[0] and re.search(r"pythonfmu3? deploy -f", lines[0]), lines[0]


def test_without_numpy_every_fmu_fails_instantiation_with_a_message_in_the_c_host(venvs, fmu_dirs, native_host):
    fmus = [fmu_dirs[m] for m in EXAMPLE]
    proc = run_c_host(native_host, venvs["bare"], fmus, steps=1)
    assert proc.returncode == 6, (proc.returncode, proc.stderr[-3000:])  # NULL from fmi2Instantiate, not a signal
    for model in EXAMPLE:
        assert_names_missing(proc.stderr, model, pinned("numpy"))
        assert f"native_host: {model}: fmi2Instantiate returned NULL" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_without_scipy_fmus_that_need_it_fail_with_a_message_in_fmpy_and_the_c_host(venvs, fmu_dirs, native_host):
    dirs = [fmu_dirs[m][0] for m in NEEDS_SCIPY + ("PdController",)]
    results, proc = run_fmpy(venvs["numpy"], dirs)
    assert proc.returncode == 0 and "host exits normally" in proc.stdout, proc.stderr[-3000:]
    log = proc.stdout + proc.stderr
    for model in NEEDS_SCIPY:
        assert results[model] is None, model
        assert_names_missing(log, model, pinned("scipy"))
    assert results["PdController"] is not None  # a numpy-only FMU in the same process runs
    proc = run_c_host(native_host, venvs["numpy"], [fmu_dirs[m] for m in NEEDS_SCIPY])
    assert proc.returncode == 6, (proc.returncode, proc.stderr[-3000:])
    for model in NEEDS_SCIPY:
        assert_names_missing(proc.stderr, model, pinned("scipy"))


def test_pure_numpy_fmus_run_with_numpy_only(venvs, fmu_dirs, native_host):
    pure = sorted(m for m, (d, _) in fmu_dirs.items() if requirements(d) == [pinned("numpy")])
    assert set(EXAMPLE) <= set(pure)  # sources, MassSpringDamper, PdController
    results, proc = run_fmpy(venvs["numpy"], [fmu_dirs[m][0] for m in pure])
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(m for m, v in results.items() if v is not None) == pure, proc.stdout[-3000:]
    proc = run_c_host(native_host, venvs["numpy"], [fmu_dirs[m] for m in EXAMPLE])
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert {line.split()[0] for line in proc.stdout.splitlines()} == set(EXAMPLE)


IMPORT_ALL = textwrap.dedent("""
    import importlib, json, sys
    resources, modules, imports = sys.argv[1], json.loads(sys.argv[2]), json.loads(sys.argv[3])
    sys.path.insert(0, resources)
    for m in modules:
        importlib.import_module(m)
    print(json.dumps(sorted(t for t in imports if t in sys.modules)))
""")


def test_requirements_name_exactly_what_the_bundled_modules_import(venvs, fmu_dirs):
    """Every bundled module imports in an environment holding only the FMU's requirements, and
    each requirement is imported by them (none superfluous)."""
    envs = {(pinned("numpy"),): venvs["numpy"], tuple(sorted([pinned("numpy"), pinned("scipy")])): venvs["scipy"]}
    known = metadata.packages_distributions()
    for model, (d, _) in fmu_dirs.items():
        reqs = tuple(sorted(requirements(d)))
        assert reqs in envs, f"{model}: no test environment for {reqs}"
        res = d / "resources"
        modules = sorted(".".join(p.relative_to(res).with_suffix("").parts).removesuffix(".__init__")
                         for p in res.rglob("*.py") if p.relative_to(res).parts[0] not in ("pythonfmu",)
                         and p.stem != model)
        tops = sorted(t for t, dists in known.items() if {r.split("==")[0] for r in reqs} & set(dists))
        proc = subprocess.run([str(envs[reqs]), "-c", IMPORT_ALL, str(res), json.dumps(modules), json.dumps(tops)],
                              capture_output=True, text=True, timeout=120, cwd=d)
        assert proc.returncode == 0, f"{model}: bundled modules do not import with {reqs}:\n{proc.stderr[-2000:]}"
        used = {dist for t in json.loads(proc.stdout) for dist in known[t]}
        assert {r.split("==")[0] for r in reqs} <= used, f"{model}: {reqs} lists a package nothing imports"


ECOS_RUN = textwrap.dedent("""
    import sys
    from ecospy import EcosSimulation
    with EcosSimulation(ssp_path=sys.argv[1], step_size=1e-3) as sim:
        sim.init()
        sim.step(100)
        print("t", sim.get_time(), "plant.x", sim.get_real("plant::x"))
    print("host exits normally")
""")


def test_ecos_runs_the_example_with_exactly_its_requirements_and_survives_without_them(venvs, example_ssp):
    try:
        import ecospy  # noqa: F401
    except OSError as err:  # its library needs libtbb.so.12
        pytest.skip(f"ecospy cannot load its library ({err}); apt-get install libtbb12")
    union = set()
    with zipfile.ZipFile(example_ssp) as z:
        for name in z.namelist():
            if name.endswith(".fmu"):
                with zipfile.ZipFile(z.open(name)) as fmu:
                    union |= set(fmu.read("resources/requirements.txt").decode().split())
    assert union == {pinned("numpy")}
    proc = subprocess.run([str(venvs["numpy"]), "-c", ECOS_RUN, str(example_ssp)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0 and "host exits normally" in proc.stdout, proc.stderr[-3000:]
    t = float(proc.stdout.split()[1])
    assert abs(t - 0.1) < 1e-9
    # ecos ignores a NULL from fmi2Instantiate and goes on calling the instance: before the
    # entry library it died here with SIGSEGV in fmi2SetupExperiment
    proc = subprocess.run([str(venvs["bare"]), "-c", ECOS_RUN, str(example_ssp)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0 and "host exits normally" in proc.stdout, (proc.returncode, proc.stderr[-3000:])


def test_the_requirement_check_names_the_module_not_found(fmu_dirs, tmp_path):
    """The entry script's check runs before any bundled module: here with a requirement made
    unimportable for the interpreter (a shadowing package that raises)."""
    d, _ = fmu_dirs["PdController"]
    shadow = tmp_path / "numpy"
    shadow.mkdir()
    (shadow / "__init__.py").write_text("raise ImportError('shadowed for the test')\n")
    code = f"import sys; sys.path[:0] = [{str(tmp_path)!r}, {str(d / 'resources')!r}]; import PdController"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": ""})
    assert proc.returncode == 1
    assert f"PdController.fmu needs the Python package {pinned('numpy')} (import numpy: shadowed for the test)" \
        in proc.stderr, proc.stderr[-2000:]


def test_any_exception_at_import_is_an_fmi_error_with_its_message(fmu_dirs, native_host, tmp_path):
    """Not only a missing package: whatever the FMU's Python raises while it is imported makes
    fmi2Instantiate return NULL with the exception in the FMI log, in the C host too."""
    d, md = fmu_dirs["PdController"]
    broken = tmp_path / "PdController"
    shutil.copytree(d, broken)
    entry = broken / "resources" / "PdController.py"
    entry.write_text(entry.read_text() + "\nraise RuntimeError('broken on purpose')\n")
    proc = run_c_host(native_host, sys.executable, [(broken, md)], steps=1)
    assert proc.returncode == 6, (proc.returncode, proc.stderr[-3000:])
    assert "RuntimeError('broken on purpose')" in proc.stderr, proc.stderr[-3000:]


def test_without_numpy_every_fmi3_fmu_fails_instantiation_with_a_message_in_the_c_host(venvs, built, native_host3,
                                                                                      tmp_path):
    """The FMI 3.0 builds say the same (pythonfmu3 0.3.4 would crash the host on an exception
    while it imports the entry module: the entry module defers it to the slave's creation)."""
    from test_portable import _unpack, host3_args
    fmus = _unpack(built / "fmus3", tmp_path, "Float64")
    proc = subprocess.run(["env", "-i", f"DOBSIM_PYTHON={venvs['bare']}", *host3_args(native_host3, fmus)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 6, (proc.returncode, proc.stderr[-3000:])  # NULL instance, not a signal
    for model in EXAMPLE:
        assert_names_missing(proc.stderr, model, pinned("numpy"))
        assert f"native_host3: {model}: fmi3InstantiateCoSimulation returned NULL" in proc.stderr
