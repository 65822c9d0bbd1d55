"""Recorded rows as text: CSV rows (``%.17g``) and JSON messages (the text ``json.dumps`` gives).

Writing the results was as costly as stepping a 7-component system (every value is formatted
once per file), so the compiled ``orchestrator._rowtext`` (built at install, optional) does it;
the ``_reference_*`` functions here are the plain-Python definition of the same output, used
where the extension is not built and for String fields, and tested byte for byte against it.
"""
from __future__ import annotations

import io
import json
from dataclasses import dataclass

import numpy as np

try:
    from orchestrator import _rowtext
except ImportError:  # no C compiler at install: the reference path
    _rowtext = None


@dataclass(frozen=True)
class MessageLayout:
    """The fields of one JSON message: ``{"time": t, name: value, ...}``.

    Attributes
    ----------
    names : tuple of str
        Field names, in order.
    kinds : tuple of str
        "Real", "Integer", "Enumeration", "Boolean" or "String" per field.
    keys : tuple
        Per field the data column (int) or, for a String, the String column's name.
    """
    names: tuple
    kinds: tuple
    keys: tuple

    @classmethod
    def of(cls, fields):
        """The layout of a component's fields.

        Parameters
        ----------
        fields : list of (str, str, int or str)
            ``(name, kind, key)`` per field, as in :class:`~orchestrator.observers.Columns`.

        Returns
        -------
        MessageLayout
        """
        return cls(tuple(f[0] for f in fields), tuple(f[1] for f in fields), tuple(f[2] for f in fields))

    def __post_init__(self):
        parts = ['{"time": '] + [", " + json.dumps(v) + ": " for v in self.names] + ["}"]
        object.__setattr__(self, "_parts", tuple(p.encode() for p in parts))
        object.__setattr__(self, "_codes", b"".join(b"R" if k == "Real" else b"B" if k == "Boolean" else b"I"
                                                    for k in self.kinds))
        object.__setattr__(self, "_format", "%s".join(p.replace("%", "%%") for p in parts))


def _block(times, data):
    return np.ascontiguousarray(times, dtype=np.float64), np.ascontiguousarray(data, dtype=np.float64)


def csv_rows(times, data):
    """CSV text of rows: ``t,v1,...,vm`` with ``%.17g``, one line each.

    Parameters
    ----------
    times : array_like, shape (n,)
        Simulation times [s].
    data : array_like, shape (n, m)
        The numeric columns.

    Returns
    -------
    bytes
    """
    times, data = _block(times, data)
    if _rowtext is None:
        return _reference_csv_rows(times, data)
    return _rowtext.csv_rows(times, data, data.shape[1])


def _reference_csv_rows(times, data):
    text = io.StringIO()
    np.savetxt(text, np.column_stack([times, data]), delimiter=",", fmt="%.17g")
    return text.getvalue().encode()


def json_messages(times, data, strings, layout):
    """One JSON message per row, byte for byte what ``json.dumps`` writes.

    Parameters
    ----------
    times : array_like, shape (n,)
        Simulation times [s] (the ``time`` field).
    data : array_like, shape (n, m)
        The numeric columns.
    strings : dict of str to sequence of str
        The String columns (each of length n).
    layout : MessageLayout
        The message's fields.

    Returns
    -------
    list of bytes, length n
    """
    times, data = _block(times, data)
    if _rowtext is None or "String" in layout.kinds:
        return _reference_json_messages(times, data, strings, layout)
    return _rowtext.json_messages(times, data, data.shape[1], layout._parts, layout._codes, tuple(layout.keys))


def _json_values(values, kind):
    """The JSON text of each value of one column (list of str): floats by ``float.__repr__``
    (NaN, Infinity, -Infinity as json writes them), integers, true/false, JSON strings."""
    if kind == "String":
        return list(map(json.dumps, values))
    if kind == "Boolean":
        return ["true" if v else "false" for v in (values != 0).tolist()]
    if kind != "Real":
        return list(map(str, values.astype(np.int64).tolist()))
    text = list(map(float.__repr__, values.tolist()))
    for i in np.flatnonzero(~np.isfinite(values)).tolist():
        text[i] = json.dumps(float(values[i]))
    return text


def _reference_json_messages(times, data, strings, layout):
    cols = [_json_values(times, "Real")] + [
        _json_values(strings[key] if kind == "String" else data[:, key], kind)
        for kind, key in zip(layout.kinds, layout.keys)]
    return [(layout._format % row).encode() for row in zip(*cols)]
