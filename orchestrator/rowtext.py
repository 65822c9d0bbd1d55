"""Recorded rows as text: CSV rows (``%.17g``), JSON messages (the text ``json.dumps`` gives) and
the MCAP Message records that carry them.

Writing the results was as costly as stepping a 7-component system (every value is formatted
once per file), so the compiled ``orchestrator._rowtext`` (built at install, optional) does it,
with the GIL or, for a writer thread with a core of its own, without (``gil_free``);
the ``_reference_*`` functions here are the plain-Python definition of the same output, used
where the extension is not built and for String fields, and tested byte for byte against it.
"""
from __future__ import annotations

import base64
import io
import json
import struct
from dataclasses import dataclass

import numpy as np

try:
    from dobsim.orchestrator import _rowtext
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
        "Real", "Integer", "Enumeration", "Boolean", "String", "Binary" or "Int64" per field.
    keys : tuple
        Per field the data column (int) or, for String, Binary and Int64, the object column's name.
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


def csv_rows(times, data, gil_free=False):
    """CSV text of rows: ``t,v1,...,vm`` with ``%.17g``, one line each.

    Parameters
    ----------
    times : array_like, shape (n,)
        Simulation times [s].
    data : array_like, shape (n, m)
        The numeric columns.
    gil_free : bool, optional
        Format without holding the GIL (the same text, by the C library's printf; more CPU
        time, but a writer thread then overlaps the stepping thread).

    Returns
    -------
    bytes
    """
    times, data = _block(times, data)
    if _rowtext is None:
        return _reference_csv_rows(times, data)
    return _rowtext.csv_rows(times, data, data.shape[1], gil_free)


def _reference_csv_rows(times, data):
    text = io.StringIO()
    np.savetxt(text, np.column_stack([times, data]), delimiter=",", fmt="%.17g")
    return text.getvalue().encode()


def json_messages(times, data, strings, layout, gil_free=False):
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
    gil_free : bool, optional
        Format without holding the GIL (as in :func:`csv_rows`).

    Returns
    -------
    list of bytes, length n
    """
    times, data = _block(times, data)
    if _rowtext is None or any(k in ("String", "Binary", "Int64") for k in layout.kinds):
        return _reference_json_messages(times, data, strings, layout)
    return _rowtext.json_messages(times, data, data.shape[1], layout._parts, layout._codes, tuple(layout.keys),
                                  gil_free)


def _json_values(values, kind):
    """The JSON text of each value of one column (list of str): floats by ``float.__repr__``
    (NaN, Infinity, -Infinity as json writes them), integers, true/false, JSON strings."""
    if kind == "String":
        return list(map(json.dumps, values))
    if kind == "Binary":
        return ['"' + base64.b64encode(v).decode() + '"' for v in values]
    if kind == "Int64":
        return [str(v) if -2**53 <= v <= 2**53 else f'"{v}"' for v in values]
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
        _json_values(strings[key] if kind in ("String", "Binary", "Int64") else data[:, key], kind)
        for kind, key in zip(layout.kinds, layout.keys)]
    return [(layout._format % row).encode() for row in zip(*cols)]


_MESSAGE = struct.Struct("<BQHIQQ")  # opcode, record length, channel id, sequence, log time, publish time


def mcap_messages(log_times, sequences, channel_ids, messages):
    """The MCAP Message records of a block of rows, row by row and channel by channel.

    Parameters
    ----------
    log_times : numpy.ndarray of uint64, shape (n,)
        Log (and publish) time of row i [ns].
    sequences : numpy.ndarray of int, shape (n,)
        Sequence number of row i (written modulo 2**32).
    channel_ids : sequence of int
        The channels, in the order their messages follow each other within a row.
    messages : sequence of list of bytes
        Per channel, its n payloads.

    Returns
    -------
    bytes
        Each record: opcode 0x05, record length (u64), channel id (u16), sequence (u32), log
        time and publish time (u64), payload; little-endian.
    """
    log_times = np.ascontiguousarray(log_times, dtype="<u8")
    sequences = np.ascontiguousarray(sequences, dtype="<u8")
    if _rowtext is None:
        return _reference_mcap_messages(log_times, sequences, channel_ids, messages)
    return _rowtext.mcap_messages(log_times.tobytes(), sequences.tobytes(), tuple(channel_ids), tuple(messages))


def _reference_mcap_messages(log_times, sequences, channel_ids, messages):
    parts = []
    for i, (t, seq) in enumerate(zip(log_times.tolist(), sequences.tolist())):
        for cid, data in zip(channel_ids, messages):
            parts.append(_MESSAGE.pack(0x05, len(data[i]) + 22, cid, seq & 0xFFFFFFFF, t, t))
            parts.append(data[i])
    return b"".join(parts)
