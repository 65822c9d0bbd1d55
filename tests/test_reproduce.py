"""`dobsim reproduce`: every paper's --quick subset through the real FMUs, the report files, the exit
status, and the harness's records and rebuild rule."""
import json

import pytest

from dobsim.cli import main
from dobsim.studies import _harness
from dobsim.studies._harness import Report, Tol, ensure_build, select, source_hash


@pytest.fixture(scope="module")
def study_build(built, tmp_path_factory):
    """A build folder of the current sources with its source stamp: the session's build when it
    has one (it is made by ensure_build), else one built here."""
    stamp = built / _harness.STAMP
    if stamp.is_file() and stamp.read_text().strip() == source_hash():
        return built
    return ensure_build(tmp_path_factory.mktemp("study_build"), progress=lambda m: None)


def reproduce(*argv):
    return main(["reproduce", *map(str, argv)])


@pytest.mark.parametrize("paper", _harness.PAPERS)
def test_quick_exits_0_and_writes_the_report(paper, study_build, tmp_path):
    out = tmp_path / paper
    assert reproduce(paper, "--quick", "--workers", 2, "--build", study_build, "--out", out) == 0
    doc = json.loads((out / "report.json").read_text())
    assert doc["paper"] == paper and doc["quick"] is True
    assert doc["summary"]["fail"] == 0 and doc["summary"]["checks"] == len(doc["checks"]) > 0
    assert {c["verdict"] for c in doc["checks"]} <= {"pass", "not-reproduced"}
    assert all(c["source"] in ("spec", "paper") for c in doc["checks"])
    assert all(c["reason"] for c in doc["checks"] if c["verdict"] == "not-reproduced")
    md = (out / "report.md").read_text()
    assert f"{doc['summary']['checks']} checks" in md
    figures = [f["file"] for s in doc["sections"] for f in s["figures"]]
    assert figures and all((out / f).is_file() and f"]({f})" in md for f in figures)
    # issue 26: the measured spread of the checked quantities travels with every report
    assert doc["sensitivity"] and all(x["ensembles"] and x["where"] for x in doc["sensitivity"])
    assert "quantity (sensitivity)" in md


def test_a_tightened_tolerance_fails_the_run(study_build, tmp_path, monkeypatch):
    from dobsim.studies.liu2024 import reproduce as liu
    monkeypatch.setitem(liu.TOL, "S1", Tol("rel", 1e-9))
    assert reproduce("liu2024", "--quick", "--only", "S1", "--build", study_build, "--out", tmp_path) == 1
    doc = json.loads((tmp_path / "report.json").read_text())
    fails = [c for c in doc["checks"] if c["verdict"] == "fail"]
    assert len(fails) == 1 and fails[0]["scenario"] == "S1 c0=0 mu=0.005" and fails[0]["tolerance"] == "±1e-07 %"
    assert "**FAIL**" in (tmp_path / "report.md").read_text()


def test_the_build_is_reused_until_a_source_changes(study_build, tmp_path, monkeypatch):
    told = []
    assert ensure_build(study_build, progress=told.append) == study_build and not told
    assert (study_build / "sources.sha256").read_text().strip() == source_hash()
    monkeypatch.setattr(_harness, "source_hash", lambda root=None: "0" * 64)
    monkeypatch.setattr("dobsim.fmus.tooling.build", lambda out, progress=None: told.append(f"built {out}"))
    ensure_build(tmp_path, progress=told.append)
    assert told[-1] == f"built {tmp_path}" and (tmp_path / "sources.sha256").read_text().strip() == "0" * 64


def test_list_and_bad_usage_are_one_line(capsys):
    assert reproduce("--list") == 0
    out = capsys.readouterr().out
    assert all(f"{p}: " in out for p in _harness.PAPERS) and "S2/seed1*" in out
    with pytest.raises(SystemExit, match="no reproduce for 'nopaper'"):
        reproduce("nopaper")
    with pytest.raises(SystemExit, match="--only 'S9' matches no scenario"):
        select(_harness.study("liu2024").cases(False), "S9")
    case = _harness.study("liu2024").cases(True)[0]
    with pytest.raises(SystemExit, match="scheduler tcp://127.0.0.1:1: "):
        _harness.run_cases([(case, "s0.ssp")], scheduler="tcp://127.0.0.1:1")


def test_verdicts():
    rep = Report("p", "P")
    assert rep.check("s", "q", 1.05, 1.0, Tol("rel", 0.1)) and not rep.check("s", "q", 1.2, 1.0, Tol("rel", 0.1))
    rep.check("s", "q", 1.2, 1.0, Tol("rel", 0.1), source="paper", not_reproduced="a known finding")
    rep.claim("s", "claim", True, "evidence", "Fig. 1")
    assert [c.verdict for c in rep.checks] == ["pass", "fail", "not-reproduced", "pass"]
    assert rep.summary() == {"pass": 2, "fail": 1, "not-reproduced": 1, "checks": 4}
    with pytest.raises(ValueError, match="only a paper claim"):
        rep.check("s", "q", 2.0, 1.0, Tol("abs", 0.1), not_reproduced="hiding a spec failure")
    assert Tol("factor", 2.0).holds(0.6, 1.0) and not Tol("factor", 2.0).holds(0.4, 1.0)
    assert Tol("range", (1, 2)).holds(1.5, None) and not Tol("max", 0.3).holds(float("nan"), None)


def test_a_sensitivity_is_recorded_with_its_ensembles(tmp_path):
    rep = Report("p", "P")
    rep.section("S")
    rep.sensitivity("s", "W4", 5.01, {"ulp": {"a": 5.01, "b": 4.96, "c": 4.95}, "seeds": {"1": 4.9}},
                    "one ulp of W(0)", "here", 4.96, Tol("abs", 0.02))
    rep.write(tmp_path, dict(command="c", quick=True, build="b", sources="0" * 64, wall_seconds=1.0), [])
    doc = json.loads((tmp_path / "report.json").read_text())
    (s,) = doc["sensitivity"]
    assert s["quantity"] == "W4" and s["measured"] == 5.01 and s["tolerance"] == "±0.02" and s["section"] == "S"
    ulp, seeds = s["ensembles"]
    assert (ulp["n"], ulp["min"], ulp["max"], ulp["within"]) == (3, 4.95, 5.01, "2/3") and seeds["std"] == 0.0
    assert abs(ulp["mean"] - 4.973333333333334) < 1e-12 and abs(ulp["std"] - 0.0321455025366) < 1e-12
    md = (tmp_path / "report.md").read_text()
    assert "| s | W4 | 5.01 | ulp | 3 | 4.973 | 0.03215 | 4.95 | 5.01 | 2/3 (4.96 ±0.02) |" in md
    assert "*Sensitivity measured:* one ulp of W(0) — here" in md


@pytest.mark.parametrize("paper", [p for p in _harness.PAPERS if p != "oadp"])
@pytest.mark.parametrize("quick", [True, False], ids=["quick", "full"])
def test_every_paper_report_carries_its_measured_sensitivity(paper, quick, tmp_path):
    """Issue 26: studies/PAPER/sensitivity.py's stored ensembles reach report.json's "sensitivity" and
    report.md, one record per stored check, and the verdict on each ensemble agrees with the stored
    release value's verdict for every check not reported as sensitive (read from the data, no run;
    OADP's ensembles: test_a_sensitivity_is_recorded_with_its_ensembles and the quick run)."""
    import importlib
    mod = _harness.study(paper)
    sens = importlib.import_module(f"dobsim.studies.{paper}.sensitivity")
    assert sens.WHERE and sens.PERTURBATIONS and sens.TEXT and sens.VARIANTS[0] == "this release"
    stored = sens.QUICK if quick else sens.FULL
    assert stored, f"{paper}: no measured ensembles for the {'quick' if quick else 'full'} study"
    tols = {str(t): t for t in [*mod.TOL.values(), *getattr(mod, "QUICK_TOL", {}).values()]}
    rep = Report(paper, mod.TITLE)
    rep.section("checks")
    made = {}
    for (scenario, quantity, tol), rec in stored.items():
        assert len(rec["values"]) == len(sens.VARIANTS) and rec["values"][0] is not None
        if tol in tols:   # a check whose Tol the study names (others are made inline)
            made[scenario, quantity] = rep.check(scenario, quantity, rec["values"][0], rec["reference"], tols[tol])
    assert made
    mod._sensitivity(rep, quick)
    rep.write(tmp_path, dict(command="c", quick=quick, build="b", sources="0" * 64, wall_seconds=1.0), [])
    doc = json.loads((tmp_path / "report.json").read_text())
    records = {(x["scenario"], x["quantity"]): x for x in doc["sensitivity"]}
    assert set(made) <= set(records)
    for key, ok in made.items():
        (ens, *_) = records[key]["ensembles"]
        assert ens["n"] >= 2 and records[key]["section"].startswith("Sensitivity")
        if key not in getattr(sens, "SENSITIVE", ()):
            assert ens["within"] == (f"{ens['n']}/{ens['n']}" if ok else f"0/{ens['n']}"), (key, ens)
    assert "| quantity (sensitivity) |" in (tmp_path / "report.md").read_text()
