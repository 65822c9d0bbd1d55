"""The table "What dobsim hosts, feature by feature" (docs/fmi3-and-ssp2.md), walked row by row: each row's
feature is exercised on a C test FMU (tests/cfmu), and the outcome — hosted (it runs and gives
the values the FMU was given) or refused by name (dobsim check: unsupported-feature, a warning,
exit 0) — must be the one the table states. A row without a scenario here, or a scenario
without its row, fails too.
"""
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cfmu.system import make_ssp
from dobsim import simulate
from dobsim.orchestrator import SSPError
from dobsim.orchestrator.check import check_paths

pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")
TABLE = Path(__file__).resolve().parent.parent / "docs" / "fmi3-and-ssp2.md"


def table():
    """{feature: status} of the table in docs/fmi3-and-ssp2.md."""
    text = TABLE.read_text()
    body = text.split("| feature | FMI | dobsim |", 1)[1].split("\n\n", 1)[0]
    rows = [line.split("|")[1:-1] for line in body.strip().splitlines()[1:]]
    return {feature.strip(): status.strip() for feature, _, status in rows}


def variant(src, dst, edit):
    """A copy of FMU src whose modelDescription.xml is edit(text)."""
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(dst, "w") as zo:
        for item in zi.infolist():
            data = zi.read(item)
            zo.writestr(item, edit(data.decode()).encode() if item.filename == "modelDescription.xml" else data)
    return dst


def ft3(c, name, **kw):
    return simulate(str(c.fmus3["Feedthrough3"]), stop=0.2, step=0.1, keep=True, **kw)[f"Feedthrough3.{name}"]


def ft2(c, name):
    return simulate(str(c.fmus["Feedthrough"]), stop=0.2, step=0.1, keep=True)[f"Feedthrough.{name}"]


def sampler(c, **kw):
    res = simulate(str(c.fmus3["Sampler3"]), stop=1.0, step=0.1, keep=True, **kw)
    return dict(zip(np.round(res.time, 9), res["Sampler3.held"]))


def refused(run, *words):
    with pytest.raises(SSPError) as err:
        run()
    assert all(w in str(err.value) for w in words), str(err.value)
    return "refused"


def _real(c):
    assert ft3(c, "f32_out")[-1] == 0.5 and ft3(c, "f64_out")[-1] == 1.5 and ft2(c, "real_out")[-1] == 0
    return "hosted"


def _integers(c):
    got = [ft3(c, f"{n}_out")[-1] for n in ("i8", "u8", "i16", "u16", "i32", "u32")]
    assert got == [-8, 200, -16000, 60000, -2000000000, 4000000000] and ft2(c, "int_out")[-1] == 0
    return "hosted"


def _int64(c):
    assert ft3(c, "i64_out")[-1] == 9007199254740993 and ft3(c, "u64_out")[-1] == 18000000000000000000
    return "hosted"


def _boolean(c):
    assert ft3(c, "bool_out")[-1] == 1 and ft2(c, "bool_out")[-1] == 0
    return "hosted"


def _string(c):
    assert ft3(c, "str_out")[-1] == "abc" and ft2(c, "string_out")[-1] == ""
    return "hosted"


def _binary(c):
    assert ft3(c, "bin_out")[-1] == bytes.fromhex("00ff10")
    return "hosted"


def _enumeration(c):
    assert ft3(c, "enum_out")[-1] == 2 and ft2(c, "enum_out")[-1] == 1
    return "hosted"


def _arrays(c):
    res = simulate(str(c.fmus3["Gain3"]), stop=0.2, step=0.1, keep=True)
    assert [res[f"Gain3.y[{i}]"][-1] for i in (1, 2, 3)] == [2, -4, 6]
    return "hosted"


def _alias(c):
    fmu = c.fmus3["Feedthrough3"]
    path = make_ssp(c.tmp / "alias.ssp", {"a": fmu, "b": fmu}, [("a.f64_alias", "b.f64_in")], {"a.f64_in": 7.0},
                    version="2.0", stop=0.2, step=0.1)
    res = simulate(path, keep=True)
    assert res["b.f64_out"][-1] == 7.0 and "a.f64_alias" not in res
    return "hosted"


def _state(c):
    lag = str(c.fmus3["Lag3"])
    whole = simulate(lag, stop=1.0, step=0.01, keep=True)
    first = simulate(lag, stop=1.0, step=0.01, save_state_at=0.5, keep=True)
    rest = simulate(lag, stop=1.0, step=0.01, resume_from=first.snapshot, keep=True)
    assert rest["Lag3.y"][-1] == whole["Lag3.y"][-1]
    return "hosted"


def _end(c):
    stair = simulate(str(c.fmus["Stair"]), stop=10, step=0.2, keep=True)
    stop3 = simulate(str(c.fmus3["Stop3"]), stop=2, step=0.1, keep=True)
    assert (stair.time[-1], stair["Stair.counter"][-1]) == (9.0, 10) and stop3.time[-1] == pytest.approx(1.0)
    return "hosted"


def _event_mode(c):
    assert sampler(c, early_return=False)[0.3] == pytest.approx(0.3, abs=1e-12)  # sampled at the step's end
    return "hosted"


def _early_return(c):
    assert sampler(c)[0.3] == 0.25  # returned early at the event at 0.25 s
    return "hosted"


def _intermediate(c):
    assert sampler(c)[1.0] == pytest.approx(1.0)  # instantiated with the callback, early return allowed
    return "hosted"


def _clocks(c):
    res = simulate(str(c.fmus3["Clocked3"]), stop=1.0, step=0.1, keep=True)  # ticks at 0.1, 0.3, ... (shift 0.1)
    assert list(res["Clocked3.count"][[0, 1, 2, 3, -1]]) == [0, 1, 1, 2, 5] and res["Clocked3.batches"][-1] == 1
    return "hosted"


def _other_clocks(c):
    fmu = variant(c.fmus3["Clocked3"], c.tmp / "Tunable.fmu", lambda x: x.replace(
        'intervalVariability="constant"', 'intervalVariability="tunable"'))
    assert [p.rule for p in check_paths([fmu])] == ["unsupported-feature"]
    return refused(lambda: simulate(str(fmu), keep=True), '"tick"', "tunable")


def _structural(c):
    res = simulate(str(c.fmus3["Integrators3"]), parameters={"Integrators3.n": 3}, stop=0.5, step=0.1, keep=True)
    assert [res[f"Integrators3.x[{i}]"][-1] for i in (1, 2, 3)] == [pytest.approx(0.5)] * 3
    return "hosted"


def _me(c):
    for fmu in (c.fmus["BouncingBall"], c.fmus3["BouncingBall3"]):  # ME only: a state event with re-initialisation
        assert check_paths([fmu]) == []
        res = simulate(str(fmu), stop=1.0, step=0.01, keep=True)
        assert res[f"{fmu.stem}.bounces"][-1] == 1 and res.meta["kernel"] == "compiled"
    return "hosted"


def _me_and_cs(c):
    for fmu in (c.fmus["VanDerPol"], c.fmus3["VanDerPol3"]):
        cs = simulate(str(fmu), stop=1.0, keep=True)
        me = simulate(str(fmu), stop=1.0, keep=True, interface="me", rtol=1e-9)
        assert cs.meta["kernel"] == me.meta["kernel"] == "compiled"
        assert 0 < np.max(np.abs(cs[f"{fmu.stem}.x0"] - me[f"{fmu.stem}.x0"])) < 1e-7
    return "hosted"


def _scheduled(c):
    fmu = variant(c.fmus3["Gain3"], c.tmp / "Scheduled.fmu", lambda x: x.replace(
        '<CoSimulation modelIdentifier="Gain3" canHandleVariableCommunicationStepSize="true"',
        '<ScheduledExecution modelIdentifier="Gain3"'))
    return refused(lambda: simulate(str(fmu), keep=True), "Scheduled Execution only")


SCENARIOS = {
    "Real / Float64, Float32": _real, "Integer / Int8 … UInt32": _integers, "Int64, UInt64": _int64,
    "Boolean": _boolean, "String": _string, "Binary": _binary, "Enumeration": _enumeration, "arrays": _arrays,
    "`<Alias>`": _alias, "FMU state get / set / serialize": _state, "FMU-requested end": _end,
    "Event Mode in co-simulation": _event_mode, "early return": _early_return, "intermediate update": _intermediate,
    "clocks": _clocks, "clocks of other kinds": _other_clocks, "structural parameters": _structural, "Model Exchange": _me,
    "Model Exchange and Co-Simulation in one FMU": _me_and_cs,
    "Scheduled Execution": _scheduled,
}


class _Fmus:
    def __init__(self, fmus, fmus3, tmp):
        self.fmus, self.fmus3, self.tmp = fmus, fmus3, tmp


def test_every_row_has_a_scenario_and_every_scenario_a_row():
    assert sorted(table()) == sorted(SCENARIOS)


@pytest.mark.parametrize("feature", sorted(SCENARIOS))
def test_the_readme_says_what_dobsim_does(feature, c_fmus, c_fmus3, tmp_path):
    status = table()[feature]
    expected = "refused" if status.startswith("refused") else "hosted"
    assert SCENARIOS[feature](_Fmus(c_fmus, c_fmus3, tmp_path)) == expected


# The C test FMUs that fail on purpose (a crash, a hang, a second instance refused) are left out.
FAULTY = ("Crash", "Hang", "Once")


def test_check_and_run_agree_on_every_c_test_fmu(c_fmus, c_fmus3, tmp_path, capsys):
    """Issue 24's acceptance: every FMI 2.0 and FMI 3.0 C test FMU passes `dobsim check` (exit 0;
    one smoke run each in one child process) and runs with `dobsim run` on its own (exit 0)."""
    from dobsim.cli import main
    fmus = {n: p for n, p in {**c_fmus, **c_fmus3}.items() if n not in FAULTY}
    assert main(["check", *map(str, fmus.values())]) == 0, capsys.readouterr().out
    for name, fmu in fmus.items():
        assert main(["run", str(fmu), "--out", str(tmp_path / name), "-q"]) == 0, (name, capsys.readouterr().err)
