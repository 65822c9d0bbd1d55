"""Foxglove layouts: the one place dobsim writes a layout's panel JSON.

A layout is a list of plot panels, each a title and the signals it plots (``"comp.var"`` with a
legend label), stacked in a column (a balanced mosaic). :func:`system_panels` gives one panel
per component of a :class:`dobsim.System` with its recorded outputs; :func:`layout` turns panels
into the document Foxglove imports (the MCAP topics are ``/comp`` with the variable as field,
``/comp."var"``); the paper layouts (``ssp/<paper>/*.foxglove.json``) are written by the same
function from their own panels.
"""
from __future__ import annotations

import json
from pathlib import Path

__all__ = ["panel", "layout", "system_panels", "to_text", "write_layout"]

_RECORDED = ("Real", "Integer", "Boolean", "Enumeration")  # the numeric columns of results.mcap


def panel(title: str, signals) -> dict:
    """One Foxglove plot panel.

    Parameters
    ----------
    title : str
        The panel's title.
    signals : iterable of (str, str)
        ``("component.variable", legend label)`` of each plotted signal.

    Returns
    -------
    dict
        The panel's configuration.
    """
    paths = []
    for signal, label in signals:
        comp, _, var = signal.partition(".")
        paths.append({"value": f'/{comp}."{var}"', "enabled": True, "timestampMethod": "receiveTime", "label": label})
    return {"title": title, "paths": paths, "showXAxisLabels": True, "showYAxisLabels": True, "showLegend": True,
            "legendDisplay": "floating", "showPlotValuesInLegend": False, "isSynced": True, "xAxisVal": "timestamp",
            "sidebarDimension": 240}


def _mosaic(ids):
    if len(ids) == 1:
        return ids[0]
    half = len(ids) // 2
    return {"direction": "column", "first": _mosaic(ids[:half]), "second": _mosaic(ids[half:]),
            "splitPercentage": 100.0 * half / len(ids)}


def layout(panels) -> dict:
    """The Foxglove layout document of plot panels, stacked in one column.

    Parameters
    ----------
    panels : sequence of (str, iterable of (str, str))
        ``(title, signals)`` of each panel, as :func:`panel` takes them.

    Returns
    -------
    dict
        ``configById`` (``Plot!0`` ...), ``layout`` (the mosaic) and Foxglove's empty defaults.

    Raises
    ------
    ValueError
        No panels.
    """
    panels = list(panels)
    if not panels:
        raise ValueError("a layout needs at least one panel (no component records an output)")
    config = {f"Plot!{i}": panel(title, signals) for i, (title, signals) in enumerate(panels)}
    return {"configById": config, "globalVariables": {}, "userNodes": {}, "playbackConfig": {"speed": 1.0},
            "layout": _mosaic(list(config))}


def system_panels(system) -> list:
    """One panel per component of a System: its recorded outputs (array elements one by one).

    Parameters
    ----------
    system : dobsim.System
        The system.

    Returns
    -------
    list of (str, list of (str, str))
        ``(title, signals)`` per component that has a numeric output.
    """
    panels = []
    for name, part in system.components.items():
        signals = [(f"{name}.{v.name}", v.name) for v in part.fmu.variables
                   if v.causality == "output" and v.type in _RECORDED]
        if signals:
            units = sorted({v.unit for v in part.fmu.outputs if v.unit})
            panels.append((f"{name} ({part.path.name})" + (f" [{', '.join(units)}]" if units else ""), signals))
    return panels


def to_text(doc: dict) -> str:
    """A layout document as its file text (one-space indent, ASCII escapes, final newline).

    Parameters
    ----------
    doc : dict
        What :func:`layout` returns.

    Returns
    -------
    str
        The JSON text.
    """
    return json.dumps(doc, indent=1) + "\n"


def write_layout(system, out, extra=()) -> Path:
    """Write a system's layout: one panel per component, then ``extra`` panels.

    Parameters
    ----------
    system : dobsim.System
        The system (``dobsim.System.read(path)`` of a file).
    out : str or pathlib.Path
        The .json file to write.
    extra : sequence of (str, iterable of (str, str)), optional
        More panels, as :func:`layout` takes them.

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(to_text(layout([*system_panels(system), *extra])), encoding="utf-8")
    return out
