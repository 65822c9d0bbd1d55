"""A user's own component, in a file of its own outside dobsim: ``dobsim build FILE.py`` makes
FMI 2.0 and FMI 3.0 FMUs of it that carry exactly what it imports, report its errors at its
own file and line, and run with dobsim's own components under both masters. (The whole path
from a wheel in a fresh environment is tests/test_install.py.)"""
import re
import shutil
import zipfile
from importlib import metadata

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description

from dobsim.cli import main
from dobsim.fmus.tooling.templates import new_component
from dobsim.fmus.tooling.user import build_files
from dobsim.orchestrator import SimulationError, simulate
from dobsim.orchestrator import sspwriter as ssp

NUMPY_ONLY = '''"""A gain on a vector: numpy only."""
from __future__ import annotations

import numpy as np

from dobsim import Component, Input, Output, Parameter


class SdkVectorGain(Component):
    description = "y = k u on a 3-vector"
    experiment = dict(stop=2.0, step=0.05)
    parameters = (Parameter("k", [1.0, 2.0, 3.0], "", "gains"),)
    inputs = (Input("u", shape=(3,), unit="m", description="input"),)
    outputs = (Output("y", shape=(3,), unit="m", description="k u", depends=("u",)),)

    def output(self):
        self.y["y"][...] = np.multiply(self.p["k"], self.u["u"])

    def step(self, t, h):
        pass
'''

WITH_SCIPY = '''"""A discretised first-order lag: scipy.signal."""
import numpy as np
from scipy.signal import cont2discrete

from dobsim.fmus._component import Component, Input, Output, Parameter


class SdkScipyLag(Component):
    description = "x' = -x + u, discretised by scipy.signal.cont2discrete"
    inputs = (Input("u", description="input"),)
    outputs = (Output("x", description="state"),)

    def setup(self):
        self.x, self.h = 0.0, None

    def output(self):
        self.y["x"][...] = self.x

    def step(self, t, h):
        if h != self.h:
            a, b = cont2discrete((np.array([[-1.0]]), np.array([[1.0]]), np.eye(1), np.zeros((1, 1))), h)[:2]
            self.a, self.b, self.h = float(a[0, 0]), float(b[0, 0]), h
        self.x = self.a * self.x + self.b * float(self.u["u"])


class SdkScipyLagTwice(SdkScipyLag):  # deeper: its FMU is not built (--name), nor taken for the other
    description = "twice the lag's state"

    def output(self):
        self.y["x"][...] = 2 * self.x
'''

FAULTY = '''"""Fails on purpose: a ZeroDivisionError in step, a TypeError in a helper."""
from __future__ import annotations

from dobsim import Component, Output, Parameter


class SdkFaulty(Component):
    description = "fails at t >= 0.3 s"
    output_reads_inputs = False
    parameters = (Parameter("mode", 1, "", "1: ZeroDivisionError, 2: TypeError", integer=True),)
    outputs = (Output("y", description="time"),)

    def output(self):
        self.y["y"][...] = self.time

    def step(self, t, h):
        if t >= 0.3 - 1e-9:
            if self.p["mode"] == 1:
                self.ratio = 1.0 / 0.0
            self.helper(None)

    def helper(self, value):
        return value + 1
'''


def _write(folder, name, text):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_text(text)
    return folder / name


def _line(text, snippet):
    return next(i for i, line in enumerate(text.splitlines(), 1) if snippet in line)


def _members(fmu):
    with zipfile.ZipFile(fmu) as z:
        return z.namelist(), z.read("resources/requirements.txt").decode().split()


@pytest.mark.parametrize("args, message", [
    (["missing.py"], r"missing\.py: no such file"),
    (["empty.py"], r"empty\.py: defines no Component subclass"),
    (["broken.py"], r"broken\.py:3: syntax error"),
    (["gain.py", "--name", "Nope"], r"--name Nope: no such Component class in gain\.py; found: SdkVectorGain"),
    (["gain.py", "PdController"], r"PdController: give component files \(\.py\) or bundled component names"),
    (["raises.py"], r"raises\.py:2: importing it raised RuntimeError: no"),
])
def test_bad_component_files_get_one_error_line(tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    _write(tmp_path, "empty.py", "import math\n")
    _write(tmp_path, "broken.py", "from dobsim import Component\n\nclass X(Component:\n")
    _write(tmp_path, "gain.py", NUMPY_ONLY)
    _write(tmp_path, "raises.py", "import math\nraise RuntimeError('no')\n")
    assert main(["build", *args, "--out", "out"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and re.search(message, err[0]), err
    assert not (tmp_path / "out").exists()


def test_requirements_are_exactly_what_the_file_imports(tmp_path, monkeypatch):
    """numpy only -> numpy; scipy.signal -> scipy and numpy (the base imports numpy); the FMU
    carries the base and no other dobsim module; a vector port is one FMI 3.0 array; --name
    builds one class of a file that has a deeper one."""
    monkeypatch.chdir(tmp_path)  # any folder: the files are not in dobsim
    built = build_files([_write(tmp_path / "src", "gain.py", NUMPY_ONLY)], "out", progress=lambda msg: None)
    built += build_files([_write(tmp_path / "src", "lag.py", WITH_SCIPY)], "out", fmi=("2",), name="SdkScipyLag",
                         progress=lambda msg: None)
    assert [p.relative_to("out").as_posix() for p in built] == [
        "fmus/SdkVectorGain.fmu", "fmus3/SdkVectorGain.fmu", "fmus/SdkScipyLag.fmu"]
    pin = {d: f"{d}=={metadata.version(d)}" for d in ("numpy", "scipy")}
    for fmu, want in zip(built, ([pin["numpy"]],) * 2 + ([pin["numpy"], pin["scipy"]],)):
        names, requirements = _members(fmu)
        assert requirements == want, fmu
        bundled = {n.split("/", 2)[2] for n in names
                   if re.match(r"resources/_dobsim_\w+_[0-9a-f]{8}/", n) and "__pycache__" not in n}
        extra = {"fmus/_fmi3.py"} if "fmus3" in str(fmu) else set()
        assert bundled == {"__init__.py", "fmus/__init__.py", "fmus/_component.py"} | extra, fmu
    for fmu in built[:2]:
        md = read_model_description(str(fmu))
        assert (md.defaultExperiment.stopTime, md.defaultExperiment.stepSize) == ("2.0", "0.05")
    (u,) = [v for v in md.modelVariables if v.name == "u"]  # FMI 3.0: one array
    assert [d.start for d in u.dimensions] == [3] and u.unit == "m"
    res = fmpy.simulate_fmu(str(built[0]), stop_time=0.1, output_interval=0.1,
                            start_values={"u[1]": 1.0, "u[2]": 1.0, "u[3]": 2.0})
    assert [res[f"y[{i}]"][-1] for i in (1, 2, 3)] == [1.0, 2.0, 6.0]
    res = fmpy.simulate_fmu(str(built[2]), stop_time=1.0, output_interval=0.1, start_values={"u": 1.0})
    assert res["x"][-1] == pytest.approx(1 - np.exp(-1.0), rel=1e-12)


@pytest.fixture(scope="module")
def faulty(tmp_path_factory):
    folder = tmp_path_factory.mktemp("faulty")
    source = _write(folder, "sdk_faulty.py", FAULTY)
    fmus = build_files([source], folder / "out", progress=lambda msg: None)
    return FAULTY, dict(zip(("2", "3"), fmus))


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_an_exception_in_user_code_names_its_file_and_line_in_the_fmu_log(faulty, fmi):
    text, fmus = faulty
    messages = []
    try:
        fmpy.simulate_fmu(str(fmus[fmi]), stop_time=1.0, output_interval=0.1,
                          debug_logging=True, logger=lambda *args: messages.append((args[-3], args[-1].decode())))
    except Exception:  # fmpy raises on fmi3Discard
        pass
    errors = [m for status, m in messages if status == 3]
    line = _line(text, "1.0 / 0.0")
    assert errors, messages
    first, *frames = errors[0].splitlines()
    assert first == f"SdkFaulty at t=0.3: ZeroDivisionError: float division by zero (sdk_faulty.py:{line} in step)"
    assert frames[-2:] == [f'  File "sdk_faulty.py", line {line}, in step', "    self.ratio = 1.0 / 0.0"], errors[0]


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_dobsim_run_names_the_users_file_and_line(faulty, fmi, tmp_path, capsys):
    text, fmus = faulty
    for mode, status, want in ((1, "Discard", f"ZeroDivisionError: float division by zero (sdk_faulty.py:{_line(text, '1.0 / 0.0')} in step)"),
                               (2, "Fatal", f"TypeError: unsupported operand type(s) for +: 'NoneType' and 'int' "
                                            f"(sdk_faulty.py:{_line(text, 'return value + 1')} in helper)")):
        code = main(["run", str(fmus[fmi]), "--stop", "1", "--step", "0.1", "--out", str(tmp_path / str(mode)),
                     "-q", "--param", f"SdkFaulty.mode={mode}"])
        err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error: ")]
        assert code == 1 and len(err) == 1, err
        assert f"fmi{fmi}DoStep(t=0.3, h=0.1) returned fmi{fmi}{status}: SdkFaulty at t=0.3: {want}" in err[0], err


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_user_component_runs_with_dobsims_components_under_both_masters(example_built, tmp_path, fmi):
    """The PI template closes the loop around dobsim's MassSpringDamper, in an SSD written with
    sspwriter, under Jacobi and Gauss-Seidel."""
    (source, _), folder = new_component("SdkLoopPi", "controller", tmp_path / "src"), "fmus" if fmi == "2" else "fmus3"
    (fmu,) = build_files([source], tmp_path / "out", fmi=(fmi,), progress=lambda msg: None)
    resources = tmp_path / "sys" / "resources"
    resources.mkdir(parents=True)
    shutil.copy(fmu, resources)
    shutil.copy(example_built / folder / "MassSpringDamper.fmu", resources)
    real = dict(type="Real" if fmi == "2" else "Float64")
    system = ssp.SystemStructure("loop", components=[
        ssp.Component("ctrl", "resources/SdkLoopPi.fmu", [ssp.Connector("y", "input", **real),
                                                          ssp.Connector("u", "output", **real)]),
        ssp.Component("plant", "resources/MassSpringDamper.fmu", [
            ssp.Connector("F", "input", unit="N", **real), ssp.Connector("x", "output", unit="m", **real)],
            parameters=ssp.ParameterSet("plant", [ssp.Parameter("x0", 1.0, **real)])),
    ], connections=[ssp.Connection("plant", "x", "ctrl", "y"), ssp.Connection("ctrl", "u", "plant", "F")],
        units=[ssp.Unit("N", dict(kg=1, m=1, s=-2)), ssp.Unit("m", dict(m=1))],
        experiment=ssp.Experiment(start=0.0, stop=20.0))
    ssd = ssp.write(system, tmp_path / "sys" / "loop.ssd", version="1.0" if fmi == "2" else "2.0")
    runs = {}
    for master in ("jacobi", "gauss-seidel"):
        with pytest.warns(UserWarning, match="ctrl.r is not connected"):
            res = simulate(ssd, master=master, step=0.01, out_dir=tmp_path / master)
        assert res.rows == 2001
        runs[master] = res
        u, x = np.asarray(res["ctrl.u"]), np.asarray(res["plant.x"])
        assert u[0] == -2.0 * x[0] and x[0] == 1.0   # u = kp (r - y) with r = 0, y = x0
        assert abs(x[-1]) < 0.3 and np.all(np.isfinite(u))  # the PI loop regulates x to r = 0
    diff = np.max(np.abs(np.asarray(runs["jacobi"]["plant.x"]) - np.asarray(runs["gauss-seidel"]["plant.x"])))
    assert 0 < diff < 0.05  # the masters differ by the controller's one-step delay


def test_new_component_writes_two_files_and_never_overwrites(tmp_path, capsys):
    assert main(["new", "component", "my_gain_pi", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my_gain_pi.py", "test_my_gain_pi.py"]
    assert "class MyGainPi(Component):" in (tmp_path / "my_gain_pi.py").read_text()
    before = (tmp_path / "my_gain_pi.py").read_text()
    capsys.readouterr()
    assert main(["new", "component", "MyGainPi", "--kind", "plant", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.match(r"error: .*my_gain_pi\.py: exists already; not overwritten", err[0]), err
    assert (tmp_path / "my_gain_pi.py").read_text() == before
    assert main(["new", "component", "1st"]) == 2


NAN_OUTPUT = '''from dobsim import Component, Output


class SdkNanOut(Component):
    description = "writes nan"
    output_reads_inputs = False
    outputs = (Output("y", description="nan"),)

    def output(self):
        self.y["y"][...] = float("nan")

    def step(self, t, h):
        pass
'''


def test_build_check_runs_the_strict_check_on_what_it_built(tmp_path, capsys):
    good = new_component("SdkCheckedPlant", "plant", tmp_path)[0]
    assert main(["build", str(good), "--fmi", "2", "--out", str(tmp_path / "out"), "--check"]) == 0
    assert "dobsim check --strict: 1 FMUs, no problems" in capsys.readouterr().out
    bad = _write(tmp_path, "sdk_nan_out.py", NAN_OUTPUT)
    assert main(["build", str(bad), "--fmi", "3", "--out", str(tmp_path / "out"), "--check"]) == 1
    out = capsys.readouterr().out
    assert "SdkNanOut.fmu" in out and "dynamic-finite" in out, out
