"""Write a plain SSP 1.0 archive around any FMUs, as a third-party tool would.

    from cfmu.system import make_ssp
    make_ssp(tmp_path / "loop.ssp", {"gain": fmus["Gain"], "lag": fmus["Lag"]},
             [("gain.y", "lag.u"), ("lag.y", "gain.u")], {"gain.k": -1.0}, stop=5.0)

Connectors are typed from each FMU's modelDescription (fmpy.read_model_description; an FMI
3.0 FMU's Float64 / Int32 scalars as Real / Integer). The SSD is checked against fmpy's SSP 1.0
schema before the archive is written.
"""
from __future__ import annotations

import copy
import os
import tempfile
import zipfile
from pathlib import Path

from fmpy import read_model_description
from fmpy.ssp.ssd import validate_tree
from lxml import etree

from ssp._writer import DOBSIM, NSMAP, SSC, SSD, SSV

__all__ = ["make_ssp"]

_BASE_UNITS = (("kg", 0), ("m", 0), ("s", 0), ("A", 0), ("K", 0), ("mol", 0), ("cd", 0), ("rad", 0),
               ("factor", 1.0), ("offset", 0.0))


def _q(ns, tag):
    return f"{{{ns}}}{tag}"


def _split(ref, models):
    """'comp.var' -> (comp, variable); a clear ValueError naming what is missing."""
    comp, dot, var = ref.partition(".")
    if not dot or comp not in models:
        raise ValueError(f"{ref!r}: expected 'component.variable' with a component among {sorted(models)}")
    variable = models[comp]["vars"].get(var)
    array = models[comp]["vars"].get(var.partition("[")[0]) if var.endswith("]") else None
    if variable is None and getattr(array, "dimensions", None):  # an FMI 3.0 array element, 'q[2]'
        if var not in models[comp]["elements"]:
            element = copy.copy(array)
            element.name = var
            models[comp]["elements"][var] = element
        variable = models[comp]["elements"][var]
    if variable is None:
        raise ValueError(f"{ref!r}: {models[comp]['fmu'].name} has no variable {var!r}")
    return comp, variable


# FMI 3.0 scalar types as SSP 1.0 connector / parameter types
_SSC_TYPES = {"Float64": "Real", "Int32": "Integer"}


def _ssc_type(variable):
    return _SSC_TYPES.get(variable.type, variable.type)


def _fmt(value, variable):
    vtype = _ssc_type(variable)
    if vtype == "Real":
        return repr(float(value))
    if vtype == "Integer":
        return str(int(value))
    if vtype == "Enumeration":  # SSV 1.0 gives an enumeration value as the item's name
        names = {int(item.value): item.name for item in variable.declaredType.items}
        return value if isinstance(value, str) else names[int(value)]
    if vtype == "Boolean":
        return "true" if value else "false"
    return str(value)


def _type_element(parent, variable, units, enums):
    """The ssc type of a connector, collecting the units and enumerations it refers to."""
    vtype = _ssc_type(variable)
    el = etree.SubElement(parent, _q(SSC, vtype))
    if vtype == "Real":
        unit = variable.unit or (variable.declaredType.unit if variable.declaredType else None)
        if unit:
            el.set("unit", unit)
            units.add(unit)
    elif vtype == "Enumeration":
        el.set("name", variable.declaredType.name)
        enums[variable.declaredType.name] = variable.declaredType.items
    return el


def make_ssp(path, components, connections=(), parameters=None, stop=None, step=None, master=None) -> Path:
    """Write an SSP 1.0 archive: ``SystemStructure.ssd`` plus the FMUs under ``resources/``.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` file to write (its stem names the system).
    components : dict[str, path-like]
        {component name: FMU file}; one FMU may serve several components.
    connections : iterable of (str, str)
        ("source.output", "sink.input") pairs (an FMI 3.0 array element as "sink.q[2]", a
        connector of its own). Declared connectors are every output (but an
        Enumeration output only when connected), every connected input and every bound
        parameter (an input left open is not declared: FMPy's SSP runner would feed a declared
        open input 0 instead of its start value).
    parameters : dict[str, value], optional
        {"component.parameter": value}, written as an inline ssv:ParameterSet per component,
        typed from the variable (Real, Integer, Boolean, String, Enumeration).
    stop : float, optional
        DefaultExperiment stopTime (startTime 0) [s].
    step, master : float, str, optional
        Communication step [s] and master algorithm for dobsim's ``org.dobsim.master``
        annotation. With neither, no annotation is written: a plain third-party SSP.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        An unknown component or variable, a binding to a non-parameter, or two different
        FMU files with the same file name.
    """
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
        models[name] = {"fmu": fmu, "md": md, "vars": {v.name: v for v in md.modelVariables}, "elements": {}}
    wired = [(_split(a, models), _split(b, models)) for a, b in connections]
    bound = {}
    for ref, value in (parameters or {}).items():
        comp, variable = _split(ref, models)
        if variable.causality not in ("parameter", "input"):  # an input's binding is its start value
            raise ValueError(f"{ref!r}: only parameters and inputs can be bound (causality is {variable.causality!r})")
        bound.setdefault(comp, []).append((variable, value))

    units, enums = set(), {}
    root = etree.Element(_q(SSD, "SystemStructureDescription"), nsmap=NSMAP, version="1.0", name=path.stem,
                         generationTool="dobsim tests/cfmu/system.py")
    system = etree.SubElement(root, _q(SSD, "System"), name=path.stem)
    elements = etree.SubElement(system, _q(SSD, "Elements"))
    for name, model in models.items():
        comp = etree.SubElement(elements, _q(SSD, "Component"), name=name, type="application/x-fmu-sharedlibrary",
                                source=f"resources/{model['fmu'].name}")
        declared = {v.name for (c, v), _ in wired if c == name} | {v.name for _, (c, v) in wired if c == name}
        declared |= {v.name for v, _ in bound.get(name, ())}
        connectors = etree.SubElement(comp, _q(SSD, "Connectors"))
        for v in [*model["md"].modelVariables, *model["elements"].values()]:
            # libcosim (libcosimpy 0.0.6) aborts on any ssc:Enumeration connector: an
            # Enumeration output is declared only when connected
            if v.name in declared or (v.causality == "output" and v.type != "Enumeration"):
                con = etree.SubElement(connectors, _q(SSD, "Connector"), name=v.name, kind=v.causality)
                _type_element(con, v, units, enums)
        if name in bound:
            pbs = etree.SubElement(comp, _q(SSD, "ParameterBindings"))
            values = etree.SubElement(etree.SubElement(pbs, _q(SSD, "ParameterBinding")), _q(SSD, "ParameterValues"))
            ps = etree.SubElement(values, _q(SSV, "ParameterSet"), version="1.0", name=f"{name} parameters",
                                  nsmap={"ssv": SSV})
            params = etree.SubElement(ps, _q(SSV, "Parameters"))
            for v, value in bound[name]:
                p = etree.SubElement(params, _q(SSV, "Parameter"), name=v.name)
                el = etree.SubElement(p, _q(SSV, _ssc_type(v)), value=_fmt(value, v))
                if v.type == "Enumeration":
                    el.set("name", v.declaredType.name)
    if wired:
        cons = etree.SubElement(system, _q(SSD, "Connections"))
        for (a, va), (b, vb) in wired:
            etree.SubElement(cons, _q(SSD, "Connection"), startElement=a, startConnector=va.name,
                             endElement=b, endConnector=vb.name)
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
    validate_tree(root, "SystemStructureDescription.xsd")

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
