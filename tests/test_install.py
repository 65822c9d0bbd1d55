"""The package a user installs: ``pip install .`` in a fresh virtual environment gives one import
package, the core requirements only, and commands that name a missing extra in one line."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.slow  # ~1 min: a fresh environment with the core requirements


@pytest.fixture(scope="module")
def core_env(tmp_path_factory):
    env = tmp_path_factory.mktemp("core") / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(env)], check=True, capture_output=True)
    proc = subprocess.run([str(env / "bin" / "python"), "-m", "pip", "install", "-q", str(ROOT)],
                          capture_output=True, text=True, timeout=900)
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
