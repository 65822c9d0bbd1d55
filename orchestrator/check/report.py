"""Reports and exit status of ``dobsim check``: the layer that makes it a CI gate.

Formats (``--format``), all built from the same ``Problem`` records:

``text``
    ``FILE: ELEMENT: message [rule]``, one line per problem (``warning: `` before a warning);
    a clean check prints nothing, like a linter.
``json``
    a list of ``{"file", "element", "rule", "message", "severity"}`` objects.
``junit``
    JUnit XML: one ``<testcase classname="dobsim.check.fmu|ssp" name=FILE>`` per checked file,
    one ``<failure type=RULE>`` per error (so CI servers list them), an ``<error type="path">``
    for an input that could not be checked, warnings in ``<system-out>``; a clean file is a
    passing testcase.
``github``
    GitHub Actions workflow commands, ``::error file=FILE,title=RULE::ELEMENT: message``
    (``::warning`` for a warning), one per problem.

Exit status (:func:`exit_status`): 0 when no problem is an error (warnings do not fail), 1 when
the checks found errors, 2 when dobsim could not check: bad arguments, a path that does not
exist, a file that is neither an .fmu nor an .ssp, a folder holding neither (problems with
``rule == "path"``: a missing input must not let a gate pass), a file that cannot be read or a
report that cannot be written (an OSError). A file that is there but broken (not a zip, bad XML,
...) is a problem found: 1.
"""
from __future__ import annotations

import json
import sys
from dataclasses import asdict, replace
from pathlib import Path

from lxml import etree

from dobsim.orchestrator.check.rules import RULES

EXIT_CLEAN, EXIT_PROBLEMS, EXIT_NOT_CHECKED = 0, 1, 2
NOT_CHECKED = "path"  # the rule of the inputs that could not be checked at all


def rule_list(text):
    """The rule ids of a comma-separated ``--warn-only`` value; ValueError names an unknown one.

    Parameters
    ----------
    text : str
        Comma-separated rule ids.

    Returns
    -------
    list of str
        The rule ids, blanks dropped.

    Raises
    ------
    ValueError
        A rule id is not in ``RULES``.
    """
    rules = [r.strip() for r in text.split(",") if r.strip()]
    unknown = [r for r in rules if r not in RULES]
    if unknown:
        raise ValueError(f"unknown rule {unknown[0]!r} (dobsim check --list-rules lists them)")
    return rules


def list_rules():
    """``--list-rules``: one ``rule-id  explanation`` line per rule.

    Returns
    -------
    str
        The lines, joined by newlines.
    """
    width = max(map(len, RULES))
    return "\n".join(f"{rule:<{width}}  {why}" for rule, why in RULES.items())


def demote(problems, rules):
    """The problems with every one of ``rules`` turned into a warning (``--warn-only``).

    Parameters
    ----------
    problems : list of Problem
        The problems found.
    rules : iterable of str
        Rule ids to report as warnings.

    Returns
    -------
    list of Problem
        The problems, those of ``rules`` with severity ``"warning"``.
    """
    rules = set(rules)
    return [replace(p, severity="warning") if p.rule in rules else p for p in problems]


def exit_status(problems):
    """0 clean (warnings at most), 1 errors found, 2 an input could not be checked.

    Parameters
    ----------
    problems : list of Problem
        The problems found.

    Returns
    -------
    int
        ``EXIT_CLEAN``, ``EXIT_PROBLEMS`` or ``EXIT_NOT_CHECKED``.
    """
    errors = [p for p in problems if p.severity == "error"]
    if any(p.rule == NOT_CHECKED for p in errors):
        return EXIT_NOT_CHECKED
    return EXIT_PROBLEMS if errors else EXIT_CLEAN


def owner(problem, files):
    """The checked file a problem belongs to (its ``file``, or the archive holding it:
    ``sys.ssp:SystemStructure.ssd`` belongs to ``sys.ssp``); None when none of ``files``.

    Parameters
    ----------
    problem : Problem
        One problem.
    files : sequence of str or pathlib.Path
        The checked files (paths as given).

    Returns
    -------
    str or None
        The owning file as ``str``.
    """
    for f in map(str, files):
        if problem.file == f or problem.file.startswith(f + ":"):
            return f
    return None


def by_file(problems, files):
    """{checked file: [its problems]} in the order of ``files``, one entry per file (also the
    clean ones); problems of no checked file get an entry of their own.

    Parameters
    ----------
    problems : list of Problem
        The problems found.
    files : sequence of str or pathlib.Path
        The checked files (paths as given).

    Returns
    -------
    dict
        ``{file: list of Problem}``.
    """
    out = {str(f): [] for f in files}
    for p in problems:
        out.setdefault(owner(p, files) or p.file, []).append(p)
    return out


def _where(p, file):
    """What the problem names inside its file: the archive entry (if any) and the element."""
    inner = p.file[len(file) + 1:] if p.file != file else ""
    return ": ".join(x for x in (inner, p.element) if x)


def text(problems, files):
    """The ``text`` report: ``str(problem)`` per line, ``warning: `` before a warning.

    Parameters
    ----------
    problems : list of Problem
        The problems found.
    files : sequence of str or pathlib.Path
        The checked files (paths as given).

    Returns
    -------
    str
        The report, one line per problem.
    """
    return "".join(("warning: " if p.severity == "warning" else "") + f"{p}\n" for p in problems)


def json_report(problems, files):
    """The ``json`` report: a list of the problems' fields.

    Parameters
    ----------
    problems : list of Problem
        The problems found.
    files : sequence of str or pathlib.Path
        The checked files (paths as given).

    Returns
    -------
    str
        The report, a JSON list of objects (file, element, rule, message, severity).
    """
    return json.dumps([asdict(p) for p in problems], indent=1) + "\n"


def junit(problems, files):
    """JUnit XML (the Ant/Jenkins dialect): one testsuite, one testcase per checked file.

    Parameters
    ----------
    problems : list of Problem
        The problems found.
    files : sequence of str or pathlib.Path
        The checked files (paths as given).

    Returns
    -------
    str
        The report, an XML document (errors and failures counted on the elements).
    """
    groups = by_file(problems, files)
    suites = etree.Element("testsuites", name="dobsim check")
    suite = etree.SubElement(suites, "testsuite", name="dobsim check")
    counts = dict(tests=0, failures=0, errors=0)
    for file, probs in groups.items():
        kind = Path(file).suffix.lstrip(".")
        case = etree.SubElement(suite, "testcase", name=file, file=file,
                                classname="dobsim.check." + (kind if kind in ("fmu", "ssp") else "input"))
        counts["tests"] += 1
        for p in probs:
            if p.severity != "error":
                continue
            tag = "error" if p.rule == NOT_CHECKED else "failure"
            counts[tag + "s"] += 1
            where = _where(p, file)
            f = etree.SubElement(case, tag, type=p.rule,
                                 message=f"[{p.rule}] " + (f"{where}: " if where else "") + p.message)
            f.text = str(p)
        warnings = [p for p in probs if p.severity == "warning"]
        if warnings:
            etree.SubElement(case, "system-out").text = text(warnings, files)
    for el in (suites, suite):
        el.attrib.update({k: str(v) for k, v in counts.items()})
    return etree.tostring(suites, pretty_print=True, xml_declaration=True, encoding="UTF-8").decode()


def _escape_data(s):
    # GitHub workflow-command escaping (actions/toolkit, command.ts)
    return s.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def _escape_property(s):
    return _escape_data(s).replace(":", "%3A").replace(",", "%2C")


def _repository_path(file):
    """An absolute path under the working directory made relative: annotations name files
    relative to the repository root, which is where CI runs the check."""
    path = Path(file)
    return str(path.relative_to(Path.cwd())) if path.is_absolute() and path.is_relative_to(Path.cwd()) else file


def github(problems, files):
    """GitHub Actions annotations, one per problem, on the checked file it belongs to.

    Parameters
    ----------
    problems : list of Problem
        The problems found.
    files : sequence of str or pathlib.Path
        The checked files (paths as given).

    Returns
    -------
    str
        The report, one ``::error``/``::warning`` workflow command per line.
    """
    lines = []
    for p in problems:
        file = owner(p, files) or p.file
        where = _where(p, file)
        lines.append(f"::{p.severity} file={_escape_property(_repository_path(file))},"
                     f"title={_escape_property(p.rule)}::"
                     + _escape_data((f"{where}: " if where else "") + p.message) + "\n")
    return "".join(lines)


WRITERS = dict(text=text, json=json_report, junit=junit, github=github)
FORMATS = tuple(WRITERS)


def render(problems, files, fmt):
    """The report of ``problems`` in format ``fmt`` (one of FORMATS); ``files`` are the checked
    files (paths as given), so that clean files appear in the JUnit report too.

    Parameters
    ----------
    problems : list of Problem
        The problems found.
    files : sequence of str or pathlib.Path
        The checked files (paths as given).
    fmt : str
        One of ``FORMATS``: ``"text"``, ``"json"``, ``"junit"``, ``"github"``.

    Returns
    -------
    str
        The report.
    """
    return WRITERS[fmt](problems, files)


def write(problems, files, fmt, output=None):
    """Write the report (see :func:`render`) to the file ``output`` (folders made as needed), or
    to stdout when it is None.

    Parameters
    ----------
    problems : list of Problem
        The problems found.
    files : sequence of str or pathlib.Path
        The checked files (paths as given).
    fmt : str
        One of ``FORMATS``.
    output : str or pathlib.Path, optional
        The report file.
    """
    report = render(problems, files, fmt)
    if output is None:
        sys.stdout.write(report)
        return
    Path(output).parent.mkdir(parents=True, exist_ok=True)
    Path(output).write_text(report)


def summary(problems, files):
    """One line for stderr, e.g. ``3 problem(s) (1 warning(s)) in 2 FMU(s) and 1 SSP(s)``; empty
    when there is no problem.

    Parameters
    ----------
    problems : list of Problem
        The problems found.
    files : sequence of str or pathlib.Path
        The checked files (paths as given).

    Returns
    -------
    str
        The line, or ``""``.
    """
    if not problems:
        return ""
    n_warn = sum(p.severity == "warning" for p in problems)
    n_fmu = sum(Path(f).suffix == ".fmu" for f in files)
    n_ssp = sum(Path(f).suffix == ".ssp" for f in files)
    return (f"{len(problems)} problem(s)" + (f" ({n_warn} warning(s))" if n_warn else "")
            + f" in {n_fmu} FMU(s) and {n_ssp} SSP(s)")
