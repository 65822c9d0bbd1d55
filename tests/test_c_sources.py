"""The C sources of the FMU tooling (fmus/tooling/c): valid C with the header a build writes, in
the wheel, and the entry library's message when it cannot load: plain text in every host.

The entry library of an FMU named Nowhere is compiled alone (no pythonfmu binary beside it) and
instantiated by tests/instantiate_host.c (no Python in it) and through ctypes in this process (a
Python host, as FMPy and dobsim call it)."""
import ctypes
import fnmatch
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CoSimulation, fmi2False

from dobsim.fmus.tooling import loader
from conftest import _compile_host

ROOT = Path(__file__).resolve().parent.parent
VERSION = f"{sys.version_info.major}.{sys.version_info.minor}"
CC = os.environ.get("CC", "cc")
pytestmark = pytest.mark.skipif(shutil.which(CC) is None, reason="no C compiler (cc)")


def _include(tmp_path, fmi_version, model="PdController"):
    """A folder holding the dobsim_fmu_config.h a build of model writes."""
    (tmp_path / loader.CONFIG_HEADER).write_text(loader.config_header(model, fmi_version))
    return tmp_path


@pytest.mark.parametrize("fmi_version", ["2.0", "3.0"])
@pytest.mark.parametrize("source", sorted(p.name for p in loader.C_DIR.glob("*.c")))
def test_every_c_file_is_valid_c_with_the_generated_header(source, fmi_version, tmp_path):
    include = _include(tmp_path, fmi_version)
    proc = subprocess.run([CC, "-fsyntax-only", "-Wall", "-Wextra", "-Werror", f"-I{include}",
                           f"-I{loader.fmi_headers()}", str(loader.C_DIR / source)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_the_c_files_are_package_data():
    """A wheel carries every file of fmus/tooling/c (pyproject's package-data of dobsim.fmus)."""
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert pyproject["tool"]["setuptools"]["package-dir"]["dobsim.fmus"] == "fmus"
    globs = pyproject["tool"]["setuptools"]["package-data"]["dobsim.fmus"]
    files = sorted(p.relative_to(ROOT / "fmus").as_posix() for p in loader.C_DIR.iterdir())
    assert files and [f for f in files if not any(fnmatch.fnmatch(f, g) for g in globs)] == []


def test_config_header_strings_are_the_bytes_given(tmp_path):
    text = 'a"b\\c??=d\té%s'
    program = tmp_path / "show.c"
    program.write_text('#include <stdio.h>\nint main(void) { fputs(' + loader._c_string(text) + ', stdout); }\n')
    subprocess.run([CC, "-Wall", "-Werror", "-o", str(tmp_path / "show"), str(program)], check=True)
    assert subprocess.run([str(tmp_path / "show")], capture_output=True).stdout == text.encode()


@pytest.fixture(scope="module")
def instantiate_host(tmp_path_factory):
    return _compile_host(tmp_path_factory, "instantiate_host.c", f"-I{loader.fmi_headers()}")


@pytest.fixture(scope="module")
def nowhere(tmp_path_factory):
    """{FMI version: the entry library of the FMU Nowhere}, without pythonfmu's binary beside it."""
    libraries = {}
    for fmi_version in ("2.0", "3.0"):
        folder = tmp_path_factory.mktemp(f"nowhere{fmi_version[0]}")
        libraries[fmi_version] = loader.compile_loader("Nowhere", folder / "Nowhere.so", fmi_version)
    return libraries


def _instantiate(host, library, fmi_version, python):
    """What the host's logger got, {"raw": ..., "formatted": ...} or {"message": ...}."""
    proc = subprocess.run(["env", "-i", f"DOBSIM_PYTHON={python}", str(host), fmi_version[0], str(library)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, (proc.returncode, proc.stdout, proc.stderr)  # NULL, and no crash
    return dict(line.split(": ", 1) for line in proc.stdout.splitlines())


def _no_python(python, deploy):
    return (f"Nowhere.fmu: no usable Python {VERSION} with a shared libpython for this FMU ({python}: not found "
            f"(from DOBSIM_PYTHON)). Install Python {VERSION} with the packages of the FMU's "
            f"resources/requirements.txt ({deploy} -f Nowhere.fmu) and put its python{VERSION} on PATH, or set "
            "DOBSIM_PYTHON to that python executable.")


def test_no_python_message_is_plain_text_for_every_fmi2_logger(instantiate_host, nowhere):
    """The FMI 2.0 logger gets the whole message as its format: a host that formats it and one that
    shows it as it is (issue 26: "%s.fmu: no usable Python ... (%") show the same text."""
    got = _instantiate(instantiate_host, nowhere["2.0"], "2.0", "/nowhere/python3")
    assert got["raw"] == got["formatted"] == _no_python("/nowhere/python3", "pythonfmu deploy")


def test_a_percent_in_a_path_is_no_conversion(instantiate_host, nowhere):
    got = _instantiate(instantiate_host, nowhere["2.0"], "2.0", "/100%s/python3")
    assert got["formatted"] == _no_python("/100%s/python3", "pythonfmu deploy")
    assert got["raw"] == _no_python("/100%%s/python3", "pythonfmu deploy")  # doubled in the format


def test_fmi3_no_python_message(instantiate_host, nowhere):
    got = _instantiate(instantiate_host, nowhere["3.0"], "3.0", "/nowhere/python3")
    assert got["message"] == _no_python("/nowhere/python3", "pythonfmu3 deploy")


@pytest.mark.parametrize("fmi_version", ["2.0", "3.0"])
def test_python_found_but_the_binary_not_is_said_so(instantiate_host, nowhere, fmi_version):
    """Not "no usable Python" when Python was found: the loader's own error."""
    got = _instantiate(instantiate_host, nowhere[fmi_version], fmi_version, sys.executable)
    real = nowhere[fmi_version].parent / loader.real_name("Nowhere")
    expected = (f"Nowhere.fmu: cannot load {real.name}: {real}: cannot open shared object file: "
                "No such file or directory")
    assert got == ({"raw": expected, "formatted": expected} if fmi_version == "2.0" else {"message": expected})


def test_in_a_python_host_the_logger_gets_the_cause(nowhere):
    """A ctypes logger (FMPy's, dobsim's: no variable arguments) gets the complete message."""
    got = []

    def logger(env, name, status, category, message):
        got.append(message.decode())
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    lib = ctypes.CDLL(str(nowhere["2.0"]))
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                    ctypes.POINTER(fmi2CallbackFunctions), ctypes.c_int, ctypes.c_int]
    assert lib.fmi2Instantiate(b"instance", fmi2CoSimulation, b"{guid}", b"file:///nowhere",
                               ctypes.byref(callbacks), fmi2False, fmi2False) is None
    real = nowhere["2.0"].parent / loader.real_name("Nowhere")
    assert got == [f"Nowhere.fmu: cannot load {real.name}: {real}: cannot open shared object file: "
                   "No such file or directory"]
