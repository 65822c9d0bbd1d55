"""The package a user installs: a wheel built from the checkout, installed in a fresh virtual
environment, gives one import package, the core requirements only, commands that name a missing
extra in one line, and the whole path of a component of the user's own (new, build, check, its
test) in a folder outside the checkout."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.slow  # ~1 min: a fresh environment with the core requirements


@pytest.fixture(scope="module")
def core_env(tmp_path_factory):
    root = tmp_path_factory.mktemp("core")
    env = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(env)], check=True, capture_output=True)
    pip = [str(env / "bin" / "python"), "-m", "pip"]
    proc = subprocess.run([*pip, "wheel", "-q", "--no-deps", "-w", str(root / "dist"), str(ROOT)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    (wheel,) = (root / "dist").glob("dobsim-*.whl")
    proc = subprocess.run([*pip, "install", "-q", str(wheel)], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return env / "bin"


def run(bin_dir, *args, cwd="/"):
    return subprocess.run([str(bin_dir / args[0]), *map(str, args[1:])], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def test_site_packages_holds_dobsim_only(core_env):
    site = run(core_env, "python", "-c", "import dobsim, sysconfig; print(dobsim.__version__, sysconfig.get_paths()['purelib'])")
    assert site.returncode == 0, site.stderr
    version, purelib = site.stdout.split()
    ours = {"orchestrator", "fmus", "controllers", "plants", "ssp", "studies"}
    assert not ours & {p.name for p in Path(purelib).iterdir()}
    assert run(core_env, "python", "-c", "import orchestrator").returncode == 1
    assert run(core_env, "dobsim", "--version").stdout.strip() == f"dobsim {version}"


def test_core_requirements_only(core_env):
    show = run(core_env, "pip", "show", "dobsim").stdout
    (requires,) = [line for line in show.splitlines() if line.startswith("Requires:")]
    names = {r.strip().lower() for r in requires.removeprefix("Requires:").split(",")}
    assert not names & {"dask", "distributed", "pyarrow", "pandas", "cvxpy", "clarabel", "scipy", "libcosimpy", "ecospy"}
    assert {"fmpy", "numpy", "pythonfmu", "pythonfmu3", "lxml", "mcap"} <= names


def test_check_and_run_work_and_extras_are_named(core_env, example_ssp, tmp_path):
    fmu = tmp_path / "PdController.fmu"
    import zipfile
    with zipfile.ZipFile(example_ssp) as z:
        fmu.write_bytes(z.read("resources/PdController.fmu"))
    check = run(core_env, "dobsim", "check", fmu, example_ssp)
    assert check.returncode == 0, check.stdout + check.stderr
    ran = run(core_env, "dobsim", "run", example_ssp, "--stop", "0.1", "--out", tmp_path / "r", "-q")
    assert ran.returncode == 0, ran.stderr
    for args, extra in ((["sweep", example_ssp, "--seeds", "1-2"], "sweep"), (["reproduce", "oadp"], "papers"),
                        (["build", "--out", tmp_path / "b"], "papers")):
        proc = run(core_env, "dobsim", *args)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and f"pip install 'dobsim[{extra}]'" in lines[0], proc.stderr


def test_own_components_from_the_wheel(core_env, tmp_path):
    """In a folder outside the checkout, with only the core install: every template kind is
    written, built into FMI 2.0 and FMI 3.0 FMUs that pass dobsim check --strict and carry numpy
    only, and its generated test (dobsim build, fmpy.simulate_fmu, one value) passes."""
    from importlib import metadata
    pytest_pin = f"pytest=={metadata.version('pytest')}"
    proc = run(core_env, "python", "-m", "pip", "install", "-q", pytest_pin)
    assert proc.returncode == 0, proc.stderr[-2000:]
    tests = []
    for kind, name in (("controller", "MyPi"), ("plant", "MyLag"), ("source", "MyNoise")):
        made = run(core_env, "dobsim", "new", "component", name, "--kind", kind, cwd=tmp_path)
        assert made.returncode == 0, made.stderr
        snake = {"MyPi": "my_pi", "MyLag": "my_lag", "MyNoise": "my_noise"}[name]
        built = run(core_env, "dobsim", "build", f"{snake}.py", cwd=tmp_path)
        assert built.returncode == 0, built.stderr
        fmus = [tmp_path / "build" / folder / f"{name}.fmu" for folder in ("fmus", "fmus3")]
        checked = run(core_env, "dobsim", "check", "--strict", *fmus, cwd=tmp_path)
        assert checked.returncode == 0, checked.stdout + checked.stderr
        for fmu in fmus:
            import zipfile
            with zipfile.ZipFile(fmu) as z:
                assert [r.split("==")[0] for r in z.read("resources/requirements.txt").decode().split()] == ["numpy"]
        tests.append(f"test_{snake}.py")
    ran = run(core_env, "python", "-m", "pytest", "-q", "-p", "no:cacheprovider", *tests, cwd=tmp_path)
    assert ran.returncode == 0 and "6 passed" in ran.stdout, ran.stdout[-3000:] + ran.stderr[-2000:]
