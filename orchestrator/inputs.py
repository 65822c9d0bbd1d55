"""Inputs driven from a table (``dobsim run --input FILE.csv``, ``simulate(input=...)``).

The table has a time column and one column per driven input, named ``component.variable`` (a
system of one FMU: ``variable`` too). Before each step at t_k a driven input gets the table's
value at t_k as FMPy's ``simulate_fmu(input=...)`` computes it (``fmpy.simulation.Input``):
a continuous Real (Float32/Float64 whose variability is not discrete or tunable) is interpolated
linearly, every other input takes the previous sample (the value of the last row at or before
t_k); before the first row the first value holds, after the last row the last one. Two rows with
the same time are an event: at a step at that time the value after it is taken, in
initialisation the value before it. Only inputs that no connection feeds can be driven.
"""
from __future__ import annotations

import csv
from math import isclose
from pathlib import Path

import numpy as np

from dobsim.orchestrator.problems import SSPError


def read_table(source):
    """(times, {column: values}) of a CSV file or a structured array whose first field is time.

    Parameters
    ----------
    source : str, pathlib.Path or numpy structured array
        A CSV file with a header line (``time`` first, then the input names) and one row per
        time; Boolean cells may be ``true``/``false``. Or an array like FMPy's ``input=``.

    Returns
    -------
    (numpy.ndarray, dict)
        The times [s] (float64, non-decreasing) and each column's values (float64).

    Raises
    ------
    SSPError
        The file cannot be read or is not such a table (names the file, line and column).
    """
    if isinstance(source, np.ndarray) and source.dtype.names:
        names = source.dtype.names
        times = np.asarray(source[names[0]], dtype=float)
        columns = {n: np.asarray(source[n], dtype=float) for n in names[1:]}
        label = "input"
    else:
        label = str(source)
        try:
            with open(Path(source), newline="") as f:
                rows = [r for r in csv.reader(f) if r]
        except (OSError, UnicodeDecodeError, csv.Error) as err:
            raise SSPError(f"{label}: cannot read the input table: {getattr(err, 'strerror', None) or err}") from None
        if not rows or rows[0][0].strip().lower() != "time" or len(rows[0]) < 2:
            raise SSPError(f"{label}: expected a header line 'time,<component.variable>,...' (a CSV input table)")
        header = [h.strip() for h in rows[0]]
        data = np.empty((len(rows) - 1, len(header)))
        for i, row in enumerate(rows[1:]):
            if len(row) != len(header):
                raise SSPError(f"{label}, line {i + 2}: {len(row)} fields, expected {len(header)} as in the header")
            for j, cell in enumerate(row):
                text = cell.strip().lower()
                try:
                    data[i, j] = {"true": 1.0, "false": 0.0}[text] if text in ("true", "false") else float(text)
                except ValueError:
                    raise SSPError(f"{label}, line {i + 2}, column {header[j]}: {cell!r} is not a number") from None
        times = data[:, 0]
        columns = {n: data[:, j] for j, n in enumerate(header) if j}
    if not len(times):
        raise SSPError(f"{label}: the input table has no rows")
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
        raise SSPError(f"{label}: the time column must be finite and non-decreasing")
    return times, columns


def drive(system, source):
    """The inputs of ``system`` that a table drives: {component: [(Variable, values)]} and the times.

    Parameters
    ----------
    system : orchestrator.system.System
        The system; every column must name one of its unconnected inputs.
    source : str, pathlib.Path or numpy structured array
        The table (:func:`read_table`).

    Returns
    -------
    (numpy.ndarray, dict)
        The times [s] and ``{component: [(Variable, float64 values), ...]}``.

    Raises
    ------
    SSPError
        A column names no input of the system, a connected input, a String input, or a value
        the input cannot take (an Integer that is not integral).
    """
    times, columns = read_table(source)
    label = "input" if isinstance(source, np.ndarray) else str(source)
    only = next(iter(system.components)) if len(system.components) == 1 else None
    out = {}
    for key, values in columns.items():
        cname, _, vname = key.partition(".")
        if only is not None and (cname != only or not vname):
            cname, vname = only, key
        comp = system.components.get(cname)
        var = comp.fmu.by_name.get(vname) if comp is not None else None
        if var is None:
            inputs = [f"{n}.{v.name}" for n, v in system.unconnected_inputs()]
            raise SSPError(f"{label}: column {key!r} names no input of the system "
                           f"(unconnected inputs: {', '.join(inputs) or 'none'})")
        if var.causality != "input":
            raise SSPError(f"{label}: column {key!r}: {cname}.{vname} is not an input (causality=\"{var.causality}\")")
        wire = system.wire_into(cname, vname)
        if wire is not None:
            raise SSPError(f"{label}: column {key!r}: input {cname}.{vname} is connected ({wire}); "
                           "a file drives unconnected inputs only")
        if var.type == "String":
            raise SSPError(f"{label}: column {key!r}: String inputs cannot be driven from a table")
        if var.type == "Clock":  # its ticks come from its interval or a clock connection (orchestrator/clocks.py)
            raise SSPError(f"{label}: column {key!r}: {cname}.{vname} is an input Clock, which a table cannot drive")
        if var.type in ("Integer", "Enumeration", "Boolean") and np.any(values != np.round(values)):
            raise SSPError(f"{label}: column {key!r}: {var.type} input {cname}.{vname} needs whole numbers")
        out.setdefault(cname, []).append((var, values))
    return times, out


def continuous(var):
    """True when FMPy interpolates ``var`` linearly (a Real whose variability is not discrete/tunable).

    Parameters
    ----------
    var : orchestrator.fmumodel.Variable

    Returns
    -------
    bool
    """
    return var.type == "Real" and var.variability not in ("discrete", "tunable")


def value_at(time, t, table, discrete, after_event):
    """The table's values at ``time`` (FMPy's ``Input.interpolate``).

    Parameters
    ----------
    time : float
        The time [s].
    t : numpy.ndarray
        The table's times, non-decreasing.
    table : numpy.ndarray, shape (n_columns, len(t))
        The values.
    discrete : bool
        The previous sample (else linear interpolation).
    after_event : bool
        At two rows with the same time, take the later one.

    Returns
    -------
    numpy.ndarray, shape (n_columns,)
    """
    if t.size < 2:
        return table[:, 0]
    i0 = int(np.searchsorted(t, time))
    if i0 == 0:
        return table[:, 0]
    if i0 == len(t):
        return table[:, -1]
    if discrete:
        i = i0 - 1
        if after_event:
            while i + 1 < t.size and (t[i + 1] < time or isclose(time, t[i + 1])):
                i += 1
        return table[:, i]
    if isclose(time, t[i0]) and i0 < len(t) - 1 and isclose(t[i0], t[i0 + 1]):  # an event
        if after_event:
            while i0 < len(t) - 1 and isclose(t[i0], t[i0 + 1]):
                i0 += 1
        return table[:, i0]
    t0, t1 = t[i0 - 1], t[i0]
    w0 = (t1 - time) / (t1 - t0)
    return w0 * table[:, i0 - 1] + (1 - w0) * table[:, i0]
