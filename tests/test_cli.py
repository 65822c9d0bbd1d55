"""The dobsim command line, run in-process on the bundled example."""
import pytest

from dobsim.cli import main
from dobsim.orchestrator.results import read_csv

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")


def run_cli(*argv):
    return main(list(map(str, argv)))


def test_run_writes_csv_mcap_units_and_plot(example_ssp, tmp_path, capsys):
    out = tmp_path / "r"
    assert run_cli("run", example_ssp, "--stop", "1", "--master", "jacobi", "--param", "noise.seed=3",
                   "--out", out, "--plot", "-q") == 0
    text = capsys.readouterr().out
    assert "msd_pd: jacobi, step 0.001 s" in text and "seeds: noise.seed=3" in text
    res = read_csv(out / "results.csv")
    assert res.rows == 1001 and res.units[res.names.index("plant.x")] == "m"
    assert (out / "results.mcap").stat().st_size > 0 and (out / "results.png").stat().st_size > 0
    assert run_cli("plot", out / "results.csv", "plant.x", "-o", tmp_path / "x.png") in (0, None)
    assert (tmp_path / "x.png").exists()


def test_run_reports_a_fault_and_the_rows_kept(example_ssp, tmp_path, capsys):
    code = run_cli("run", example_ssp, "--param", "plant.c=-30", "--divergence-limit", "1e6",
                   "--out", tmp_path, "-q")
    err = capsys.readouterr().err
    assert code == 1 and "diverged at t=" in err and "rows up to the fault kept" in err


def test_bad_arguments_are_named(example_ssp, capsys):
    with pytest.raises(SystemExit):
        run_cli("run", example_ssp, "--param", "kp")
    assert "expected component.variable=value" in capsys.readouterr().err
    assert run_cli("run", example_ssp, "--param", "kp=3", "-q") == 2  # a prefix is needed with two or more FMUs
    assert "parameter 'kp' does not name a component.variable" in capsys.readouterr().err
    assert run_cli("run", example_ssp, "--step", "0", "-q") == 2
    assert "communication step must be a positive, finite number, got 0" in capsys.readouterr().err
    for bad, why in (("--step=inf", "communication step must be a positive, finite number, got inf"),
                     ("--stop=inf", "stop time inf must be finite"),
                     ("--record-every=0", "record_every must be an integer >= 1, got 0"),
                     ("--divergence-limit=nan", "divergence limit must be a positive number, got nan")):
        assert run_cli("run", example_ssp, bad, "-q") == 2
        assert why in capsys.readouterr().err
    assert run_cli("run", "nothing.ssp", "-q") == 2
    assert "nothing.ssp: no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="no reproduce for 'nopaper'"):
        run_cli("reproduce", "nopaper")
