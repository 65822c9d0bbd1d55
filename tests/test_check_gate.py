"""`dobsim check` as a CI gate: report formats, exit status, --warn-only, --list-rules, --cache.

Inputs are the built MassSpringDamper FMU and broken copies of it; `dobsim check` runs as a
subprocess like CI runs it. JUnit reports are read back with junitparser, the JUnit XML parser
from PyPI (what CI plugins read: testsuite/testcase/failure/error).
"""
import ast
import json
import os
import shutil
import subprocess
import sys
import zipfile
from dataclasses import astuple
from pathlib import Path

import pytest
from junitparser import Error, Failure, JUnitXml

from dobsim.orchestrator import check
from dobsim.orchestrator.check.cache import check_cached
from dobsim.orchestrator.check.rules import RULES

ROOT = Path(__file__).resolve().parent.parent
DOBSIM = shutil.which("dobsim", path=str(Path(sys.executable).parent))


def dobsim_check(*args, cwd=None):
    """`dobsim check --strict ARGS` in a subprocess running this checkout's code (the broken
    FMU's missing description is a house rule)."""
    args = args if "--list-rules" in args else ("--strict", *args)
    assert DOBSIM, f"no dobsim script next to {sys.executable} (pip install -e .)"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    return subprocess.run([DOBSIM, "check", *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd)


def rewrite_model_description(src, dst, edit):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, edit(data) if item.filename == "modelDescription.xml" else data)
    return dst


@pytest.fixture(scope="module")
def fmus(example_built, tmp_path_factory):
    """good.fmu (the built MassSpringDamper) and broken.fmu (its model description says the
    output x has causality "outptu" and the model has no description attribute)."""
    d = tmp_path_factory.mktemp("gate")
    good = d / "good.fmu"
    shutil.copy(example_built / "fmus" / "MassSpringDamper.fmu", good)

    def corrupt(xml):
        assert b'name="x"' in xml and b'description="' in xml
        head, _, tail = xml.partition(b'name="x"')
        return (head.replace(b'description="', b'descr="', 1) + b'name="x"'
                + tail.replace(b'causality="output"', b'causality="outptu"', 1))
    return good, rewrite_model_description(good, d / "broken.fmu", corrupt)


@pytest.fixture(scope="module")
def broken_ssp(example_ssp, tmp_path_factory):
    """The example system with its first output connector declared an input."""
    dst = tmp_path_factory.mktemp("gate_ssp") / "broken.ssp"
    with zipfile.ZipFile(example_ssp) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                assert b'kind="output"' in data
                data = data.replace(b'kind="output"', b'kind="input"', 1)
            zout.writestr(item, data)
    return dst


@pytest.fixture(scope="module")
def broken_problems(fmus):
    """The broken FMU's problems as `dobsim check --format json --static` reports them."""
    r = dobsim_check("--format", "json", "--static", fmus[1])
    assert r.returncode == 1, r.stderr
    return json.loads(r.stdout)


def test_broken_copy_has_several_rules(broken_problems):
    rules = {p["rule"] for p in broken_problems}
    assert {"xsd", "causality-variability", "description", "model-structure-outputs"} <= rules, rules
    assert all(p["severity"] == "error" for p in broken_problems)


def test_junit_one_testcase_per_file_one_failure_per_problem(fmus, broken_problems, tmp_path):
    good, broken = fmus
    out = tmp_path / "reports" / "dobsim.xml"
    r = dobsim_check("--format", "junit", "--output", out, "--static", broken, good)
    assert r.returncode == 1 and r.stdout == "", r.stderr
    xml = JUnitXml.fromfile(str(out))
    (suite,) = list(xml)
    cases = {c.name: c for c in suite}
    assert list(cases) == [str(broken), str(good)]
    assert {c.classname for c in cases.values()} == {"dobsim.check.fmu"}
    assert cases[str(good)].is_passed
    failures = cases[str(broken)].result
    assert all(isinstance(f, Failure) for f in failures)
    assert [f.type for f in failures] == [p["rule"] for p in broken_problems]
    for f, p in zip(failures, broken_problems):
        assert f.message.startswith(f"[{p['rule']}] ") and p["message"] in f.message
        assert p["message"] in f.text
    assert (suite.tests, suite.failures, suite.errors) == (2, len(broken_problems), 0)


def test_junit_problems_inside_an_ssp_belong_to_its_testcase(broken_ssp, tmp_path):
    out = tmp_path / "r.xml"
    assert dobsim_check("--format", "junit", "--output", out, "--static", broken_ssp).returncode == 1
    (case,) = next(iter(JUnitXml.fromfile(str(out))))
    assert (case.name, case.classname) == (str(broken_ssp), "dobsim.check.ssp")
    types = {f.type for f in case.result}
    assert {"ssp-connector", "ssp-connection"} <= types, types
    assert all(f.message.startswith(f"[{f.type}] SystemStructure.ssd: ") for f in case.result)


def test_junit_names_an_input_it_could_not_check_as_an_error(fmus, tmp_path):
    out = tmp_path / "r.xml"
    r = dobsim_check("--format", "junit", "--output", out, "--static", fmus[0], tmp_path / "missing.fmu")
    assert r.returncode == 2
    cases = {c.name: c for c in next(iter(JUnitXml.fromfile(str(out))))}
    (err,) = cases[str(tmp_path / "missing.fmu")].result
    assert isinstance(err, Error) and err.type == "path" and "no such file" in err.message
    assert cases[str(fmus[0])].is_passed


def test_github_one_annotation_per_problem(fmus, broken_problems):
    good, broken = fmus
    r = dobsim_check("--format", "github", "--static", good, broken)
    assert r.returncode == 1
    lines = r.stdout.splitlines()
    assert len(lines) == len(broken_problems)
    for line, p in zip(lines, broken_problems):
        head, sep, message = line.partition("::")[2].partition("::")
        assert sep and head == f"error file={broken},title={p['rule']}", line
        assert message.endswith(p["message"].replace("%", "%25").replace("\n", "%0A"))
    assert str(good) not in r.stdout


def test_github_escapes_workflow_command_characters(fmus, tmp_path):
    odd = tmp_path / "a,b:c.fmu"
    shutil.copy(fmus[1], odd)
    r = dobsim_check("--format", "github", "--static", odd)
    assert r.stdout.splitlines()[0].startswith(f"::error file={tmp_path}/a%2Cb%3Ac.fmu,title=")


def test_github_names_files_relative_to_the_working_directory(fmus):
    r = dobsim_check("--format", "github", "--static", fmus[1], cwd=fmus[1].parent.parent)
    assert r.stdout.startswith(f"::error file={fmus[1].parent.name}/broken.fmu,title=")


def test_exit_status_0_clean_with_the_smoke_run(fmus):
    r = dobsim_check(fmus[0])
    assert (r.returncode, r.stdout, r.stderr) == (0, "", "")


def test_exit_status_1_problems_found(fmus, tmp_path):
    assert dobsim_check("--static", fmus[1]).returncode == 1
    not_a_zip = tmp_path / "truncated.fmu"
    not_a_zip.write_bytes(fmus[0].read_bytes()[:100])
    r = dobsim_check(not_a_zip)
    assert r.returncode == 1 and "[archive]" in r.stdout  # there but broken: a problem found


@pytest.mark.parametrize("case", ["missing path", "not an fmu", "empty folder", "bad format",
                                  "unknown rule", "no path", "report not writable"])
def test_exit_status_2_could_not_check(case, fmus, tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / "empty").mkdir()
    args, says = {
        "missing path": ([fmus[0], tmp_path / "gone.fmu"], "no such file or folder"),
        "not an fmu": ([tmp_path / "notes.txt"], "neither an .fmu nor an .ssp"),
        "empty folder": ([tmp_path / "empty"], "no .fmu or .ssp file in this folder"),
        "bad format": (["--format", "xml", fmus[0]], "invalid choice: 'xml'"),
        "unknown rule": (["--warn-only", "xsd,nosuch", fmus[0]], "unknown rule 'nosuch'"),
        "no path": ([], "give at least one"),
        "report not writable": (["--output", tmp_path, fmus[0]], "Is a directory"),
    }[case]
    r = dobsim_check("--static", *args)
    assert r.returncode == 2 and says in r.stdout + r.stderr, (r.stdout, r.stderr)


def test_warn_only_demotes_named_rules(fmus, broken_problems):
    rules = sorted({p["rule"] for p in broken_problems})
    r = dobsim_check("--static", "--warn-only", ",".join(rules[1:]), "--warn-only", rules[0], fmus[1])
    assert r.returncode == 0
    assert r.stdout.splitlines() and all(line.startswith("warning: ") for line in r.stdout.splitlines())
    r = dobsim_check("--static", "--format", "github", "--warn-only", ",".join(rules[1:]), fmus[1])
    assert r.returncode == 1
    kinds = [line.split(" ", 1)[0] for line in r.stdout.splitlines()]
    assert kinds.count("::error") == sum(p["rule"] == rules[0] for p in broken_problems)
    assert kinds.count("::warning") == sum(p["rule"] != rules[0] for p in broken_problems)


def test_warnings_are_kept_out_of_junit_failures(fmus, broken_problems, tmp_path):
    out = tmp_path / "r.xml"
    rules = ",".join({p["rule"] for p in broken_problems})
    assert dobsim_check("--static", "--format", "junit", "--output", out, "--warn-only", rules,
                        fmus[1]).returncode == 0
    (case,) = next(iter(JUnitXml.fromfile(str(out))))
    assert case.is_passed and case.system_out.count("warning: ") == len(broken_problems)


def _emitted_rules():
    """Every rule id written as a literal in orchestrator/ (and below): the argument given for a parameter
    named `rule` (of Problem or of any helper that takes one)."""
    found = set()
    for path in (ROOT / "orchestrator").rglob("*.py"):
        tree = ast.parse(path.read_text())
        position = {"Problem": 2}
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                names = [a.arg for a in node.args.args]
                if "rule" in names:
                    position[node.name] = names.index("rule")
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Name) \
                    or node.func.id not in position:
                continue
            i = position[node.func.id]
            args = node.args[i:i + 1] + [k.value for k in node.keywords if k.arg == "rule"]
            found |= {a.value for a in args if isinstance(a, ast.Constant) and isinstance(a.value, str)}
    return found


def test_list_rules_names_every_rule_the_checks_emit():
    emitted = _emitted_rules()
    assert len(emitted) > 25 and "ssp-connection-units" in emitted and "xml" in emitted
    assert emitted <= set(RULES), f"rules without an explanation in dobsim.orchestrator.check.rules.RULES: {emitted - set(RULES)}"
    r = dobsim_check("--list-rules")
    assert r.returncode == 0
    listed = dict(line.split(None, 1) for line in r.stdout.splitlines())
    assert listed == {k: v for k, v in RULES.items()} and all(v.strip() for v in listed.values())


def same(a, b):
    """Equal lists of problems up to order (the cache groups them per file)."""
    return sorted(map(astuple, a)) == sorted(map(astuple, b))


def test_cache_checks_only_changed_files(fmus, broken_ssp, tmp_path):
    good, broken = fmus
    seen = []

    def real_check(files):
        seen.append([f.name for f in files])
        return check.check_paths(files, dynamic=False)
    cache = tmp_path / "cache"
    files = [broken, broken_ssp, good]
    first = check_cached(files, real_check, cache, dict(dynamic=False), check.Problem)
    assert same(first, check.check_paths(files, dynamic=False)) and first
    again = check_cached(files, real_check, cache, dict(dynamic=False), check.Problem)
    assert again == first and seen == [["broken.fmu", "broken.ssp", "good.fmu"]]
    moved = [tmp_path / "moved.fmu", tmp_path / "moved.ssp"]  # same bytes elsewhere: hits,
    shutil.copy(broken, moved[0])                              # reported under their own names
    shutil.copy(broken_ssp, moved[1])
    assert same(check_cached(moved, real_check, cache, dict(dynamic=False), check.Problem),
                check.check_paths(moved, dynamic=False))
    changed = rewrite_model_description(broken, tmp_path / "broken.fmu", lambda x: x + b"\n")
    check_cached([changed, good], real_check, cache, dict(dynamic=False), check.Problem)
    check_cached([good], real_check, cache, dict(dynamic=True), check.Problem)  # other options: a miss
    assert seen[1:] == [["broken.fmu"], ["good.fmu"]]
    assert len(list(cache.glob("*.json"))) == 5


def test_cache_on_the_command_line(fmus, tmp_path):
    runs = [dobsim_check("--format", "json", "--cache", tmp_path / "c", *fmus) for _ in range(2)]
    assert [r.returncode for r in runs] == [1, 1] and runs[0].stdout == runs[1].stdout
    assert len(list((tmp_path / "c").glob("*.json"))) == 2
