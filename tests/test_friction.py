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
