"""``dobsim new component NAME``: a small working component of the user's own and its test.

Three kinds: ``controller`` (a discrete PI controller), ``plant`` (a first-order lag, stepped
exactly) and ``source`` (seeded Gaussian noise held every Ts). Each writes ``<snake_name>.py``
(the component, commented) and ``test_<snake_name>.py`` (a pytest file that builds its FMI 2.0
and FMI 3.0 FMUs with ``dobsim build``, runs them with ``fmpy.simulate_fmu`` and checks one
value), so ``dobsim new component MyPi && dobsim build my_pi.py && pytest test_my_pi.py``
passes in an empty folder.
"""
from __future__ import annotations

import keyword
import re
from pathlib import Path

from dobsim.errors import ComponentSourceError

KINDS = ("controller", "plant", "source")

_HEAD = '''"""{name}: {what}

Written by `dobsim new component`. Build its FMI 2.0 and FMI 3.0 FMUs with
`dobsim build {snake}.py` (into build/fmus and build/fmus3); test it with `pytest test_{snake}.py`.
The component base is documented in dobsim's docs/components.md ("Write your own component").
"""
'''

CONTROLLER = _HEAD + '''from dobsim import Component, Input, Output, Parameter


class {name}(Component):
    description = "discrete PI controller u = kp e + ki Ts sum(e), e = r - y, limited to |u| <= u_max"
    # parameters: fixed ones (the default) are set before initialisation and read in setup();
    # tunable ones may change between steps, so read them where they are used
    parameters = (
        Parameter("kp", 2.0, "", "proportional gain", tunable=True),
        Parameter("ki", 1.0, "1/s", "integral gain", tunable=True),
        Parameter("u_max", 10.0, "", "output limit"),
    )
    inputs = (
        Input("r", unit="", description="reference"),
        Input("y", unit="", description="measured output"),
    )
    # depends: the inputs output() reads to write u (direct feedthrough); it becomes the FMU's
    # ModelStructure, which Gauss-Seidel ordering and algebraic-loop detection use
    outputs = (Output("u", unit="", description="control", depends=("r", "y")),)

    def setup(self):
        # when initialisation ends: refuse bad parameters (one message naming them), set the state
        if not self.p["u_max"] > 0:
            raise ValueError(f"u_max = {{float(self.p['u_max'])}}: expected > 0")
        self.integral = 0.0  # state: every attribute set here is saved with the FMU state

    def output(self):
        # from the state and the inputs; must not change the state (hosts may call it again)
        e = float(self.u["r"]) - float(self.u["y"])
        u = float(self.p["kp"]) * e + float(self.p["ki"]) * self.integral
        limit = float(self.p["u_max"])
        self.y["u"][...] = min(max(u, -limit), limit)

    def step(self, t, h):
        # one sample: advance the state from t to t + h with the inputs held
        self.integral += (float(self.u["r"]) - float(self.u["y"])) * h
'''

PLANT = _HEAD + '''import math

from dobsim import Component, Input, Output, Parameter


class {name}(Component):
    description = "first-order lag tau x' + x = K u, stepped exactly with u held over the step"
    output_reads_inputs = False  # output() writes the state only: a new input leaves it valid
    parameters = (
        Parameter("K", 2.0, "", "static gain"),
        Parameter("tau", 0.5, "s", "time constant"),
        Parameter("x0", 0.0, "", "initial state"),
    )
    inputs = (Input("u", unit="", description="input"),)
    # a state output: depends on no input (no direct feedthrough)
    outputs = (Output("x", unit="", description="state"),)

    def setup(self):
        if not self.p["tau"] > 0:
            raise ValueError(f"tau = {{float(self.p['tau'])}} s: expected > 0")
        self.x = float(self.p["x0"])  # state: saved with the FMU state

    def output(self):
        self.y["x"][...] = self.x

    def step(self, t, h):
        # exact solution over [t, t + h] for a constant input
        target = float(self.p["K"]) * float(self.u["u"])
        self.x += (target - self.x) * (1.0 - math.exp(-h / float(self.p["tau"])))
'''

SOURCE = _HEAD + '''import numpy as np

from dobsim import Component, Output, Parameter


class {name}(Component):
    description = "Gaussian noise y ~ N(0, sigma^2), a new value every Ts, numpy.random.default_rng(seed)"
    output_reads_inputs = False  # no inputs
    parameters = (
        Parameter("sigma", 1.0, "", "standard deviation"),
        Parameter("Ts", 0.1, "s", "sample time"),
        Parameter("seed", 1, "", "random seed", integer=True),  # an Integer (FMI 3.0 Int32)
    )
    outputs = (Output("y", unit="", description="noise"),)

    def setup(self):
        if not self.p["Ts"] > 0:
            raise ValueError(f"Ts = {{float(self.p['Ts'])}} s: expected > 0")
        self.rng = np.random.default_rng(int(self.p["seed"]))  # its state is saved with the FMU state
        self.next = self.time  # the start time: the first sample holds from there
        self._draw()

    def _draw(self):
        self.value = float(self.p["sigma"]) * self.rng.standard_normal()
        self.next += float(self.p["Ts"])

    def output(self):
        self.y["y"][...] = self.value

    def step(self, t, h):
        while t + h >= self.next - 1e-9 * float(self.p["Ts"]):  # every sample time reached
            self._draw()
'''

_TEST_HEAD = '''"""Test of {name} ({snake}.py): build its FMUs with `dobsim build`, run them with FMPy.

Written by `dobsim new component`; run it with `pytest test_{snake}.py`.
"""
import subprocess
import sys
from pathlib import Path

import fmpy
import pytest

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module", params=["2", "3"], ids=["fmi2", "fmi3"])
def fmu(request, tmp_path_factory):
    """The FMI 2.0 or FMI 3.0 FMU of {snake}.py, built by `dobsim build` (the same as the command)."""
    out = tmp_path_factory.mktemp("build")
    proc = subprocess.run([sys.executable, "-m", "dobsim", "build", str(HERE / "{snake}.py"),
                           "--fmi", request.param, "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return out / ("fmus" if request.param == "2" else "fmus3") / "{name}.fmu"

'''

CONTROLLER_TEST = _TEST_HEAD + '''
def test_integral_action(fmu):
    # r = 1, y = 0: u = kp e + ki t e = 2 + t, so 3 at t = 1 s
    res = fmpy.simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.1, start_values={{"r": 1.0}})
    assert res["time"][-1] == pytest.approx(1.0)
    assert res["u"][-1] == pytest.approx(3.0)
'''

PLANT_TEST = _TEST_HEAD.replace("import fmpy\n", "import fmpy\nimport numpy as np\n") + '''
def test_step_response(fmu):
    # u = 1 from x = 0: x(t) = K (1 - exp(-t / tau)) = 2 (1 - exp(-2)) at t = 1 s
    res = fmpy.simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.01, start_values={{"u": 1.0}})
    assert res["time"][-1] == pytest.approx(1.0)
    assert res["x"][-1] == pytest.approx(2.0 * (1.0 - np.exp(-2.0)), rel=1e-12)
'''

SOURCE_TEST = _TEST_HEAD.replace("import fmpy\n", "import fmpy\nimport numpy as np\n") + '''
def test_seeded_samples(fmu):
    # seed 7, Ts = 0.1 s: at t = 1 s the output holds the 11th draw of default_rng(7), times sigma
    res = fmpy.simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.1,
                            start_values={{"seed": 7, "sigma": 0.5}})
    draws = 0.5 * np.random.default_rng(7).standard_normal(11)
    assert res["y"][0] == draws[0]
    assert res["y"][-1] == pytest.approx(draws[10], rel=1e-12)
'''

TEMPLATES = {
    "controller": ("a discrete PI controller (a template to edit).", CONTROLLER, CONTROLLER_TEST),
    "plant": ("a first-order plant (a template to edit).", PLANT, PLANT_TEST),
    "source": ("a seeded noise source (a template to edit).", SOURCE, SOURCE_TEST),
}


def names(name):
    """(ClassName, snake_name) of a component name given either way (``MyPi`` or ``my_pi``).

    Parameters
    ----------
    name : str
        The component's name.

    Returns
    -------
    (str, str)

    Raises
    ------
    ComponentSourceError
        Not a Python identifier.
    """
    if not name.isidentifier() or keyword.iskeyword(name) or name.startswith("_"):
        raise ComponentSourceError(f"{name!r}: expected a Python class name such as MyPi (or my_pi)")
    camel = name if name[0].isupper() and "_" not in name else "".join(p[:1].upper() + p[1:] for p in name.split("_"))
    snake = re.sub(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])", "_", camel).lower()
    return camel, snake


def new_component(name, kind="controller", out="."):
    """Write the component template ``<snake_name>.py`` and its test ``test_<snake_name>.py``.

    Parameters
    ----------
    name : str
        The component's class name (``MyPi``; ``my_pi`` gives the same).
    kind : {"controller", "plant", "source"}, optional
        A discrete PI controller, a first-order plant or a seeded noise source.
    out : str or pathlib.Path, optional
        The folder (made as needed).

    Returns
    -------
    list of pathlib.Path
        The two files written.

    Raises
    ------
    ComponentSourceError
        A bad name or kind, or one of the files exists already (nothing is overwritten).
    """
    if kind not in TEMPLATES:
        raise ComponentSourceError(f"--kind {kind}: expected one of {', '.join(KINDS)}")
    camel, snake = names(name)
    what, source, test = TEMPLATES[kind]
    out = Path(out)
    files = {out / f"{snake}.py": source, out / f"test_{snake}.py": test}
    for path in files:
        if path.exists():
            raise ComponentSourceError(f"{path}: exists already; not overwritten (remove it or choose another name)")
    out.mkdir(parents=True, exist_ok=True)
    for path, text in files.items():
        path.write_text(text.format(name=camel, snake=snake, what=what))
    return list(files)
