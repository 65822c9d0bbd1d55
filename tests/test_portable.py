"""An FMU built here runs in a native host on a machine whose Python lives at another prefix.

"Another machine", as the FMU sees it: the building interpreter (the virtual environment and
its base installation) is hidden by bind-mounting empty folders over them in a private mount
namespace (``unshare -m``, needs root), and a copy of the base installation at another prefix
(standard library, libpython, and the packages of the FMUs' requirements.txt installed with
``pip --target``) is the only Python there. The C host tests/native_host.c runs the example's
FMUs in that namespace under ``env -i``: found on PATH, or through DOBSIM_PYTHON, they give
the same outputs bit for bit as on the building machine; with no Python to be found each FMU
says so through the FMI logger and fmi2Instantiate returns NULL; the host exits normally. The
same holds for their FMI 3.0 builds in tests/native_host3.c (fmi3InstantiateCoSimulation).
"""
import shlex
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from importlib import metadata
from pathlib import Path

import pytest
from fmpy import read_model_description

from dobsim.fmus.tooling import native
from test_native_host import n_values

EXAMPLE = ("SineSum", "WhiteNoise", "Sum", "MassSpringDamper", "PdController")
VERSION = f"{sys.version_info.major}.{sys.version_info.minor}"


def _namespaces_work():
    try:
        return subprocess.run(["unshare", "-m", "true"], capture_output=True, timeout=30).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


pytestmark = [pytest.mark.skipif(bool(native.supported()), reason=native.supported() or ""),
              pytest.mark.skipif(not _namespaces_work(), reason="unshare -m not permitted (needs root)")]


@pytest.fixture(scope="module")
def other_prefix(tmp_path_factory):
    """bin/python3.X of a copy of the building Python's base installation, with numpy."""
    src = Path(sys.base_prefix)
    dst = tmp_path_factory.mktemp("elsewhere") / "opt" / f"python{VERSION}"
    (dst / "bin").mkdir(parents=True)
    exe = dst / "bin" / f"python{VERSION}"
    shutil.copy2(src / "bin" / f"python{VERSION}", exe)
    libdir, soname = native.python_library()
    (dst / "lib").mkdir()
    shutil.copy2(Path(libdir) / soname, dst / "lib" / soname)
    stdlib = Path(sysconfig.get_path("stdlib"))
    shutil.copytree(stdlib, dst / "lib" / stdlib.name, symlinks=True,
                    ignore=shutil.ignore_patterns("site-packages", "test", "__pycache__", "idlelib",
                                                  "tkinter", "turtledemo", "ensurepip"))
    # an installation made for its own prefix finds its libpython there
    subprocess.run([native.patchelf_executable(), "--set-rpath", "$ORIGIN/../lib", str(exe)], check=True)
    site = dst / "lib" / stdlib.name / "site-packages"
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                           "--no-deps", "--target", str(site), f"numpy=={metadata.version('numpy')}"],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return exe


def _unpack(fmu_dir, root, real_type):
    out = []
    for model in EXAMPLE:
        fmu = fmu_dir / f"{model}.fmu"
        with zipfile.ZipFile(fmu) as z:
            z.extractall(root / model)
        md = read_model_description(str(fmu))
        vrs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == real_type]
        out.append((root / model, md, vrs))
    return out


@pytest.fixture(scope="module")
def example_fmus(example_built, tmp_path_factory):
    return _unpack(example_built / "fmus", tmp_path_factory.mktemp("portable_fmus"), "Real")


@pytest.fixture(scope="module")
def example_fmus3(example_built, tmp_path_factory):
    """The example's FMI 3.0 FMUs (Float64 outputs; an array is one VR)."""
    return _unpack(example_built / "fmus3", tmp_path_factory.mktemp("portable_fmus3"), "Float64")


def host_args(exe, fmus):
    args = [str(exe), "1e-3", "20"]
    for d, md, vrs in fmus:
        args += [str(d), md.coSimulation.modelIdentifier, md.guid, str(len(vrs)), *map(str, vrs)]
    return args


def host3_args(exe, fmus):
    """tests/native_host3.c's arguments: each FMU also says how many values its VRs hold."""
    args = [str(exe), "1e-3", "20"]
    for d, md, vrs in fmus:
        args += [str(d), md.coSimulation.modelIdentifier, md.guid, str(n_values(md, vrs)), str(len(vrs)),
                 *map(str, vrs)]
    return args


def on_another_machine(args, env, tmp_path):
    """Run args under `env -i ENV` with the building Python hidden (private mount namespace)."""
    empty = tmp_path / "empty"
    empty.mkdir(exist_ok=True)
    hidden = sorted({sys.prefix, sys.base_prefix})
    script = " && ".join([f"mount --bind {shlex.quote(str(empty))} {shlex.quote(p)}" for p in hidden]
                         + [f"test ! -e {shlex.quote(sys.executable)}",
                            "exec env -i " + " ".join(shlex.quote(f"{k}={v}") for k, v in env.items())
                            + " " + " ".join(map(shlex.quote, args))])
    return subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def here(native_host, example_fmus):
    """The native host's output on the building machine."""
    proc = subprocess.run(["env", "-i", *host_args(native_host, example_fmus)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


def test_found_on_path_at_another_prefix(native_host, example_fmus, other_prefix, here, tmp_path):
    proc = on_another_machine(host_args(native_host, example_fmus), {"PATH": other_prefix.parent}, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout == here  # same code, same numpy: the same numbers, bit for bit


def test_found_through_dobsim_python(native_host, example_fmus, other_prefix, here, tmp_path):
    proc = on_another_machine(host_args(native_host, example_fmus), {"DOBSIM_PYTHON": other_prefix}, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout == here


def test_no_python_is_an_fmi_error_with_a_message(native_host, example_fmus, tmp_path):
    proc = on_another_machine(host_args(native_host, example_fmus), {"PATH": "/nonexistent"}, tmp_path)
    assert proc.returncode == 6, (proc.returncode, proc.stderr[-3000:])  # NULL instance, no signal
    for _, md, _ in example_fmus:
        model = md.coSimulation.modelIdentifier
        assert (f"[{model}] logStatusError status=3: {model}.fmu: no usable Python {VERSION} "
                in proc.stderr), proc.stderr[-3000:]
        assert f"native_host: {model}: fmi2Instantiate returned NULL" in proc.stderr
    assert "DOBSIM_PYTHON" in proc.stderr and "resources/requirements.txt" in proc.stderr


@pytest.fixture(scope="module")
def here3(native_host3, example_fmus3):
    """The FMI 3.0 native host's output on the building machine."""
    proc = subprocess.run(["env", "-i", *host3_args(native_host3, example_fmus3)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


def test_fmi3_found_on_path_at_another_prefix(native_host3, example_fmus3, other_prefix, here3, tmp_path):
    proc = on_another_machine(host3_args(native_host3, example_fmus3), {"PATH": other_prefix.parent}, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout == here3


def test_fmi3_found_through_dobsim_python(native_host3, example_fmus3, other_prefix, here3, tmp_path):
    proc = on_another_machine(host3_args(native_host3, example_fmus3), {"DOBSIM_PYTHON": other_prefix},
                              tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout == here3


def test_fmi3_no_python_is_an_fmi_error_with_a_message(native_host3, example_fmus3, tmp_path):
    proc = on_another_machine(host3_args(native_host3, example_fmus3), {"PATH": "/nonexistent"}, tmp_path)
    assert proc.returncode == 6, (proc.returncode, proc.stderr[-3000:])  # NULL instance, no signal
    for _, md, _ in example_fmus3:
        model = md.coSimulation.modelIdentifier
        assert (f"[{model}] logStatusError status=3: {model}.fmu: no usable Python {VERSION} "
                in proc.stderr), proc.stderr[-3000:]
        assert f"native_host3: {model}: fmi3InstantiateCoSimulation returned NULL" in proc.stderr
    assert "DOBSIM_PYTHON" in proc.stderr and "resources/requirements.txt" in proc.stderr
    assert "pythonfmu3 deploy -f" in proc.stderr


def test_a_users_component_runs_where_only_its_requirements_exist(native_host, native_host3, other_prefix,
                                                                 tmp_path):
    """`dobsim build FILE.py` of the PI template (issue 23): its FMI 2.0 and FMI 3.0 FMUs run in the
    C hosts under `env -i` at another prefix whose only third-party package is numpy, exactly what
    the FMUs' requirements.txt lists, and give the rows they give here."""
    from dobsim.fmus.tooling.templates import new_component
    from dobsim.fmus.tooling.user import build_files
    source, _ = new_component("PortablePi", "controller", tmp_path / "src")
    fmus = build_files([source], tmp_path / "out", progress=lambda m: None)
    assert len(fmus) == 2
    for fmu, exe, kind, args_of in ((fmus[0], native_host, "Real", host_args), (fmus[1], native_host3, "Float64",
                                                                               host3_args)):
        with zipfile.ZipFile(fmu) as z:
            req = z.read(next(n for n in z.namelist() if n.endswith("requirements.txt"))).decode().split()
            z.extractall(tmp_path / fmu.parent.name)
        assert [r.split("==")[0] for r in req] == ["numpy"]
        md = read_model_description(str(fmu))
        vrs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == kind]
        args = args_of(exe, [(tmp_path / fmu.parent.name, md, vrs)])
        mine = subprocess.run(["env", "-i", *args], capture_output=True, text=True, timeout=300)
        assert mine.returncode == 0, mine.stderr[-2000:]
        there = on_another_machine(args, {"PATH": other_prefix.parent}, tmp_path)
        assert there.returncode == 0, there.stderr[-3000:]
        assert there.stdout == mine.stdout and len(mine.stdout.splitlines()) >= 20
