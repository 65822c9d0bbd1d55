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
``ssc:Integer``). The SSD is checked against its version's schema (fmpy's SSP 1.0 XSDs,
``orchestrator/schema/ssp2``; dobsim.orchestrator._xml.schema_problems) before the archive is written.
"""
from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from lxml import etree

from dobsim.orchestrator._xml import schema_problems
from dobsim.ssp._writer import DOBSIM, NSMAP, SSC, SSD, SSV

__all__ = ["make_ssp"]

_SCHEMA = {"1.0": "SystemStructureDescription.xsd", "2.0": "ssp2/SystemStructureDescription.xsd"}
_FLOATS = ("Real", "Float64", "Float32")
_INTEGERS = ("Integer", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
_BASE_UNITS = (("kg", 0), ("m", 0), ("s", 0), ("A", 0), ("K", 0), ("mol", 0), ("cd", 0), ("rad", 0),
               ("factor", 1.0), ("offset", 0.0))


def _q(ns, tag):
    return f"{{{ns}}}{tag}"


def _shape(variable):
    """The FMI 3.0 array shape of a variable; () for a scalar (and every FMI 2.0 variable)."""
    return tuple(int(d.start) for d in getattr(variable, "dimensions", None) or ())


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
    if version == "1.0" and variable.type in _FLOATS:
        return "Real"
    if version == "1.0" and variable.type in _INTEGERS:
        return "Integer"
    return variable.type


def _scalar(value, variable):
    vtype = variable.type
    if vtype in _FLOATS:
        return repr(float(value))
    if vtype in _INTEGERS:
        return str(int(value))
    if vtype == "Enumeration":  # SSV 1.0 gives an enumeration value as the item's name
        names = {int(item.value): item.name for item in variable.declaredType.items}
        return value if isinstance(value, str) else names[int(value)]
    if vtype == "Boolean":
        return "true" if value else "false"
    return str(value)


def _fmt(value, variable):
    """The SSV value text; an array's values as one row-major list (SSP 2.0)."""
    shape = _shape(variable)
    if not shape:
        return _scalar(value, variable)
    values = np.asarray(value).ravel()
    if values.size != np.prod(shape):
        raise ValueError(f"{variable.name}: {values.size} values for an array of shape {shape}")
    return " ".join(_scalar(v, variable) for v in values)


def _dimensions(parent, variable):
    for n in _shape(variable):
        etree.SubElement(parent, _q(SSC, "Dimension"), size=str(n))


def _type_element(parent, variable, units, enums, version):
    """The ssc type of a connector, collecting the units and enumerations it refers to."""
    vtype = variable.type
    el = etree.SubElement(parent, _q(SSC, _ssp_type(variable, version)))
    if vtype in _FLOATS:
        unit = variable.unit or (variable.declaredType.unit if variable.declaredType else None)
        if unit:
            el.set("unit", unit)
            units.add(unit)
    elif vtype == "Enumeration":
        el.set("name", variable.declaredType.name)
        enums[variable.declaredType.name] = variable.declaredType.items
    return el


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
    if version not in _SCHEMA:
        raise ValueError(f"version {version!r}: expected one of {', '.join(_SCHEMA)}")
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
    connections = [tuple(c) for c in connections]
    wired = [(_split(a, models), _split(b, models)) for a, b, *_ in connections]
    for (a, b, *_), ((_, va, ia), (_, vb, ib)) in zip(connections, wired):
        shapes = () if ia else _shape(va), () if ib else _shape(vb)
        if shapes[0] != shapes[1]:
            raise ValueError(f"{a!r} -> {b!r}: shapes {shapes[0]} and {shapes[1]} differ "
                             "(name one element as 'comp.var[i]')")
    bound = {}
    for ref, value in (parameters or {}).items():
        comp, variable, index = _split(ref, models)
        if index:
            raise ValueError(f"{ref!r}: bind the whole array {variable.name} (a row-major value list)")
        if variable.causality not in ("parameter", "input"):  # an input's binding is its start value
            raise ValueError(f"{ref!r}: only parameters and inputs can be bound (causality is {variable.causality!r})")
        bound.setdefault(comp, []).append((variable, value))

    units, enums = set(), {}
    root = etree.Element(_q(SSD, "SystemStructureDescription"), nsmap=NSMAP, version=version, name=path.stem,
                         generationTool="dobsim tests/cfmu/system.py")
    system = etree.SubElement(root, _q(SSD, "System"), name=path.stem)
    elements = etree.SubElement(system, _q(SSD, "Elements"))
    for name, model in models.items():
        comp = etree.SubElement(elements, _q(SSD, "Component"), name=name, type="application/x-fmu-sharedlibrary",
                                source=f"resources/{model['fmu'].name}")
        declared = {v.name for (c, v, _), _ in wired if c == name} | {v.name for _, (c, v, _) in wired if c == name}
        declared |= {v.name for v, _ in bound.get(name, ())}
        connectors = etree.SubElement(comp, _q(SSD, "Connectors"))
        for v in model["md"].modelVariables:
            # libcosim (libcosimpy 0.0.6) aborts on any ssc:Enumeration connector: an
            # Enumeration output is declared only when connected
            if v.name in declared or (v.causality == "output" and v.type != "Enumeration"):
                if _shape(v) and version == "1.0":
                    raise ValueError(f"{name}.{v.name}: an FMI 3.0 array; SSP 1.0 has no array connectors "
                                     "(version='2.0')")
                con = etree.SubElement(connectors, _q(SSD, "Connector"), name=v.name, kind=v.causality)
                _type_element(con, v, units, enums, version)
                _dimensions(con, v)
        if name in bound:
            pbs = etree.SubElement(comp, _q(SSD, "ParameterBindings"))
            values = etree.SubElement(etree.SubElement(pbs, _q(SSD, "ParameterBinding")), _q(SSD, "ParameterValues"))
            ps = etree.SubElement(values, _q(SSV, "ParameterSet"), version=version, name=f"{name} parameters",
                                  nsmap={"ssv": SSV})
            params = etree.SubElement(ps, _q(SSV, "Parameters"))
            for v, value in bound[name]:
                p = etree.SubElement(params, _q(SSV, "Parameter"), name=v.name)
                el = etree.SubElement(p, _q(SSV, _ssp_type(v, version)), value=_fmt(value, v))
                if v.type == "Enumeration":
                    el.set("name", v.declaredType.name)
                _dimensions(p, v)
    if wired:
        cons = etree.SubElement(system, _q(SSD, "Connections"))
        for ((a, va, ia), (b, vb, ib)), (_, _, *transform) in zip(wired, connections):
            con = etree.SubElement(cons, _q(SSD, "Connection"), startElement=a, startConnector=va.name,
                                   endElement=b, endConnector=vb.name)
            for attr, index in (("startIndices", ia), ("endIndices", ib)):
                if index:
                    con.set(attr, " ".join(map(str, index)))
            if transform:
                factor, offset = transform
                etree.SubElement(con, _q(SSC, "LinearTransformation"), factor=repr(float(factor)),
                                 offset=repr(float(offset)))
    if enums:
        el = etree.SubElement(root, _q(SSD, "Enumerations"))
        for ename, items in enums.items():
            e = etree.SubElement(el, _q(SSC, "Enumeration"), name=ename)
            for item in items:
                etree.SubElement(e, _q(SSC, "Item"), name=item.name, value=str(int(item.value)))
    if units:
        el = etree.SubElement(root, _q(SSD, "Units"))
        definitions = {u.name: u for m in models.values() for u in m["md"].unitDefinitions}
        for uname in sorted(units):
            u = etree.SubElement(el, _q(SSC, "Unit"), name=uname)
            base = definitions[uname].baseUnit if uname in definitions else None
            attrs = {}
            for k, neutral in _BASE_UNITS:
                value = getattr(base, k, neutral) if base is not None else neutral
                if value != neutral:
                    attrs[k] = repr(float(value)) if k in ("factor", "offset") else str(int(value))
            etree.SubElement(u, _q(SSC, "BaseUnit"), attrs)
    if stop is not None or step is not None or master is not None:
        exp = etree.SubElement(root, _q(SSD, "DefaultExperiment"))
        if stop is not None:
            exp.set("startTime", "0.0")
            exp.set("stopTime", repr(float(stop)))
        if step is not None or master is not None:
            ann = etree.SubElement(etree.SubElement(exp, _q(SSD, "Annotations")), _q(SSC, "Annotation"),
                                   type="org.dobsim.master")
            m = etree.SubElement(ann, _q(DOBSIM, "Master"), nsmap={"dobsim": DOBSIM})
            if master is not None:
                m.set("algorithm", master)
            if step is not None:
                m.set("step", repr(float(step)))
    problems = schema_problems(root, _SCHEMA[version])
    if problems:
        raise ValueError(f"{path.name}: the SSD written fails the SSP {version} schema: {problems[0]}")

    etree.indent(root, space="  ")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, part = tempfile.mkstemp(dir=path.parent, suffix=".part")
    os.close(fd)
    with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", etree.tostring(root, xml_declaration=True, encoding="UTF-8",
                                                         pretty_print=True))
        for fname, fmu in resources.items():
            z.write(fmu, f"resources/{fname}")
    os.replace(part, path)
    return path
