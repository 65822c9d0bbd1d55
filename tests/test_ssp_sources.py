"""The committed .ssd/.ssv sources are valid SSP 1.0 and what each folder's make.py writes."""
import importlib
import inspect
from pathlib import Path

import pytest

from dobsim.orchestrator.problems import raise_errors
from dobsim.orchestrator.system import read_ssd, read_ssv

SSP = Path(__file__).resolve().parent.parent / "ssp"
FOLDERS = sorted(p.parent.name for p in SSP.glob("*/make.py"))


@pytest.mark.parametrize("folder", FOLDERS)
def test_sources_are_up_to_date(folder, tmp_path, monkeypatch):
    mod = importlib.import_module(f"dobsim.ssp.{folder}.make")
    committed = {p.name: p.read_bytes() for p in (SSP / folder).glob("*.ss[dv]")}
    if inspect.signature(mod.main).parameters:
        mod.main(tmp_path)
    else:
        monkeypatch.setattr(mod, "HERE", tmp_path)
        mod.main()
    written = {p.name: p.read_bytes() for p in tmp_path.glob("*.ss[dv]")}
    assert written.keys() == committed.keys()
    stale = [n for n in written if written[n] != committed[n]]
    assert not stale, f"run python -m ssp.{folder}.make: {stale} are out of date"


@pytest.mark.parametrize("ssd", sorted(SSP.glob("*/*.ssd")), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_ssd_validates_against_the_ssp_schema(ssd):
    system, problems = read_ssd(ssd)
    raise_errors(problems)  # names file and line of a schema violation
    assert system.components and system.experiment.stop and system.experiment.step


@pytest.mark.parametrize("ssv", sorted(SSP.glob("*/*.ssv")), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_ssv_validates_against_the_ssp_schema(ssv):
    assert read_ssv(ssv)
