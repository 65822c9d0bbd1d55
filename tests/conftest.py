"""Session fixtures and the two test lanes.

Every FMU and SSP archive is built for real, once per session, and run; nothing is mocked.

* ``built`` (and ``built3``): ``dobsim build`` of every component, FMI 2.0 and 3.0, and every
  system packed (~2 min on 2 cores).
* ``example_built``: the same layout with only the example system (ssp/example/msd_pd.ssd): its
  five FMUs for FMI 2.0 and 3.0 and its two archives (~20 s).

Set DOBSIM_BUILD_DIR to a folder made by `dobsim build --out DIR` to reuse it for both.

Lanes: plain ``python -m pytest`` runs the fast lane (pyproject's addopts ``-m "not slow"``);
``python -m pytest -m slow`` runs the full lane, the rest. A test is slow when it carries the
``slow`` marker itself, or when :func:`pytest_collection_modifyitems` finds it uses a fixture of
``SLOW_FIXTURES`` (directly or through another fixture), or it takes its build from
``build_for(system)`` with a ``system`` parameter other than the example's.
"""
import os
import shutil
import subprocess
from pathlib import Path

import pytest

# the host's own pythonfmu packages before any FMU runs in-process: an FMI 3.0 Python FMU brings
# its own copy of pythonfmu and, imported first, it would stay in sys.modules after its folder is
# gone (dobsim's own modules travel under a private name per FMU, so they never clash)
import pythonfmu  # noqa: F401
import pythonfmu3  # noqa: F401


# what makes a test slow (the full lane): the fixture, and why
SLOW_FIXTURES = {
    "built": "the full build of every FMU and system",
    "built3": "the full build of every FMU and system",
    "study_build": "a paper's study",
    "venvs": "fresh virtual environments",
    "other_prefix": "a copy of the Python prefix with numpy installed by pip",
    "grid_campaign": "a Dask LocalCluster",
    "dask_cluster": "a Dask scheduler and workers",
}
EXAMPLE = "example/msd_pd"  # the system of example_built


@pytest.hookimpl(tryfirst=True)  # before -m selects by marker
def pytest_collection_modifyitems(config, items):
    for item in items:
        names = set(getattr(item, "fixturenames", ()))
        if names & SLOW_FIXTURES.keys():
            item.add_marker(pytest.mark.slow)
        elif "build_for" in names:
            callspec = getattr(item, "callspec", None)
            system = str(callspec.params.get("system", "")) if callspec else ""
            if system.removesuffix(".ssp") != EXAMPLE:
                item.add_marker(pytest.mark.slow)


def _build_dir():
    """DOBSIM_BUILD_DIR as a Path, None when unset (the session exits when it lacks a folder)."""
    if not os.environ.get("DOBSIM_BUILD_DIR"):
        return None
    out = Path(os.environ["DOBSIM_BUILD_DIR"])
    missing = [d for d in ("fmus", "ssp", "fmus3", "ssp3") if not (out / d).is_dir()]
    if missing:
        pytest.exit(f"DOBSIM_BUILD_DIR={out} has no {', '.join(missing)}: make it with dobsim build --out {out}")
    return out


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """Folder made by `dobsim build`: fmus/<Model>.fmu and ssp/<folder>/<system>.ssp (FMI 2.0),
    fmus3/<Model>.fmu and ssp3/<folder>/<system>.ssp (FMI 3.0). Slow: ~2 min."""
    if (out := _build_dir()) is not None:
        return out
    from dobsim.studies._harness import ensure_build  # `dobsim build`, plus the source stamp `dobsim reproduce` reuses
    out = tmp_path_factory.mktemp("build")
    ensure_build(out, progress=lambda msg: None)
    return Path(out)


@pytest.fixture(scope="session")
def example_built(tmp_path_factory):
    """A folder laid out as `built`'s with the example system only: fmus/ and fmus3/ hold the
    FMUs of ssp/example/msd_pd.ssd, ssp/example/msd_pd.ssp and ssp3/example/msd_pd.ssp are packed
    from them (dobsim.fmus.tooling, as `dobsim build` does)."""
    if (out := _build_dir()) is not None:
        return out
    from dobsim.fmus.tooling import SSP_SOURCES, build, pack, pack3
    from dobsim.orchestrator.problems import raise_errors
    from dobsim.orchestrator.system import read_ssd
    ssd = SSP_SOURCES / f"{EXAMPLE}.ssd"
    system, problems = read_ssd(ssd)
    raise_errors(problems)
    out = tmp_path_factory.mktemp("example_build")
    build(out, sorted({c.source.stem for c in system.components.values()}), progress=lambda msg: None)
    pack(ssd, out / "fmus", out / "ssp" / f"{EXAMPLE}.ssp")
    pack3(ssd, out / "fmus3", out / "ssp3" / f"{EXAMPLE}.ssp")
    return out


@pytest.fixture
def build_for(request):
    """build_for(system) -> the build folder that has ``system`` ("folder/name", ".ssp" or not):
    example_built for the example, else built (such a test is slow unless its ``system``
    parameter is the example)."""
    def get(system):
        fixture = "example_built" if str(system).removesuffix(".ssp") == EXAMPLE else "built"
        return request.getfixturevalue(fixture)
    return get


@pytest.fixture(scope="session")
def example_ssp(example_built):
    return example_built / "ssp" / f"{EXAMPLE}.ssp"


def _compile_host(tmp_path_factory, source, *flags):
    cc = shutil.which(os.environ.get("CC", "cc"))
    if cc is None:
        pytest.skip("no C compiler (cc) to build the native host")
    exe = tmp_path_factory.mktemp("native_host") / Path(source).stem
    subprocess.run([cc, "-O1", "-Wall", "-Werror", *flags, "-o", str(exe),
                    str(Path(__file__).parent / source), "-ldl", "-lpthread"],
                   check=True, capture_output=True, text=True)
    return exe


@pytest.fixture(scope="session")
def native_host(tmp_path_factory):
    """tests/native_host.c (a C FMI 2.0 host, no Python in it), compiled once per session."""
    return _compile_host(tmp_path_factory, "native_host.c")


@pytest.fixture(scope="session")
def native_host3(tmp_path_factory):
    """tests/native_host3.c (a C FMI 3.0 host against fmpy's fmi3 headers), compiled once."""
    import fmpy
    return _compile_host(tmp_path_factory, "native_host3.c", f"-I{Path(fmpy.__file__).parent / 'c-code'}")


def _c_models(build, folder):
    """``build(folder)`` of tests/cfmu; the test is skipped where there is no C compiler."""
    import cfmu
    try:
        return build(folder)
    except cfmu.BuildError as e:
        if "no C compiler" in str(e):
            pytest.skip(str(e))
        raise


@pytest.fixture(scope="session")
def c_fmus(tmp_path_factory):
    """{model name: FMU path} of every third-party-style C FMU of tests/cfmu, compiled once."""
    import cfmu
    return _c_models(cfmu.build_all, tmp_path_factory.mktemp("cfmus"))


@pytest.fixture(scope="session")
def stock_fmus(tmp_path_factory):
    """{"FirstOrderPlant": path, "PController": path}: stock pythonfmu FMUs, built once."""
    import stockfmu
    return stockfmu.build(tmp_path_factory.mktemp("stockfmus"))


@pytest.fixture(scope="session")
def built3(built):
    """The same folder as `built` (it has the FMI 3.0 FMUs in fmus3/ and systems in ssp3/)."""
    return built


@pytest.fixture(scope="session")
def c_fmus3(tmp_path_factory):
    """{model name: FMU path} of every third-party-style FMI 3.0 C FMU of tests/cfmu/models3."""
    import cfmu
    return _c_models(cfmu.build_all3, tmp_path_factory.mktemp("cfmus3"))
