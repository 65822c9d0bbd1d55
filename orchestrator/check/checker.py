"""``dobsim check PATH...``: FMI 2.0 / FMI 3.0 co-simulation FMU and SSP 1.0 / 2.0 compliance checks.

One line per problem, in the style of ``fmpy validate``::

    FILE: ELEMENT: message [rule]

PATH may be an .fmu, an .ssp, or a folder (searched recursively for both). Exit status: 0 clean,
1 problems found, 2 could not check (see ``dobsim.orchestrator.check.report``, which also writes the
``--format json|junit|github`` reports; ``--list-rules`` names every rule). A valid FMU or SSP
gives no message at all.

Two levels. The FMI and SSP rules (always): what the standards require. dobsim's house rules
(``--strict``, which CI applies to what ``dobsim build`` produces): a description on the model
and on every variable, and binaries that load in a native host (a pythonfmu binary lists
libpython as a dependency); FMI 2.0 and FMI 3.0 alike.

FMU (static, over :func:`dobsim.orchestrator.fmumodel.read_fmu`'s model): archive layout and size
limits; the FMI 2.0 or FMI 3.0 XSD (fmpy's copies); ``fmpy.validation.validate_fmu`` must report
nothing; the binary for this platform (FMI 2.0: ``binaries/linux64``, FMI 3.0: the platform
tuple, ``binaries/x86_64-linux``) exists and exports every co-simulation function of its
standard (its ELF dynamic symbol table, read with pyelftools, not by loading it). FMI 2.0: every
causality / variability / initial combination and start value is legal (FMI 2.0 section 2.2.7);
ModelStructure/Outputs lists every output exactly once, in order, with dependencies on inputs
only; InitialUnknowns lists exactly what FMI 2.0 section 2.2.8 requires (outputs with initial
approx/calculated, calculated parameters and, for Model Exchange, the states and state
derivatives with initial approx/calculated), in order, with legal dependencies; every unit used
is defined. FMI 3.0: the same in FMI 3.0's terms, and its Dimensions (:mod:`dobsim.orchestrator.check.fmi3`).

FMU (dynamic, in a subprocess so a crashing FMU cannot take the checker down, each FMU's smoke
run within a time limit so a hanging one cannot hold it up (``--timeout``); through
:func:`dobsim.orchestrator.fmu.open_instance`, the runner's own FMU interface): twice in one process:
instantiate, inputs at their start values, enter/exit initialization, N doSteps at the default
step (an FMU may end the run early, as FMI allows), terminate, free; every status must be
OK (fmi2OK / fmi3OK), every floating-point output finite, and the second run must reproduce the
first; with canGetAndSetFMUstate, getting the state, stepping, setting it back and stepping again
must reproduce the same step.

SSP (over :func:`orchestrator.system.open_system`'s model): archive layout, the SSD and every
.ssv against the SSP 1.0 or 2.0 XSDs, every component's FMU present and checked as above, every
connector matching its FMU variable (name, causality, type, unit), every connection between
existing connectors from an output to an input, of compatible types and units, no input driven
twice, every parameter binding naming an existing, settable variable of matching type.
"""
from __future__ import annotations

import argparse
import hashlib
import io
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from contextlib import nullcontext
from dataclasses import asdict, replace
from pathlib import Path

from dobsim.orchestrator import _xml, archive
from dobsim.orchestrator.check import fmi3 as check_fmi3
from dobsim.orchestrator.check import report as check_report
from dobsim.orchestrator.check.cache import check_cached
from dobsim.orchestrator.fmumodel import VERSIONS, read_fmu, read_fmu_root, read_once
from dobsim.orchestrator.problems import Problem, SSPError, errors
from dobsim.orchestrator.system import open_system

DYNAMIC_STEPS = 10
DEFAULT_STEP = 1e-3
DYNAMIC_TIMEOUT = 30.0  # [s] per FMU smoke run (--timeout): a CI gate must end
HOUSE_RULES = ("description", "binary-native-host")   # reported with --strict only
UNSUPPORTED = "unsupported-feature"  # valid, but dobsim cannot run it: a warning, never a fault of the file

FMI2_CS_FUNCTIONS = (
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
)

# FMI 2.0 section 2.2.7: legal variabilities per causality, and legal/default initial per pair
VARIABILITIES = {
    "parameter": {"fixed", "tunable"}, "calculatedParameter": {"fixed", "tunable"},
    "input": {"discrete", "continuous"}, "output": {"constant", "discrete", "continuous"},
    "local": {"constant", "fixed", "tunable", "discrete", "continuous"},
    "independent": {"continuous"},
}


def legal_initial(causality, variability):
    """(allowed values of initial, default) for a legal causality/variability pair (None: absent).

    Parameters
    ----------
    causality : str
        FMI 2.0 causality (``parameter``, ``input``, ``output``, ``local``, ...).
    variability : str
        FMI 2.0 variability (``constant``, ``fixed``, ``tunable``, ``discrete``, ``continuous``).

    Returns
    -------
    (set of str, str or None)
        The values ``initial`` may take, and its default (None: ``initial`` must be absent).
    """
    if variability == "constant":
        return {"exact"}, "exact"
    if causality == "parameter":
        return {"exact"}, "exact"
    if causality in ("calculatedParameter", "local") and variability in ("fixed", "tunable"):
        return {"calculated", "approx"}, "calculated"
    if causality in ("input", "independent"):
        return set(), None
    return {"exact", "approx", "calculated"}, "calculated"  # output/local, discrete/continuous



def _var_label(sv, line=True):
    return f'variable "{sv.get("name")}"' + (f" (line {sv.sourceline})" if line else "")


def check_model_description(root, label):
    """Problems of a parsed modelDescription.xml that fmpy does not find (or not fully); an FMI
    3.0 one goes to :func:`dobsim.orchestrator.check.fmi3.check_model_description`.

    Parameters
    ----------
    root : lxml element
        ``FmuModel.root``.
    label : str
        How problems name the FMU.

    Returns
    -------
    list of Problem
        Including the house rule "description" (filtered out unless --strict).
    """
    if root.get("fmiVersion") == "3.0":
        return check_fmi3.check_model_description(root, label)
    P = []

    def add(element, rule, msg):
        P.append(Problem(label, element, rule, msg))

    if not (root.get("description") or "").strip():
        add("fmiModelDescription", "description", "the model has no description")
    svs = root.findall("ModelVariables/ScalarVariable")
    by_index = {i + 1: sv for i, sv in enumerate(svs)}
    units = {u.get("name") for u in root.findall("UnitDefinitions/Unit")}
    types = {t.get("name"): t for t in root.findall("TypeDefinitions/SimpleType")}
    _type_problems(types, units, add)
    _variable_problems(svs, units, types, add)
    ms = root.find("ModelStructure")
    _outputs_problems(ms, by_index, add)
    deriv_idx = _initial_unknowns_problems(root, ms, by_index, add)
    if root.find("ModelExchange") is not None:
        P += _model_exchange_problems(root, by_index, deriv_idx, add)
    return P


def _type_problems(types, units, add):
    """A SimpleType's unit that UnitDefinitions lacks."""
    for t in types.values():
        for child in t:
            u = child.get("unit") if isinstance(child.tag, str) else None
            if u and u not in units:
                add(f'type "{t.get("name")}" (line {t.sourceline})', "units",
                    f'unit "{u}" is not defined in UnitDefinitions')


def _variable_problems(svs, units, types, add):
    """Each ScalarVariable's description, causality/variability/initial, start, unit and declaredType."""
    for sv in svs:
        el = _var_label(sv)
        caus = sv.get("causality", "local")
        var = sv.get("variability", "continuous")
        init = sv.get("initial")
        typ = next((c for c in sv if isinstance(c.tag, str) and c.tag in
                    ("Real", "Integer", "Boolean", "String", "Enumeration")), None)
        if not (sv.get("description") or "").strip():
            add(el, "description", "has no description")
        if var not in VARIABILITIES.get(caus, set()):
            add(el, "causality-variability",
                f'causality="{caus}" with variability="{var}" is not allowed (FMI 2.0 2.2.7)')
            continue
        allowed, default = legal_initial(caus, var)
        if init is not None and init not in allowed:
            add(el, "causality-variability-initial",
                f'initial="{init}" is not allowed for causality="{caus}", variability="{var}"'
                + (f" (allowed: {', '.join(sorted(allowed))})" if allowed else " (initial must be absent)"))
        eff = init or default
        has_start = typ is not None and typ.get("start") is not None
        if (eff in ("exact", "approx") or caus == "input") and not has_start:
            add(el, "start", f'causality="{caus}", initial="{eff}" requires a start value')
        if (eff == "calculated" or caus == "independent") and has_start:
            add(el, "start", f'initial="{eff or "(none)"}" (causality="{caus}") must not have a start value')
        if typ is not None and typ.tag == "Real":
            u = typ.get("unit")
            if u and u not in units:
                add(el, "units", f'unit "{u}" is not defined in UnitDefinitions')
            dt = typ.get("declaredType")
            if dt and dt not in types:
                add(el, "types", f'declaredType "{dt}" is not defined in TypeDefinitions')


def _outputs_problems(ms, by_index, add):
    """ModelStructure/Outputs: every output exactly once, in index order, depending on inputs only."""
    outputs = [i for i, sv in by_index.items() if sv.get("causality") == "output"]
    inputs = {i for i, sv in by_index.items() if sv.get("causality") == "input"}
    listed = [u for u in (ms.findall("Outputs/Unknown") if ms is not None else [])]
    idx = [int(u.get("index", 0)) for u in listed]
    for i in outputs:
        n = idx.count(i)
        if n != 1:
            add(_var_label(by_index[i]), "model-structure-outputs",
                f'output is listed {n} times in ModelStructure/Outputs (must be exactly once)')
    for u, i in zip(listed, idx):
        if i not in outputs:
            add(f"ModelStructure/Outputs/Unknown (line {u.sourceline})", "model-structure-outputs",
                f"index {i} is not a variable with causality=\"output\"")
            continue
        for d in (u.get("dependencies") or "").split():
            if int(d) not in inputs:
                sv = by_index.get(int(d))
                add(f'ModelStructure/Outputs/Unknown "{by_index[i].get("name")}" (line {u.sourceline})',
                    "model-structure-outputs",
                    f"dependency {d} ({sv.get('name') if sv is not None else 'no such variable'}) is not an input")
    if idx != sorted(idx):
        add("ModelStructure/Outputs", "model-structure-outputs", "Unknowns are not ordered by index")


def _effective_initial(sv):
    """A ScalarVariable's initial, given or by default (None for an illegal causality/variability)."""
    caus, var = sv.get("causality", "local"), sv.get("variability", "continuous")
    if var not in VARIABILITIES.get(caus, set()):
        return None
    return sv.get("initial") or legal_initial(caus, var)[1]


def _initial_unknowns_problems(root, ms, by_index, add):
    """ModelStructure/InitialUnknowns against FMI 2.0 2.2.8; returns the Derivatives' indices."""
    # FMI 2.0 section 2.2.8: outputs with initial approx/calculated, calculated parameters and,
    # for Model Exchange, continuous states and their derivatives with initial approx/calculated
    deriv_idx = [int(u.get("index", 0)) for u in (ms.findall("Derivatives/Unknown") if ms is not None else [])]
    state_idx = []
    for i in deriv_idx:
        d = by_index.get(i)
        try:
            state_idx.append(int(d.find("Real").get("derivative")))
        except (AttributeError, TypeError, ValueError):
            pass
    continuous = [i for i in sorted(set(deriv_idx + state_idx)) if i in by_index
                  and _effective_initial(by_index[i]) in ("approx", "calculated")]
    expected = [i for i, sv in by_index.items()
                if (sv.get("causality") == "output" and _effective_initial(sv) in ("approx", "calculated"))
                or sv.get("causality") == "calculatedParameter"
                or (i in continuous and root.find("ModelExchange") is not None)]
    allowed = set(expected) | set(continuous)
    inits = ms.findall("InitialUnknowns/Unknown") if ms is not None else []
    init_idx = [int(u.get("index", 0)) for u in inits]
    for i in expected:
        if i not in init_idx:
            add(_var_label(by_index[i]), "model-structure-initial-unknowns",
                f'{by_index[i].get("causality", "local")} with initial="{_effective_initial(by_index[i])}" '
                "is missing from ModelStructure/InitialUnknowns")
    for u, i in zip(inits, init_idx):
        sv = by_index.get(i)
        if i not in allowed:
            add(f"ModelStructure/InitialUnknowns/Unknown (line {u.sourceline})",
                "model-structure-initial-unknowns",
                f"index {i} ({sv.get('name') if sv is not None else 'no such variable'}) is not an "
                "initial unknown (an output, calculatedParameter, state or state derivative with "
                "initial approx/calculated)")
        elif init_idx.count(i) > 1:
            add(_var_label(sv), "model-structure-initial-unknowns", "is listed more than once in InitialUnknowns")
        for d in (u.get("dependencies") or "").split():
            dv = by_index.get(int(d))
            ok = dv is not None and (dv.get("causality") == "input" or _effective_initial(dv) in ("exact", "approx"))
            if not ok:
                add(f'ModelStructure/InitialUnknowns/Unknown "{sv.get("name") if sv is not None else i}" '
                    f"(line {u.sourceline})", "model-structure-initial-unknowns",
                    f"dependency {d} ({dv.get('name') if dv is not None else 'no such variable'}) is neither "
                    "an input nor a variable with initial exact/approx")
    if init_idx != sorted(init_idx):
        add("ModelStructure/InitialUnknowns", "model-structure-initial-unknowns", "Unknowns are not ordered by index")
    return deriv_idx


def _model_exchange_problems(root, by_index, deriv_idx, add):
    """FMI 2.0 Model Exchange (3.1, 2.2.8): every Real with a derivative attribute is a state
    derivative listed in ModelStructure/Derivatives, naming a continuous Real state;
    numberOfEventIndicators is a whole number >= 0. Problems go through ``add``; returns []."""
    derivs = [i for i, sv in by_index.items()
              if sv.find("Real") is not None and sv.find("Real").get("derivative") is not None]
    for i in derivs:
        sv = by_index[i]
        el = _var_label(sv)
        ref = sv.find("Real").get("derivative")
        state = by_index.get(int(ref)) if ref.isdigit() else None
        if state is None or state.find("Real") is None:
            add(el, "model-exchange", f'derivative="{ref}" is not the index of a Real variable (the state)')
        elif state.get("variability", "continuous") != "continuous":
            add(el, "model-exchange", f'its state "{state.get("name")}" (derivative="{ref}") is not continuous')
        if i not in deriv_idx:
            add(el, "model-exchange", "is a state derivative (derivative attribute) missing from "
                "ModelStructure/Derivatives")
    for i in deriv_idx:
        if i not in derivs and i in by_index:
            add(_var_label(by_index[i]), "model-exchange",
                "is listed in ModelStructure/Derivatives but has no derivative attribute")
    n = root.get("numberOfEventIndicators", "0")
    if not n.isdigit():
        add("fmiModelDescription", "model-exchange", f'numberOfEventIndicators="{n}" is not a whole number >= 0')
    return []



# --- binaries -------------------------------------------------------------------------------
def elf_dynamic(path):
    """(defined dynamic symbols, undefined dynamic symbols, DT_NEEDED) of an ELF shared library.

    Parameters
    ----------
    path : str, pathlib.Path or binary file object
        The shared library (.so), or its bytes (e.g. ``io.BytesIO``: read from the archive, not
        extracted).

    Returns
    -------
    (set of str, set of str, list of str)
        Names of the defined and of the undefined ``.dynsym`` symbols (version suffix dropped),
        and the libraries it needs.
    """
    from elftools.elf.dynamic import DynamicSection
    from elftools.elf.elffile import ELFFile
    from elftools.elf.sections import SymbolTableSection
    defined, undefined, needed = set(), set(), []
    with (nullcontext(path) if hasattr(path, "read") else open(path, "rb")) as f:
        elf = ELFFile(f)
        for sec in elf.iter_sections():
            if isinstance(sec, SymbolTableSection) and sec.name == ".dynsym":
                for sym in sec.iter_symbols():
                    if sym.name:
                        (undefined if sym["st_shndx"] == "SHN_UNDEF" else defined).add(sym.name.split("@")[0])
            elif isinstance(sec, DynamicSection):
                needed += [t.needed for t in sec.iter_tags() if t.entry.d_tag == "DT_NEEDED"]
    return defined, undefined, needed


def platform_folder(fmi_version="2.0"):
    """(binaries/ sub-folder, library suffix) of this platform, e.g. ('linux64', '.so') for FMI
    2.0, ('x86_64-linux', '.so') for FMI 3.0 (its platform tuple).

    Parameters
    ----------
    fmi_version : str, optional
        ``"2.0"`` or ``"3.0"``.

    Returns
    -------
    (str, str)
        fmpy's platform name (FMI 3.0: platform tuple) and shared-library extension.
    """
    from fmpy import platform as fmpy_platform
    from fmpy import platform_tuple, sharedLibraryExtension
    return (platform_tuple if fmi_version == "3.0" else fmpy_platform), sharedLibraryExtension


def check_binary(fmu):
    """Problems of the FMU's binary for this platform, read without loading it.

    Parameters
    ----------
    fmu : orchestrator.fmumodel.FMUModel
        The FMU, as :func:`read_fmu` reads it (``path``, ``label``, ``model_identifier``).

    Returns
    -------
    list of Problem
        A missing or unreadable binary, missing FMI 2.0 / 3.0 co-simulation functions, or (.so) use of
        the Python C API without libpython as a dependency; empty when fine.
    """
    folder, ext = platform_folder(fmu.fmi_version)
    version, functions = ("3.0", check_fmi3.FMI3_CS_FUNCTIONS) if fmu.fmi_version == "3.0" else \
        ("2.0", FMI2_CS_FUNCTIONS)
    entry = f"binaries/{folder}/{fmu.model_identifier}{ext}"
    with archive.open_zip(fmu.path, fmu.label) as zf:
        if entry not in zf.namelist():
            return [Problem(fmu.label, entry, "binary", f"no binary for this platform ({folder}) named after the "
                            f'modelIdentifier "{fmu.model_identifier}"')]
        if ext != ".so":
            return []
        try:  # read from the archive, not extracted (within its size limits)
            lib = io.BytesIO(archive.read_entry(zf, entry, fmu.label))
        except SSPError as err:
            return [Problem(fmu.label, entry, "binary", str(err).split(": ", 1)[-1])]
        try:
            defined, undefined, needed = elf_dynamic(lib)
        except Exception as err:  # pyelftools raises ELFError and struct errors on junk
            return [Problem(fmu.label, entry, "binary", f"cannot read the binary's symbol table: {err}")]
    P = []
    missing = [f for f in functions if f not in defined]
    if missing:
        P.append(Problem(fmu.label, entry, "binary-functions",
                         f"does not export {len(missing)} FMI {version} co-simulation function(s): "
                         f"{', '.join(missing)}"))
    if any(s.startswith(("Py_", "_Py", "PyObject")) for s in undefined) and \
            not any(n.startswith("libpython") for n in needed):
        P.append(Problem(fmu.label, entry, "binary-native-host",
                         "uses the Python C API but does not list libpython as a dependency: "
                         "it loads only in a host that already has Python (dobsim build adds it)"))
    return P


def check_fmu_static(path, label=None):
    """Problems of one FMU file found without running it (house rules included).

    Parameters
    ----------
    path : str or pathlib.Path
        The .fmu file.
    label : str, optional
        Name of the FMU in the problems (default: path).

    Returns
    -------
    list of Problem
        Archive and XML problems, the model-description rules, fmpy's validation and
        :func:`check_binary`.
    """
    label = label or str(path)
    fmu, root, found = read_fmu_root(path, label)  # one parse (shared within read_once())
    if root is None:
        return found
    # the archive and XSD problems come first; read_fmu_root adds unsupported-feature and fmpy-read
    P = [p for p in found if p.rule not in (UNSUPPORTED, "fmpy-read")]
    rules = check_model_description(root, label)
    found = [replace(p, severity="warning") if p.rule == UNSUPPORTED else p for p in found]
    P += [p for p in found if p.rule == UNSUPPORTED and fmu is not None]
    if fmu is None:  # fmpy's complaint repeats what the rules found, if they found it
        return P + rules + [p for p in found if p not in P and not (p.rule == "fmpy-read" and rules)]
    P += [Problem(label, "modelDescription.xml", "fmpy-validate", msg) for msg in fmpy_validation(fmu)
          if not _only_aliases(msg, fmu.aliases)]
    return P + rules + check_binary(fmu)


def fmpy_validation(fmu):
    """What ``fmpy.validation.validate_fmu`` reports, over the FMU as read once (its parsed
    document and fmpy's ModelDescription) instead of reading the file twice more: backslashes in
    archive paths, then (replacing them, as fmpy does) the XSD's errors or those of
    ``validate_model_description`` (variable names, model structure).

    Parameters
    ----------
    fmu : FmuModel
        As :func:`read_fmu` reads it (``path``, ``root``, ``md``, ``fmi_version``).

    Returns
    -------
    list of str
        fmpy's messages.
    """
    from fmpy.validation import validate_model_description
    with archive.open_zip(fmu.path, fmu.label) as zf:
        problems = [f'The file path "{i.orig_filename}" contains a backslash.' for i in zf.filelist
                    if "\\" in i.orig_filename]
    errors = _xml.schema_log(fmu.root, VERSIONS[fmu.fmi_version])
    if errors:
        return ["%s (line %d, column %d): %s" % (e.level_name, e.line, e.column, e.message) for e in errors]
    try:
        found = validate_model_description(fmu.md, validate_variable_names=True, validate_model_structure=True)
    except Exception as err:
        return [str(err)]
    return found or problems


def _only_aliases(message, aliases):
    """Whether fmpy's complaint about a ModelStructure set names nothing but FMI 3.0 aliases:
    fmpy 0.3 lists each <Alias> as a variable of its own and then expects it among the
    InitialUnknowns, where it cannot appear (it has no value reference of its own)."""
    sets = re.fullmatch(r".* Expected \{(.*)\} but was \{(.*)\}\.", message)
    if not sets or not aliases:
        return False
    expected, was = ({n.strip() for n in g.split(",") if n.strip()} for g in sets.groups())
    return bool(expected ^ was) and (expected ^ was) <= set(aliases)


# --- FMU: dynamic (runs in a child process) -------------------------------------------------
# what the smoke run in this (child) process is calling, for the timeout watchdog: fmu, run,
# call, t and the deadline of this FMU's smoke run (time.monotonic())
_NOW = {}


def _at(call, t, progress=None):
    _NOW.update(call=call, t=t, progress=progress)


def _stuck(now):
    """The call the smoke run waits in: a doStep (from the run's own progress record) or the
    phase set by :func:`_at`."""
    p = now.get("progress")
    if p is not None and p[0] % 2 == 1:  # a doStep has begun and not returned
        return f"{now['fmi']}DoStep at t={p[2]:.9g}"
    if p is not None and p[0] > 0:
        return f"an FMI call after {now['fmi']}DoStep at t={p[2]:.9g}"
    return now["call"] + (f" at t={now['t']:.9g}" if now.get("t") is not None else "")


def _watchdog(timeout):
    """In the child: when an FMU's smoke run passes its deadline, report ``dynamic-timeout``
    naming the call that has not returned, and end the process (the call cannot be abandoned)."""
    while True:
        time.sleep(0.05)
        now = dict(_NOW)
        if now and time.monotonic() > now["deadline"]:
            p = Problem(now["fmu"], "", "dynamic-timeout",
                        f"run {now['run']}: {_stuck(now)} did not return: the smoke run did not finish within "
                        f"{timeout:g} s (--timeout)")
            print(json.dumps({"fmu": now["fmu"], "problems": [asdict(p)]}), flush=True)
            os._exit(3)


def _dynamic_one(path):
    """The smoke run of one FMU in this process: ``dobsim run FMU`` for DYNAMIC_STEPS steps (the
    run's own path: :class:`~dobsim.orchestrator.execution.Execution`, default kernel), twice,
    then one step repeated from a saved FMU state; returns Problem dicts."""
    import numpy as np

    from dobsim.errors import Diverged, FMUError
    from dobsim.orchestrator.execution import Execution, RunOptions
    from dobsim.orchestrator.observers import Recorder
    fmu, _ = read_fmu(path)
    label, P = str(path), []
    exp = fmu.md.defaultExperiment
    start = float(exp.startTime) if exp is not None and exp.startTime is not None else 0.0
    step = fmu.default_step or DEFAULT_STEP
    options = RunOptions(start=start, step=step, stop=start + DYNAMIC_STEPS * step)
    _NOW["fmi"] = "fmi3" if fmu.fmi_version.startswith("3.") else "fmi2"
    P += _off_grid_clocks(fmu, label, step)
    if P:
        return [asdict(p) for p in P]  # what run refuses is not smoke-run

    def run_once(run):
        ex, rec = None, Recorder()
        _NOW["run"] = run
        try:
            _at("loading the binary", None)
            ex = Execution(path, options)
            _at(f"{_NOW['fmi']}Instantiate .. ExitInitializationMode", start, ex.progress)
            ended = ex.run([rec]) == "ended"
            res = rec.result
            if run == 1 and fmu.can_get_set_state and not ended:
                P.extend(_fmu_state_problems(ex, label))
            return res
        except Diverged as err:
            P.append(Problem(label, f'output "{err.variable}"', "dynamic-finite",
                             f"run {run}: not finite ({err.value}) at t={err.t:g}"))
        except (FMUError, SSPError) as err:
            P.append(Problem(label, "", "dynamic-status", f"run {run}: " + " ".join(str(err).splitlines())))
        finally:
            if ex is not None:
                _at(f"{_NOW['fmi']}Terminate / {_NOW['fmi']}FreeInstance", None)
                ex.close()
        return None

    first = run_once(1)
    second = run_once(2) if first is not None else None
    if second is not None and first.data.shape == second.data.shape and not np.array_equal(first.data, second.data):
        k, i = map(int, np.argwhere(first.data != second.data)[0])
        P.append(Problem(label, f'output "{first.numeric_names[i].split(".", 1)[1]}"', "dynamic-repeat",
                         f"a second instance in the same process gives {float(second.data[k, i])!r} at step {k}, "
                         f"the first gave {float(first.data[k, i])!r}"))
    return [asdict(p) for p in P]


def _off_grid_clocks(fmu, label, step):
    """`dobsim run FMU` (its default step) refuses a periodic clock off that step's grid: say so."""
    from dobsim.orchestrator import clocks
    return [Problem(label, f'Clock "{c.name}"', "unsupported-feature",
                    clocks.off_grid(c, step) + " (the FMU's default step; run it with a --step that divides "
                    "them)", "warning")
            for c in clocks.clocks_of(fmu)
            if c.causality == "input" and c.variability == "constant" and c.interval and clocks.off_grid(c, step)]


def _fmu_state_problems(ex, label):
    """One step, then the same step again from the FMU state saved before it (the run's own step):
    [the dynamic-fmu-state Problem] when they differ, else []."""
    import ctypes

    import numpy as np
    (name, inst), = ex.instances.items()
    f, me = inst.STATE, getattr(inst, "interface", "cs") == "me"
    k, t, sig, strings = ex.k, ex.t, ex.sig.copy(), list(ex.strings)
    state = f["type"]()
    inst.call(f["get"], ctypes.byref(state))
    if me:  # both steps from a fresh integrator at t: its history is not FMU state
        inst.restart(t)
    first = ex.sig.copy() if ex.step() else None
    inst.call(f["set"], state)
    if me:
        inst.restart(t)
    ex.k, ex.t, ex.sig[:], ex.strings[:] = k, t, sig, strings
    again = ex.sig.copy() if ex.step() else None
    inst.call(f["free"], ctypes.byref(state))
    if first is not None and again is not None and not np.array_equal(first, again):
        i = int(np.flatnonzero(first != again)[0])
        return [Problem(label, f'output "{ex.names[i].split(".", 1)[1]}"', "dynamic-fmu-state",
                        f"the step after {f['set']} gives {float(again[i])!r}, "
                        f"the original step gave {float(first[i])!r}")]
    return []


def _dynamic_child(paths, timeout=DYNAMIC_TIMEOUT):
    threading.Thread(target=_watchdog, args=(timeout,), daemon=True).start()
    for p in paths:
        _NOW.update(fmu=str(p), run=1, call="reading the FMU", t=None, deadline=time.monotonic() + timeout)
        try:
            probs = _dynamic_one(p)
        except Exception as err:  # the checker's own failure to drive the FMU
            probs = [asdict(Problem(str(p), "", "dynamic-status", f"smoke run not started: {err}"))]
        _NOW.clear()
        print(json.dumps({"fmu": str(p), "problems": probs}), flush=True)


def check_fmus_dynamic(paths, timeout=DYNAMIC_TIMEOUT):
    """{path: [Problem]} from smoke runs of every FMU, in one child process; an FMU that crashes
    it is rerun alone to name it, one that does not finish in time is ``dynamic-timeout``.

    Parameters
    ----------
    paths : sequence of str or pathlib.Path
        The .fmu files.
    timeout : float, optional
        Wall-clock limit of one FMU's smoke run [s]: past it, the child reports the call that
        has not returned (rule ``dynamic-timeout``) and ends; the FMUs after it run in a new one.

    Returns
    -------
    dict
        ``{str(path): list of Problem}`` for every path (rule ``dynamic-crash`` for one that
        crashed the child, ``dynamic-timeout`` for one that did not finish within ``timeout``).
    """
    results = {}

    def run(batch):
        # the child ends itself at an FMU's deadline; this limit only guards against a child
        # whose watchdog cannot run (an FMU holding the GIL forever)
        try:
            proc = subprocess.run([sys.executable, "-m", "dobsim.orchestrator.check", "--_dynamic",
                                   "--timeout", repr(float(timeout)), *batch],
                                  capture_output=True, text=True, timeout=timeout * len(batch) + 30)
        except subprocess.TimeoutExpired as err:
            out = err.stdout.decode(errors="replace") if isinstance(err.stdout, bytes) else (err.stdout or "")
            proc = subprocess.CompletedProcess(err.cmd, -9, out, "")
            stuck = next((p for p in batch if f'"fmu": {json.dumps(p)}' not in out), None)
            if stuck is not None:
                results[stuck] = [Problem(stuck, "", "dynamic-timeout", "the smoke run did not finish within "
                                          f"{timeout:g} s (--timeout) and the child process did not end itself")]
        for line in proc.stdout.splitlines():
            if line.startswith('{"fmu"'):
                item = json.loads(line)
                results[item["fmu"]] = [Problem(**p) for p in item["problems"]]
        if proc.returncode == 0:
            return ""
        why = f"killed by signal {-proc.returncode}" if proc.returncode < 0 else f"exit status {proc.returncode}"
        tail = proc.stderr.strip().splitlines()[-1:]
        return why + (f": {tail[0]}" if tail else "")

    todo = [str(p) for p in paths]
    why = run(todo) if todo else ""
    left = [p for p in todo if p not in results]
    for p in left:
        if len(todo) > 1:
            why = run([p])
        if p not in results:
            results[p] = [Problem(p, "", "dynamic-crash", f"the smoke run crashed the host process ({why})")]
    return results


# --- SSP --------------------------------------------------------------------------------------
def check_ssp(path, workdir):
    """Static problems of an .ssp (its FMUs' own problems excluded), and its FMUs as
    {sha256: (label, extracted path)} for the FMU checks.

    Parameters
    ----------
    path : str or pathlib.Path
        The .ssp archive.
    workdir : str or pathlib.Path
        Folder to extract it into.

    Returns
    -------
    (list of Problem, dict)
        The archive's own problems, and ``{sha256: (label, path)}`` of the FMUs inside it.
    """
    path = Path(path)
    system, P = open_system(path, workdir, str(path))
    fmus = {}
    root = Path(workdir) / "ssp"
    for fmu_path in sorted(root.rglob("*.fmu")) if root.is_dir() else []:
        h = hashlib.sha256(fmu_path.read_bytes()).hexdigest()
        fmus.setdefault(h, (f"{path}:{fmu_path.relative_to(root).as_posix()}", fmu_path))
    labels = {lab for lab, _ in fmus.values()}
    own = [replace(p, severity="warning") if p.rule == UNSUPPORTED else p for p in P
           if p.severity != "note" and p.file.split(":modelDescription.xml")[0] not in labels]
    if system is not None and not errors(P):  # clocks dobsim run refuses at the system's own step
        from dobsim.orchestrator import clocks
        from dobsim.orchestrator.execution import RunOptions, resolve_options
        try:
            s = resolve_options(system, RunOptions())
        except SSPError:
            s = None  # no step to check against (dobsim run says why)
        why = s and clocks.system_refusal(system, s.step, s.rates)
        if why:
            own.append(Problem(str(path), "clocks", UNSUPPORTED, why, "warning"))
    return own, fmus


# --- driver -------------------------------------------------------------------------------------
def collect(paths):
    """Expand folders into the .fmu and .ssp files under them.

    Parameters
    ----------
    paths : iterable of str or pathlib.Path
        Files and folders.

    Returns
    -------
    list of pathlib.Path
        The files given, and the .fmu / .ssp files under each folder (sorted).
    """
    out = []
    for p in map(Path, paths):
        if p.is_dir():
            out += sorted(q for q in p.rglob("*") if q.suffix in (".fmu", ".ssp") and q.is_file())
        else:
            out.append(p)
    return out


def check_paths(paths, dynamic=True, strict=False, timeout=DYNAMIC_TIMEOUT):
    """Every problem of the given files and folders (house rules with ``strict``).

    Parameters
    ----------
    paths : iterable of str or pathlib.Path
        .fmu and .ssp files, and folders holding them.
    dynamic : bool, optional
        Also smoke-run every FMU that passes the static checks (in a child process).
    strict : bool, optional
        Also report dobsim's house rules.
    timeout : float, optional
        Wall-clock limit of one FMU's smoke run [s] (``dynamic-timeout`` past it).

    Returns
    -------
    list of Problem
    """
    problems, fmus, files = [], {}, {}  # sha256 -> labels; sha256 -> file to check
    # every FMU parsed once: an SSP's FMUs by its reader, their rules then reuse that read
    with tempfile.TemporaryDirectory(prefix="dobsim_check_") as tmp, read_once():
        for i, p in enumerate(collect(paths)):
            if not p.exists():
                problems.append(Problem(str(p), "", "path", "no such file or folder"))
            elif p.suffix == ".fmu":
                h = hashlib.sha256(p.read_bytes()).hexdigest()
                fmus.setdefault(h, []).append(str(p))
                files.setdefault(h, p)
            elif p.suffix == ".ssp":
                found, inner = check_ssp(p, Path(tmp) / f"{i:04d}")
                problems += found
                for h, (lab, f) in inner.items():
                    fmus.setdefault(h, []).append(lab)
                    files.setdefault(h, f)
            else:
                problems.append(Problem(str(p), "", "path", "neither an .fmu nor an .ssp"))
        # checked under its first label (as the SSP's reader read it); the others are relabelled
        per_hash = {h: [replace(q, file=q.file.replace(labels[0], "{label}", 1) if q.file.startswith(labels[0])
                                else q.file) for q in check_fmu_static(files[h], labels[0])]
                    for h, labels in fmus.items()}
        if dynamic:
            runnable = [h for h, probs in per_hash.items() if not any(
                q.rule in ("archive", "archive-limits", "xml", "fmi-version", UNSUPPORTED, "fmpy-read",
                           "binary", "binary-functions") for q in probs)]
            dyn = check_fmus_dynamic([files[h] for h in runnable], timeout=timeout)
            for h in runnable:
                per_hash[h] += [replace(q, file="{label}") for q in dyn[str(files[h])]]
        for h, labels in fmus.items():
            for lab in labels:
                problems += [replace(q, file=q.file.replace("{label}", lab)) for q in per_hash[h]]
    if not strict:
        problems = [p for p in problems if p.rule not in HOUSE_RULES]
    return problems


def _arguments():
    """The ``dobsim check`` command line."""
    ap = argparse.ArgumentParser(prog="dobsim check", description=__doc__.split("\n")[0].replace("``", ""),
                                 epilog="exit status: 0 clean, 1 problems found, 2 could not check")
    ap.add_argument("paths", nargs="*", help=".fmu, .ssp, or folders holding them")
    ap.add_argument("--format", choices=check_report.FORMATS, default="text", help="report format")
    ap.add_argument("--json", dest="format", action="store_const", const="json", help="= --format json")
    ap.add_argument("--output", metavar="FILE", help="write the report to FILE instead of stdout")
    ap.add_argument("--static", action="store_true", help="skip the dynamic smoke runs of FMUs")
    ap.add_argument("--strict", action="store_true",
                    help="also dobsim's house rules: descriptions everywhere, binaries that load in native hosts")
    ap.add_argument("--warn-only", metavar="RULE,...", action="extend", default=[], type=_rules,
                    help="report these rules as warnings, which do not fail the exit status")
    ap.add_argument("--timeout", metavar="SECONDS", type=_seconds, default=DYNAMIC_TIMEOUT,
                    help=f"wall-clock limit of one FMU's smoke run (default {DYNAMIC_TIMEOUT:g}); "
                         "past it: dynamic-timeout")
    ap.add_argument("--cache", metavar="DIR", help="reuse the results of unchanged files from DIR")
    ap.add_argument("--list-rules", action="store_true", help="print every rule id with its explanation")
    return ap


def _seconds(text):
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def _rules(text):
    try:
        return check_report.rule_list(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def main(argv=None):
    """``dobsim check``; returns the exit status (0 clean, 1 problems, 2 could not check).

    Parameters
    ----------
    argv : list of str, optional
        The command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["--_dynamic"]:
        if argv[1:2] == ["--timeout"]:
            _dynamic_child(argv[3:], float(argv[2]))
        else:
            _dynamic_child(argv[1:])
        return 0
    ap = _arguments()
    args = ap.parse_args(argv)
    if args.list_rules:
        print(check_report.list_rules())
        return 0
    if not args.paths:
        ap.error("give at least one .fmu, .ssp or folder")
    files = collect(args.paths)
    empty = [Path(p) for p in args.paths if Path(p).is_dir() and not collect([p])]
    try:
        if args.cache:
            # every option that changes results
            options = dict(dynamic=not args.static, strict=args.strict, timeout=args.timeout)
            problems = check_cached(files, lambda fs: check_paths(fs, dynamic=not args.static, strict=args.strict,
                                                                  timeout=args.timeout),
                                    args.cache, options, Problem)
        else:
            problems = check_paths(files, dynamic=not args.static, strict=args.strict, timeout=args.timeout)
        problems += [Problem(str(p), "", "path", "no .fmu or .ssp file in this folder") for p in empty]
        problems = check_report.demote(problems, args.warn_only)
        check_report.write(problems, files + empty, args.format, args.output)
    except OSError as err:
        print(f"dobsim check: {err}", file=sys.stderr)
        return check_report.EXIT_NOT_CHECKED
    line = check_report.summary(problems, files)
    if line:
        print(line, file=sys.stderr)
    return check_report.exit_status(problems)

