"""``dobsim check``'s FMI 3.0 model-description rules (what the FMI 3.0 standard requires beyond
its XSD, and what fmpy does not find or not fully).

Over the parsed modelDescription.xml (``FmuModel.root``), with line numbers: every causality /
variability / initial combination and start value is legal (FMI 3.0 section 2.4.7.4, including
``structuralParameter`` and ``independent``), only floating-point variables are continuous,
exactly one independent variable, unique value references, every ``<Dimension>`` either a
positive size or a reference to a UInt64 structural parameter or constant, start values that
fill the array; ``<ModelStructure>`` lists every output exactly once as an ``<Output>`` with
dependencies on knowns only (inputs, states, parameters, the independent variable), and as
``<InitialUnknown>`` exactly the initial unknowns, depending on inputs, variables with
initial="exact" and the independent variable; every unit and declaredType is defined. The
rule ids are those of the FMI 2.0 rules where the rule is the same (:mod:`check_rules`).
"""
from __future__ import annotations

import math

from dobsim.orchestrator.problems import Problem

FLOATS = ("Float32", "Float64")
VARIABLE_TYPES = (*FLOATS, "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
                  "Boolean", "String", "Binary", "Enumeration", "Clock")
PARAMETERS = ("structuralParameter", "parameter", "calculatedParameter")

# FMI 3.0 section 2.4.7.4, table "Allowed combinations of variability/causality"
VARIABILITIES = {
    "structuralParameter": {"fixed", "tunable"}, "parameter": {"fixed", "tunable"},
    "calculatedParameter": {"fixed", "tunable"}, "input": {"discrete", "continuous"},
    "output": {"constant", "discrete", "continuous"},
    "local": {"constant", "fixed", "tunable", "discrete", "continuous"}, "independent": {"continuous"},
}

# the FMI 3.0 co-simulation functions of fmpy's c-code/fmi3Functions.h: the common ones and
# those for Co-Simulation (not the Model Exchange / Scheduled Execution ones)
FMI3_CS_FUNCTIONS = (
    "fmi3GetVersion", "fmi3SetDebugLogging", "fmi3InstantiateCoSimulation", "fmi3FreeInstance",
    "fmi3EnterInitializationMode", "fmi3ExitInitializationMode", "fmi3EnterEventMode", "fmi3Terminate",
    "fmi3Reset",
    *(f"fmi3{op}{t}" for op in ("Get", "Set") for t in (*VARIABLE_TYPES[:12], "Binary", "Clock")),
    "fmi3GetNumberOfVariableDependencies", "fmi3GetVariableDependencies",
    "fmi3GetFMUState", "fmi3SetFMUState", "fmi3FreeFMUState", "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState", "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative", "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode", "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal", "fmi3GetIntervalFraction", "fmi3GetShiftDecimal", "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal", "fmi3SetIntervalFraction", "fmi3SetShiftDecimal", "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates", "fmi3UpdateDiscreteStates",
    "fmi3EnterStepMode", "fmi3GetOutputDerivatives", "fmi3DoStep",
)


def legal_initial(causality, variability):
    """(allowed values of initial, default) for a legal FMI 3.0 causality/variability pair.

    Parameters
    ----------
    causality : str
        FMI 3.0 causality (``structuralParameter``, ``parameter``, ``input``, ``output``, ...).
    variability : str
        FMI 3.0 variability (``constant``, ``fixed``, ``tunable``, ``discrete``, ``continuous``).

    Returns
    -------
    (set of str, str or None)
        The values ``initial`` may take, and its default (None: ``initial`` must be absent),
        FMI 3.0 section 2.4.7.4, table "Definition of initial".
    """
    if causality == "independent":
        return set(), None
    if variability == "constant" or causality in ("structuralParameter", "parameter", "input"):
        return {"exact"}, "exact"
    if variability in ("fixed", "tunable"):  # calculatedParameter, local
        return {"calculated", "approx"}, "calculated"
    return {"exact", "approx", "calculated"}, "calculated"  # output/local, discrete/continuous


def variability_of(var):
    """The variability of an FMI 3.0 variable element, its default when absent.

    Parameters
    ----------
    var : lxml element
        A variable element of ModelVariables (``Float64``, ``Int32``, ...).

    Returns
    -------
    str
        Its ``variability``; when absent: fixed for parameters, continuous for Float32/Float64,
        discrete otherwise (FMI 3.0.1, and fmpy).
    """
    if var.get("variability"):
        return var.get("variability")
    if var.get("causality", "local") in PARAMETERS:
        return "fixed"
    return "continuous" if var.tag in FLOATS else "discrete"


def effective_initial(var):
    """The initial of an FMI 3.0 variable element, its default when absent.

    Parameters
    ----------
    var : lxml element
        A variable element of ModelVariables.

    Returns
    -------
    str or None
        ``exact``, ``approx`` or ``calculated``; None for the independent variable and for an
        illegal causality/variability pair.
    """
    caus, vari = var.get("causality", "local"), variability_of(var)
    if vari not in VARIABILITIES.get(caus, set()):
        return None
    return var.get("initial") or legal_initial(caus, vari)[1]


def _label(var, line=True):
    return f'variable "{var.get("name")}"' + (f" (line {var.sourceline})" if line else "")


def _start_values(var):
    """The start values of a variable element (a list; empty when it has none)."""
    if var.tag in ("String", "Binary"):
        return [s.get("value") for s in var.findall("Start")]
    start = var.get("start")
    return [] if start is None else start.split()


def _uint(text):
    try:
        return int(text)
    except (TypeError, ValueError):
        return None


def _refs(text):
    """Value references of a ``dependencies`` list (None for one that is not a number)."""
    return [_uint(d) for d in (text or "").split()]


def check_model_description(root, label):
    """Problems of a parsed FMI 3.0 modelDescription.xml that fmpy does not find (or not fully).

    Parameters
    ----------
    root : lxml element
        ``FmuModel.root`` of an FMU with ``fmiVersion="3.0"``.
    label : str
        How problems name the FMU.

    Returns
    -------
    list of Problem
        Including the house rule "description" (filtered out unless --strict).
    """
    P = []

    def add(element, rule, msg):
        P.append(Problem(label, element, rule, msg))

    if not (root.get("description") or "").strip():
        add("fmiModelDescription", "description", "the model has no description")
    variables = [v for v in root.findall("ModelVariables/*") if v.tag in VARIABLE_TYPES]
    by_vr = _value_references(variables, add)
    units = {u.get("name") for u in root.findall("UnitDefinitions/Unit")}
    types = {t.get("name"): t for t in root.findall("TypeDefinitions/*")}
    for t in types.values():
        u = t.get("unit")
        if u and u not in units:
            add(f'type "{t.get("name")}" (line {t.sourceline})', "units",
                f'unit "{u}" is not defined in UnitDefinitions')

    _independent_problems(variables, add)
    P += _variable_problems(variables, by_vr, units, types, label)
    P += _model_structure_problems(root, variables, by_vr, label)
    return P


def _value_references(variables, add):
    """{valueReference: variable}; a value reference used twice is a problem."""
    by_vr = {}
    for v in variables:
        vr = _uint(v.get("valueReference"))
        if vr in by_vr:
            add(_label(v), "value-references",
                f'valueReference {vr} is also the value reference of {_label(by_vr[vr])}')
        else:
            by_vr[vr] = v
    return by_vr


def _independent_problems(variables, add):
    """Exactly one independent variable, a Float32 or Float64."""
    independent = [v for v in variables if v.get("causality") == "independent"]
    if len(independent) != 1:
        add("ModelVariables", "independent",
            f"{len(independent)} variables have causality=\"independent\" (FMI 3.0: exactly one)")
    for v in independent:
        if v.tag not in FLOATS:
            add(_label(v), "independent", f"the independent variable is a {v.tag} (must be Float32 or Float64)")


def _variable_problems(variables, by_vr, units, types, label):
    """Each variable's description, variability, causality/variability/initial, start, unit,
    declaredType and dimensions."""
    P = []

    def add(element, rule, msg):
        P.append(Problem(label, element, rule, msg))

    for v in variables:
        el = _label(v)
        caus = v.get("causality", "local")
        vari = variability_of(v)
        init = v.get("initial")
        if not (v.get("description") or "").strip():
            add(el, "description", "has no description")
        if vari == "continuous" and v.tag not in FLOATS:
            add(el, "variability-type", f'a {v.tag} variable cannot have variability="continuous" '
                "(only Float32 and Float64 can, FMI 3.0 2.4.7.4)")
        if vari not in VARIABILITIES.get(caus, set()):
            add(el, "causality-variability",
                f'causality="{caus}" with variability="{vari}" is not allowed (FMI 3.0 2.4.7.4)')
        else:
            allowed, default = legal_initial(caus, vari)
            if init is not None and init not in allowed:
                add(el, "causality-variability-initial",
                    f'initial="{init}" is not allowed for causality="{caus}", variability="{vari}"'
                    + (f" (allowed: {', '.join(sorted(allowed))})" if allowed else " (initial must be absent)"))
            eff = init or default
            has_start = bool(_start_values(v))
            if v.tag != "Clock" and (eff in ("exact", "approx") or caus == "input") and not has_start:
                add(el, "start", f'causality="{caus}", initial="{eff}" requires a start value')
            if (eff == "calculated" or caus == "independent") and has_start:
                add(el, "start", f'initial="{eff or "(none)"}" (causality="{caus}") must not have a start value')
        u = v.get("unit")
        if u and u not in units:
            add(el, "units", f'unit "{u}" is not defined in UnitDefinitions')
        dt = v.get("declaredType")
        if dt and dt not in types:
            add(el, "types", f'declaredType "{dt}" is not defined in TypeDefinitions')
        elif dt and types[dt].tag != f"{v.tag}Type":
            add(el, "types", f'declaredType "{dt}" is a {types[dt].tag}, not a {v.tag}Type')
        P += _dimension_problems(v, by_vr, label)
    return P


def _dimension_problems(v, by_vr, label):
    """Problems of one variable's <Dimension> elements (FMI 3.0, "Array variables")."""
    P = []
    dims = v.findall("Dimension")
    if not dims:
        return P

    def add(msg):
        P.append(Problem(label, _label(v), "dimensions", msg))

    if v.get("causality") == "structuralParameter":
        add("a structural parameter must not have a Dimension")
    if v.tag == "Clock":
        add("a Clock cannot be an array")
    sizes = []
    for d in dims:
        start, ref = d.get("start"), d.get("valueReference")
        where = f"Dimension (line {d.sourceline})"
        if (start is None) == (ref is None):
            add(f"{where} must have exactly one of start and valueReference")
            sizes.append(None)
        elif start is not None:
            if _uint(start) is None or _uint(start) <= 0:
                add(f"{where}: start={start} is not a positive size")
            sizes.append(_uint(start))
        else:
            target = by_vr.get(_uint(ref))
            size = _uint(target.get("start")) if target is not None else None
            if target is None:
                add(f"{where}: valueReference {ref} names no variable")
            elif target.tag != "UInt64" or not (target.get("causality") == "structuralParameter"
                                                or variability_of(target) == "constant"):
                add(f"{where}: valueReference {ref} ({target.get('name')}) is not a UInt64 structural "
                    "parameter or constant")
            elif size is None or size <= 0:
                add(f"{where}: the size {target.get('name')}={target.get('start')} is not positive")
            sizes.append(size)
    values = _start_values(v)
    if values and None not in sizes:
        n = math.prod(sizes)
        if len(values) not in (1, n):
            add(f"has {len(values)} start values for {n} elements (one, or one per element)")
    return P


class _Structure:
    """The <ModelStructure> of one FMU: its unknowns, named through the variables, problems through add."""

    def __init__(self, root, by_vr, add):
        self.ms, self.by_vr, self.add = root.find("ModelStructure"), by_vr, add

    def unknowns(self, tag):
        return self.ms.findall(tag) if self.ms is not None else []

    def name(self, vr):
        v = self.by_vr.get(vr)
        return v.get("name") if v is not None else "no such variable"

    def dependencies(self, u, tag, known, what, rule):
        """A dependency on no variable or on a variable that is not a known of this list."""
        deps = _refs(u.get("dependencies"))
        kinds = (u.get("dependenciesKind") or "").split()
        where = f'ModelStructure/{tag} "{self.name(_uint(u.get("valueReference")))}" (line {u.sourceline})'
        if u.get("dependenciesKind") is not None and len(kinds) != len(deps):
            self.add(where, rule, f"{len(deps)} dependencies but {len(kinds)} dependenciesKind")
        for d, text in zip(deps, (u.get("dependencies") or "").split()):
            dv = self.by_vr.get(d)
            if dv is None or not known(dv):
                self.add(where, rule, f"dependency {text} ({self.name(d)}) is not {what}")


def _model_structure_problems(root, variables, by_vr, label):
    """Problems of <ModelStructure>: Outputs and InitialUnknowns (FMI 3.0, "Model Structure")."""
    P = []

    def add(element, rule, msg):
        P.append(Problem(label, element, rule, msg))

    s = _Structure(root, by_vr, add)
    # the states: continuous ones (named by derivative attributes of ContinuousStateDerivatives)
    # and clocked ones
    derivs = [by_vr.get(_uint(u.get("valueReference"))) for u in s.unknowns("ContinuousStateDerivative")]
    states = {_uint(d.get("derivative")) for d in derivs if d is not None and d.get("derivative")}
    states |= {_uint(u.get("valueReference")) for u in s.unknowns("ClockedState")}

    _output_problems(s, variables, by_vr, states)
    _initial_unknown_problems(s, variables, by_vr, derivs, states)
    return P


def _output_problems(s, variables, by_vr, states):
    """Every output listed once as ModelStructure/Output, depending on knowns only."""
    def output_known(dv):
        return (dv.get("causality") in ("input", "parameter", "structuralParameter", "independent")
                or _uint(dv.get("valueReference")) in states)

    outputs = [v for v in variables if v.get("causality") == "output"]
    listed = [_uint(u.get("valueReference")) for u in s.unknowns("Output")]
    for v in outputs:
        n = listed.count(_uint(v.get("valueReference")))
        if n != 1:
            s.add(_label(v), "model-structure-outputs",
                  f"output is listed {n} times as ModelStructure/Output (must be exactly once)")
    for u, vr in zip(s.unknowns("Output"), listed):
        v = by_vr.get(vr)
        if v is None or v.get("causality") != "output":
            s.add(f"ModelStructure/Output (line {u.sourceline})", "model-structure-outputs",
                  f'valueReference {u.get("valueReference")} ({s.name(vr)}) is not a variable with causality="output"')
            continue
        s.dependencies(u, "Output", output_known, "an input, state, parameter or the independent variable",
                       "model-structure-outputs")


def _initial_unknown_problems(s, variables, by_vr, derivs, states):
    """ModelStructure/InitialUnknown: the expected ones listed, once, depending on knowns only."""
    # FMI 3.0 <InitialUnknown>: non-clocked outputs with initial approx/calculated, calculated parameters,
    # continuous states and their derivatives with initial approx/calculated; clocked variables
    # the FMU initializes may be listed too
    continuous = [vr for vr in sorted({_uint(d.get("valueReference")) for d in derivs if d is not None} | states)
                  if vr in by_vr and effective_initial(by_vr[vr]) in ("approx", "calculated")]
    expected = [v for v in variables
                if (v.get("causality") == "output" and not v.get("clocks")
                    and effective_initial(v) in ("approx", "calculated"))
                or v.get("causality") == "calculatedParameter"
                or _uint(v.get("valueReference")) in continuous]
    allowed = {_uint(v.get("valueReference")) for v in expected} | \
        {_uint(v.get("valueReference")) for v in variables if v.get("clocks")}
    init = [_uint(u.get("valueReference")) for u in s.unknowns("InitialUnknown")]
    for v in expected:
        if _uint(v.get("valueReference")) not in init:
            s.add(_label(v), "model-structure-initial-unknowns",
                  f'{v.get("causality", "local")} with initial="{effective_initial(v)}" is missing from '
                  "ModelStructure/InitialUnknown")

    def initial_known(dv):  # (a variable of an illegal causality/variability pair is reported already)
        return dv.get("causality") in ("input", "independent") or effective_initial(dv) in ("exact", None)
    seen = set()
    for u, vr in zip(s.unknowns("InitialUnknown"), init):
        if vr not in allowed:
            s.add(f"ModelStructure/InitialUnknown (line {u.sourceline})", "model-structure-initial-unknowns",
                  f"valueReference {u.get('valueReference')} ({s.name(vr)}) is not an initial unknown (an output, "
                  "calculatedParameter, state or state derivative with initial approx/calculated, or a clocked "
                  "variable)")
            continue
        if vr in seen:
            s.add(_label(by_vr[vr]), "model-structure-initial-unknowns", "is listed more than once as InitialUnknown")
        seen.add(vr)
        s.dependencies(u, "InitialUnknown", initial_known, "an input, a variable with initial=\"exact\" or the "
                       "independent variable", "model-structure-initial-unknowns")
