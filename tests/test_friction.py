"""Issue 22: what a user running their own FMUs trips over, one small test each (tests/cfmu FMUs)."""
from pathlib import Path

import numpy as np
import pytest

from dobsim.cli import main
from dobsim.orchestrator import SimulationError, simulate
from dobsim.orchestrator.system import read_ssd

# an FMU run on its own leaves its inputs unconnected, and says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")
SSP = Path(__file__).resolve().parent.parent / "ssp"


def run_cli(*argv):
    return main(list(map(str, argv)))


# --- divergence limit (item 8) ------------------------------------------------------------
def test_no_divergence_limit_by_default(c_fmus):
    # k = -16: x grows as exp(3.8 t), past 1e8 at t ~ 5 s; a valid run, not a fault
    res = simulate(c_fmus["Oscillator"], parameters={"Oscillator.k": -16.0})
    assert res.rows == 1001 and abs(res["Oscillator.x"][-1]) > 1e8
    with pytest.raises(SimulationError, match=r"Oscillator.x = .* exceeds the divergence limit 1e\+08"):
        simulate(c_fmus["Oscillator"], parameters={"Oscillator.k": -16.0}, divergence_limit=1e8)


def test_cli_divergence_limit(c_fmus, tmp_path, capsys):
    assert run_cli("run", c_fmus["Oscillator"], "--param", "Oscillator.k=-16", "--out", tmp_path / "a", "-q") == 0
    assert run_cli("run", c_fmus["Oscillator"], "--param", "Oscillator.k=-16", "--divergence-limit", "1e8",
                   "--out", tmp_path / "b", "-q") == 1
    assert "exceeds the divergence limit 1e+08" in capsys.readouterr().err


@pytest.mark.parametrize("ssd", sorted(SSP.glob("*/*.ssd")), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_paper_systems_keep_their_divergence_limit(ssd):
    system, _ = read_ssd(ssd)
    assert system.experiment.divergence_limit == (1e3 if ssd.parent.name == "qcm" else 1e8)


# --- --param for every type, initial states, one-FMU names, min/max (item 3) ----------------
def test_param_every_type_end_to_end(c_fmus, tmp_path):
    out = tmp_path / "r"
    given = ["Feedthrough.real_in=2.5", "int_in=-7", "bool_in=true", "string_in=hello, world", "enum_in=blue"]
    assert run_cli("run", c_fmus["Feedthrough"], *[a for g in given for a in ("--param", g)], "--out", out, "-q") == 0
    from dobsim.orchestrator.results import read_csv
    res = read_csv(out / "results.csv")
    last = {n: res[n][-1] for n in res.names}
    assert last == {"Feedthrough.real_out": 2.5, "Feedthrough.int_out": -7, "Feedthrough.bool_out": 1,
                    "Feedthrough.enum_out": 3}
    assert list(res.strings["Feedthrough.string_out"])[-1] == "hello, world"
    # Python: the same conversions, and 0/1 for a Boolean, an Enumeration by value
    res = simulate(c_fmus["Feedthrough"], parameters={"bool_in": 1, "enum_in": 2, "int_in": "3"})
    assert res["Feedthrough.bool_out"][-1] == 1 and res["Feedthrough.enum_out"][-1] == 2
    assert res["Feedthrough.int_out"][-1] == 3


@pytest.mark.parametrize("given, why", [
    ("bool_in=yes", "'yes' is not a Boolean (true, false, 1 or 0)"),
    ("enum_in=purple", "'purple' is not an item of its enumeration (red=1, green=2, blue=3)"),
    ("enum_in=7", "'7' is not an item of its enumeration"),
    ("int_in=1.5", "'1.5' is not an integer (Integer)"),
    ("real_in=abc", "'abc' is not a number (Real)"),
])
def test_param_bad_values_are_one_line(c_fmus, tmp_path, capsys, given, why):
    assert run_cli("run", c_fmus["Feedthrough"], "--param", given, "--out", tmp_path, "-q") == 2
    err = capsys.readouterr().err
    assert why in err and f'parameter "Feedthrough.{given.split("=")[0]}"' in err and err.count("\n") == 1


def test_initial_states_and_the_rule_when_refused(c_fmus):
    import fmpy
    # x (output) and v (local) have initial="exact": settable before initialisation, as in FMPy
    res = simulate(c_fmus["Oscillator"], parameters={"x": 2.0, "Oscillator.v": 1.0})
    ref = fmpy.simulate_fmu(str(c_fmus["Oscillator"]), start_values={"x": 2.0, "v": 1.0}, output_interval=0.01)
    assert res["Oscillator.x"][0] == 2.0
    np.testing.assert_allclose(res["Oscillator.x"], ref["x"], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r'parameter "Oscillator.der\(x\)": is not a settable parameter .*'
                                         r'initial="calculated"\): FMI 2.0 sets a variable before initialisation '
                                         r'only when its initial is "exact" or "approx"'):
        simulate(c_fmus["Oscillator"], parameters={"der(x)": 1.0})


def test_fmi3_initial_state_and_independent(c_fmus3):
    res = simulate(c_fmus3["Lag3"], parameters={"y": 0.5}, stop=0.1)
    assert res["Lag3.y"][0] == 0.5
    with pytest.raises(ValueError, match=r'"Lag3.time": .*the independent variable is the time'):
        simulate(c_fmus3["Lag3"], parameters={"time": 1.0})


def test_values_outside_min_max_are_refused(c_fmus, c_fmus3, tmp_path, capsys):
    assert run_cli("run", c_fmus["Oscillator"], "--param", "m=0", "--out", tmp_path, "-q") == 2
    assert 'parameter "Oscillator.m": 0.0 is below its min 1e-09' in capsys.readouterr().err
    with pytest.raises(ValueError, match=r'"Lag3.T": -1.0 is below its min 1e-09'):
        simulate(c_fmus3["Lag3"], parameters={"T": -1})
