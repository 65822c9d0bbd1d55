"""Write a plain SSP 1.0 or SSP 2.0 archive around any FMUs, as a third-party tool would.

    from cfmu.system import make_ssp
    make_ssp(tmp_path / "loop.ssp", {"gain": fmus["Gain"], "lag": fmus["Lag"]},
             [("gain.y", "lag.u"), ("lag.y", "gain.u")], {"gain.k": -1.0}, stop=5.0)
    make_ssp(tmp_path / "arrays.ssp", {"g": fmus3["Gain3"], "lag": fmus3["Lag3"], "old": fmus["Lag"]},
             [("g.y[2]", "lag.u"), ("lag.y", "old.u")], {"g.M": [[1, 0], [0, 1]]}, version="2.0")

Connectors are typed from each FMU's modelDescription (fmpy.read_model_description): FMI 2.0
and FMI 3.0 FMUs alike. SSP 2.0 (2024) declares an FMI 3.0 array as one connector with its FMI
3.0 type (``ssc:Float64``, ``ssc:Int32`` ...) and one ``ssc:Dimension`` per axis; a whole
array connects to an array of the same shape, ``"comp.var[i]"`` / ``"comp.var[i,j]"`` names one
element (1-based, written as ``startIndices`` / ``endIndices``); an array parameter is bound to
a row-major value list. SSP 1.0 has scalars only (an FMI 3.0 scalar as ``ssc:Real`` /
``ssc:Integer``). The SSD is written by dobsim.orchestrator.sspwriter, which checks it against
its version's schema (fmpy's SSP 1.0 XSDs, ``orchestrator/schema/ssp2``) before the archive is written.
"""
from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path

from fmpy import read_model_description

from dobsim.orchestrator._xml import SSC, SSD, SSV  # noqa: F401 (the tests read the SSD with them)
from dobsim.orchestrator.sspwriter import (BASE_UNITS, FLOATS, INTEGERS, Component, Connection, Connector,
                                           Enumeration, Experiment, Parameter, ParameterSet, SystemStructure,
                                           Unit, to_bytes)

__all__ = ["make_ssp"]


def _shape(variable):
    """The FMI 3.0 array shape of a variable (a structural parameter's dimension: its start); ()
    for a scalar (and every FMI 2.0 variable)."""
    return tuple(getattr(variable, "shape", None) or ())


def _split(ref, models):
    """'comp.var' -> (comp, variable, ()); 'comp.var[i,j]' (an FMI 3.0 array element, 1-based)
    -> (comp, variable, (i, j)). A clear ValueError naming what is missing."""
    comp, dot, var = ref.partition(".")
    if not dot or comp not in models:
        raise ValueError(f"{ref!r}: expected 'component.variable' with a component among {sorted(models)}")
    variables = models[comp]["vars"]
    if var in variables:  # FMI 2.0 names its flattened elements 'q[1]' itself
        return comp, variables[var], ()
    base, bracket, rest = var.partition("[")
    variable = variables.get(base)
    if variable is None:
        raise ValueError(f"{ref!r}: {models[comp]['fmu'].name} has no variable {var!r}")
    shape = _shape(variable)
    try:
        index = tuple(int(i) for i in rest.removesuffix("]").split(",")) if bracket and rest.endswith("]") else None
    except ValueError:
        index = None
    if not shape or index is None or len(index) != len(shape) or not all(1 <= i <= n for i, n in zip(index, shape)):
        raise ValueError(f"{ref!r}: expected {base}[i{',j' * (len(shape) - 1)}] with 1-based indices within "
                         f"the shape {shape} of {base}" if shape else f"{ref!r}: {base} is not an array")
    return comp, variable, index


def _ssp_type(variable, version):
    """The ssc/ssv type element name: FMI 3.0's own types in SSP 2.0; SSP 1.0 has Real and
    Integer for every float and integer type."""
    if version == "1.0" and variable.type in FLOATS:
        return "Real"
    if version == "1.0" and variable.type in INTEGERS:
        return "Integer"
    return variable.type


def _value(value, variable):
    """A binding's value as the writer takes it: an Enumeration as its item's name (SSV 1.0)."""
    if variable.type == "Enumeration" and not isinstance(value, str):
        return {int(item.value): item.name for item in variable.declaredType.items}[int(value)]
    return value


def _connector(variable, version, units, enums):
    """The connector of a variable, collecting the units and enumerations it refers to."""
    vtype, unit, enumeration = variable.type, None, None
    if vtype in FLOATS:
        unit = variable.unit or (variable.declaredType.unit if variable.declaredType else None)
        if unit:
            units.add(unit)
    elif vtype == "Enumeration":
        enumeration = variable.declaredType.name
        enums[enumeration] = variable.declaredType.items
    kind = "parameter" if variable.causality == "structuralParameter" else variable.causality  # no SSP kind of its own
    return Connector(variable.name, kind, _ssp_type(variable, version), unit or None, _shape(variable),
                     enumeration=enumeration)


def _unit(name, definitions):
    base = definitions[name].baseUnit if name in definitions else None
    if base is None:
        return Unit(name)
    return Unit(name, {k: int(getattr(base, k, 0)) for k in BASE_UNITS}, float(getattr(base, "factor", 1.0)),
                float(getattr(base, "offset", 0.0)))


def make_ssp(path, components, connections=(), parameters=None, stop=None, step=None, master=None,
             version="1.0") -> Path:
    """Write an SSP archive: ``SystemStructure.ssd`` plus the FMUs under ``resources/``.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` file to write (its stem names the system).
    components : dict[str, path-like]
        {component name: FMU file}; one FMU may serve several components.
    connections : iterable of (str, str) or (str, str, float, float)
        ("source.output", "sink.input") pairs; in SSP 2.0 either side may be one element of an
        FMI 3.0 array, ``"comp.var[i]"`` (1-based, ``[i,j]`` for a matrix); a pair followed by
        a factor and an offset gets an ``ssc:LinearTransformation`` (sink = source * factor +
        offset). Declared connectors are every output (but an Enumeration output only when
        connected), every connected input and every bound parameter (an input left open is not
        declared: FMPy's SSP runner would feed a declared open input 0 instead of its start value).
    parameters : dict[str, value], optional
        {"component.parameter": value}, written as an inline ssv:ParameterSet per component,
        typed from the variable (Real, Integer, Boolean, String, Enumeration; in SSP 2.0 the
        FMI 3.0 types, an array as a nested list or array, row-major).
    stop : float, optional
        DefaultExperiment stopTime (startTime 0) [s].
    step, master : float, str, optional
        Communication step [s] and master algorithm for dobsim's ``org.dobsim.master``
        annotation. With neither, no annotation is written: a plain third-party SSP.
    version : {"1.0", "2.0"}
        The SSP version written (SSD, SSV and the schema checked against).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        An unknown component or variable, a binding to a non-parameter, an array in SSP 1.0,
        an array element in a binding, a connection between different shapes, or two
        different FMU files with the same file name.
    """
    if version not in ("1.0", "2.0"):
        raise ValueError(f"version {version!r}: expected one of 1.0, 2.0")
    path = Path(path)
    models, resources = {}, {}
    for name, fmu in components.items():
        fmu = Path(fmu)
        md = read_model_description(str(fmu), validate=False)
        if md.coSimulation is None:
            raise ValueError(f"{fmu}: the FMU offers no Co-Simulation")
        other = resources.setdefault(fmu.name, fmu)
        if other.resolve() != fmu.resolve() and other.read_bytes() != fmu.read_bytes():
            raise ValueError(f"{fmu} and {other}: two different FMUs named {fmu.name}")
        models[name] = {"fmu": fmu, "md": md, "vars": {v.name: v for v in md.modelVariables}}
    connections = [tuple(c) for c in connections]  # (source, sink) or (source, sink, factor, offset)
    wired = [(_split(a, models), _split(b, models)) for a, b, *_ in connections]
    bound = {}
    for ref, value in (parameters or {}).items():
        comp, variable, index = _split(ref, models)
        if index:
            raise ValueError(f"{ref!r}: bind the whole array {variable.name} (a row-major value list)")
        if variable.causality not in ("parameter", "structuralParameter", "input"):  # an input's: its start value
            raise ValueError(f"{ref!r}: only parameters and inputs can be bound (causality is {variable.causality!r})")
        bound.setdefault(comp, []).append((variable, value))

    units, enums, elements = set(), {}, []
    for name, model in models.items():
        declared = {v.name for (c, v, _), _ in wired if c == name} | {v.name for _, (c, v, _) in wired if c == name}
        declared |= {v.name for v, _ in bound.get(name, ())}
        connectors = []
        for v in model["md"].modelVariables:
            # libcosim (libcosimpy 0.0.6) aborts on any ssc:Enumeration connector: an
            # Enumeration output is declared only when connected
            if v.name in declared or (v.causality == "output" and v.type != "Enumeration"):
                if _shape(v) and version == "1.0":
                    raise ValueError(f"{name}.{v.name}: an FMI 3.0 array; SSP 1.0 has no array connectors "
                                     "(version='2.0')")
                connectors.append(_connector(v, version, units, enums))
        values = [Parameter(v.name, _value(value, v), _ssp_type(v, version), _shape(v),
                            v.declaredType.name if v.type == "Enumeration" else None) for v, value in bound.get(name, ())]
        elements.append(Component(name, f"resources/{model['fmu'].name}", connectors,
                                  ParameterSet(f"{name} parameters", values) if values else None))
    definitions = {u.name: u for m in models.values() for u in m["md"].unitDefinitions}
    experiment = None
    if stop is not None or step is not None or master is not None:
        experiment = Experiment(start=None if stop is None else 0.0, stop=stop, step=step, algorithm=master)
    system = SystemStructure(path.stem, elements, [Connection(a, va.name, b, vb.name, ia, ib, *transform)
                                                   for ((a, va, ia), (b, vb, ib)), (_, _, *transform)
                                                   in zip(wired, connections)],
                             experiment, generation_tool="dobsim tests/cfmu/system.py",
                             units=[_unit(u, definitions) for u in sorted(units)],
                             enumerations=[Enumeration(e, tuple((i.name, int(i.value)) for i in items))
                                           for e, items in enums.items()])
    ssd = to_bytes(system, version)  # a DescriptionError (a ValueError) names what SSP cannot say

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, part = tempfile.mkstemp(dir=path.parent, suffix=".part")
    os.close(fd)
    with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        for fname, fmu in resources.items():
            z.write(fmu, f"resources/{fname}")
    os.replace(part, path)
    return path
