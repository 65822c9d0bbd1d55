"""What an FMU or a system declares, as plain data and as text (``dobsim info``).

:func:`fmu_info` keeps every attribute of the modelDescription.xml as written (strings, so
the JSON form loses nothing): the root's, the interfaces' (CoSimulation, ModelExchange: their
capability flags), DefaultExperiment's, and each variable's (FMI 2.0: the ScalarVariable's
attributes merged with its type element's, ``type`` the element's name; FMI 3.0: the variable
element's), with FMI 3.0 ``dimensions`` (each Dimension's attributes) and the resolved
``shape`` (a dimension given by a structural parameter takes its start value), and an
Enumeration's ``items``. :func:`system_info` is :meth:`dobsim.System.describe` of an archive.
"""
from __future__ import annotations

from pathlib import Path

from dobsim.orchestrator._xml import local
from dobsim.orchestrator.problems import SSPError

__all__ = ["fmu_info", "system_info", "info", "text"]

_TYPES2 = ("Real", "Integer", "Boolean", "String", "Enumeration")


def _items(root):
    """{declared type name: [item attributes]} of the Enumeration types."""
    out = {}
    for t in root.iterfind("TypeDefinitions/*"):
        enum = t if local(t) == "EnumerationType" else t.find("Enumeration")
        if enum is not None:
            out[t.get("name")] = [dict(i.attrib) for i in enum.iterfind("Item")]
    return out


def fmu_info(path) -> dict:
    """Everything an FMU's modelDescription.xml declares that ``dobsim info`` shows.

    Parameters
    ----------
    path : str or pathlib.Path
        The .fmu file.

    Returns
    -------
    dict
        ``kind`` "fmu", ``file``, ``attributes`` (the root's), ``interfaces`` ({CoSimulation,
        ModelExchange, ScheduledExecution: attributes}), ``default_experiment``, ``units``
        (names), ``variables`` (one dict each, attributes as written plus ``type``, FMI 3.0
        ``dimensions`` / ``shape``, Enumeration ``items``).

    Raises
    ------
    SSPError
        Not a readable FMU (the problem named).
    """
    from dobsim.orchestrator.fmumodel import read_fmu, read_model_description
    root, problems = read_model_description(path)
    if root is None:
        raise SSPError(str(problems[0]), problems)
    items = _items(root)
    model, _ = read_fmu(path)
    shapes = {}
    if model is not None:
        for v in model.variables:
            if v.array:
                shapes[v.array] = list(v.shape)
    variables = []
    for el in root.iterfind("ModelVariables/*"):
        if root.get("fmiVersion") == "2.0":
            typ = next((c for c in el if isinstance(c.tag, str) and local(c) in _TYPES2), None)
            var = {**el.attrib, **({} if typ is None else typ.attrib), "type": local(typ) if typ is not None else None}
        else:
            var = {**el.attrib, "type": local(el)}
            dims = [dict(d.attrib) for d in el.iterfind("Dimension")]
            if dims:
                var["dimensions"] = dims
                var["shape"] = shapes.get(el.get("name"))
        if var.get("declaredType") in items:
            var["items"] = items[var["declaredType"]]
        variables.append(var)
    interfaces = {local(el): dict(el.attrib) for el in root
                  if isinstance(el.tag, str) and local(el) in ("CoSimulation", "ModelExchange", "ScheduledExecution")}
    de = root.find("DefaultExperiment")
    return {"kind": "fmu", "file": str(path), "fmi_version": root.get("fmiVersion"), "attributes": dict(root.attrib),
            "interfaces": interfaces, "default_experiment": None if de is None else dict(de.attrib),
            "units": [u.get("name") for u in root.iterfind("UnitDefinitions/Unit")], "variables": variables}


def system_info(path) -> dict:
    """Components (with their FMU files), connections, parameter sets and experiment of a system.

    Parameters
    ----------
    path : str or pathlib.Path
        An .ssp archive or .ssd file.

    Returns
    -------
    dict
        :meth:`dobsim.System.describe` with ``kind`` "system" and ``file``.
    """
    from dobsim.orchestrator.compose import System
    return {"kind": "system", "file": str(path), **System.read(path).describe()}


def info(path) -> dict:
    """:func:`fmu_info` of an .fmu, else :func:`system_info`.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    dict
        As the function called returns it.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in (".fmu", ".ssp", ".ssd"):
        raise SSPError(f"{path}: expected an .fmu, an .ssp archive or an .ssd file")
    return fmu_info(path) if suffix == ".fmu" else system_info(path)


def _row(cells, widths):
    return "  ".join(str(c).ljust(w) for c, w in zip(cells, widths)).rstrip()


def text(data: dict) -> str:
    """The human-readable form of :func:`info`.

    Parameters
    ----------
    data : dict
        What :func:`info` returns.

    Returns
    -------
    str
        Lines for a terminal.
    """
    if data["kind"] == "system":
        exp = data["experiment"] or {}
        lines = [f"system {data['name']} (SSP {data['ssp_version']}): {data['file']}", "components:"]
        for c in data["components"]:
            params = ", ".join(f"{k}={v}" for k, v in c["parameters"].items())
            lines.append(f"  {c['name']}: {c['fmu']} (FMI {c['fmi_version']}) inputs {', '.join(c['inputs']) or '-'}; "
                         f"outputs {', '.join(c['outputs']) or '-'}" + (f"; parameters {params}" if params else ""))
        lines.append("connections:" + ("" if data["connections"] else " none"))
        lines += [f"  {c['text']}" + (f" (factor {c['factor']}, offset {c['offset']})"
                                      if c["factor"] is not None or c["offset"] is not None else "")
                  for c in data["connections"]]
        for name, values in data["parameter_sets"].items():
            lines.append(f"parameter set {name}: " + ", ".join(f"{k}={v}" for k, v in values.items()))
        lines.append("experiment: " + (", ".join(f"{k} {v}" for k, v in exp.items() if v not in (None, {}, []))
                                       or "none (run options or the FMUs' DefaultExperiment)"))
        return "\n".join(lines)
    a = data["attributes"]
    lines = [f"{a.get('modelName')} (FMI {data['fmi_version']}): {data['file']}"]
    for key in ("description", "generationTool", "generationDateAndTime", "guid", "instantiationToken"):
        if a.get(key):
            lines.append(f"  {key}: {a[key]}")
    for name, attrs in data["interfaces"].items():
        flags = ", ".join(f"{k}={v}" for k, v in attrs.items())
        lines.append(f"  {name}: {flags}")
    de = data["default_experiment"]
    lines.append("  DefaultExperiment: " + (", ".join(f"{k}={v}" for k, v in de.items()) if de else "none"))
    head = ["name", "vr", "causality", "variability", "initial", "type", "unit", "start", "min", "max", "description"]
    rows = []
    for v in data["variables"]:
        typ = v.get("type") or ""
        if v.get("shape") or v.get("dimensions"):
            typ += "[" + ",".join(map(str, v.get("shape") or [d.get("start", "?") for d in v["dimensions"]])) + "]"
        if v.get("items"):
            typ += " {" + ", ".join(f"{i.get('name')}={i.get('value')}" for i in v["items"]) + "}"
        rows.append([v.get("name"), v.get("valueReference"), v.get("causality", "local"), v.get("variability", ""),
                     v.get("initial", ""), typ, v.get("unit", ""),
                     v.get("start", ""), v.get("min", ""), v.get("max", ""), v.get("description", "")])
    widths = [max(len(str(r[i])) for r in [head, *rows]) for i in range(len(head))]
    lines += ["", _row(head, widths), *(_row(r, widths) for r in rows)]
    return "\n".join(lines)
