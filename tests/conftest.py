"""Session fixtures: every FMU and SSP archive is built once per test session, for real.

Set DOBSIM_BUILD_DIR to a folder made by `dobsim build --out DIR` to reuse it instead.
"""
import os
import shutil
import subprocess
import warnings
from pathlib import Path

import pytest

# the host's own pythonfmu packages before any FMU runs in-process: an FMI 3.0 Python FMU brings
# its own copy of pythonfmu and, imported first, it would stay in sys.modules after its folder is
# gone (dobsim's own modules travel under a private name per FMU, so they never clash)
import pythonfmu  # noqa: F401
import pythonfmu3  # noqa: F401


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """Folder made by `dobsim build`: fmus/<Model>.fmu and ssp/<folder>/<system>.ssp (FMI 2.0),
    fmus3/<Model>.fmu and ssp3/<folder>/<system>.ssp (FMI 3.0)."""
    if os.environ.get("DOBSIM_BUILD_DIR"):
        out = Path(os.environ["DOBSIM_BUILD_DIR"])
        missing = [d for d in ("fmus", "ssp", "fmus3", "ssp3") if not (out / d).is_dir()]
        if missing:
            pytest.exit(f"DOBSIM_BUILD_DIR={out} has no {', '.join(missing)}: make it with dobsim build --out {out}")
        return out
    from dobsim.studies._harness import ensure_build  # `dobsim build`, plus the source stamp `dobsim reproduce` reuses
    out = tmp_path_factory.mktemp("build")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ensure_build(out, progress=lambda msg: None)
    return Path(out)


@pytest.fixture(scope="session")
def example_ssp(built):
    return built / "ssp" / "example" / "msd_pd.ssp"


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
