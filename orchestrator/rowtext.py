"""Recorded rows as text: each value formatted once (:func:`row_text`), then copied into the CSV
lines (:func:`csv_rows`) and the JSON messages (:func:`json_messages`, the text ``json.dumps``
gives), and the MCAP Message records that carry them.

A Real's text is the shortest that reads back (``repr``), in both files. Writing the results was
as costly as stepping a 7-component system, so the compiled ``orchestrator._rowtext`` (built at
install, optional) does it, its numbers by the Ryu algorithm (``orchestrator/_ryu.h``, about ten
times CPython's speed, without the GIL: a writer thread overlaps the stepping thread); the
``_reference_*`` functions here are the plain-Python definition of the same output, used where
the extension is not built and for String fields, and tested byte for byte against it.
"""
from __future__ import annotations

import base64
import json
import struct
from dataclasses import dataclass

import numpy as np

try:
    from dobsim.orchestrator import _rowtext
except ImportError:  # no C compiler at install: the reference path
    _rowtext = None


def _ryu_tables():
    """Ryu's tables (orchestrator/_ryu.h), exact: 5**i and 2**j // 5**i + 1 at 125 bits, as two
    little-endian uint64 each (d2s_full_table.h of the reference implementation)."""
    def packed(values):
        return b"".join((v & (2**64 - 1)).to_bytes(8, "little") + (v >> 64).to_bytes(8, "little") for v in values)

    pow5, inv = [], []
    for i in range(342):
        p = 5 ** i
        bits = p.bit_length()
        if i < 326:
            pow5.append(p >> (bits - 125) if bits > 125 else p << (125 - bits))
        inv.append((1 << (bits - 1 + 125)) // p + 1)
    return packed(pow5), packed(inv)


RYU = _rowtext is not None and _rowtext.set_tables(*_ryu_tables())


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
        object.__setattr__(self, "_codes", codes_of(self.kinds))
        object.__setattr__(self, "_format", "%s".join(p.replace("%", "%%") for p in parts))


def codes_of(types):
    """The row text's code of each numeric column: b"R" Real, b"B" Boolean, b"I" an integer kind.

    Parameters
    ----------
    types : sequence of str
        The kind of each numeric column ("Real", "Integer", "Enumeration", "Boolean").

    Returns
    -------
    bytes
    """
    return b"".join(b"R" if k == "Real" else b"B" if k == "Boolean" else b"I" for k in types)


class RowText:
    """The text of every value of a block of rows, made once for every file that shows it.

    Column 0 of a row is its time, then the numeric columns. Made by :func:`row_text`; the compiled
    path keeps one bytes object and the end of each value's text in it, the reference path a list
    of str per row (:attr:`cells`).
    """

    def __init__(self, n, m1, text=None, ends=None, cells=None):
        self.n, self.m1, self.text, self.ends, self.cells = n, m1, text, ends, cells

    def rows(self):
        """Every row's value texts (list of list of str)."""
        if self.cells is None:
            ends = np.frombuffer(self.ends, dtype=np.int64).tolist()
            starts = [0] + ends[:-1]
            flat = [self.text[a:b].decode() for a, b in zip(starts, ends)]
            self.cells = [flat[i:i + self.m1] for i in range(0, len(flat), self.m1)]
        return self.cells


def row_text(times, data, codes):
    """Every value of a block as text: a Real as ``repr`` (``nan``, ``inf``, ``-inf``), an integer kind
    as its digits, a Boolean as 1 or 0.

    Parameters
    ----------
    times : array_like, shape (n,)
        Simulation times [s].
    data : array_like, shape (n, m)
        The numeric columns.
    codes : bytes, length m
        Per column b"R", b"I" or b"B" (:func:`codes_of`).

    Returns
    -------
    RowText
    """
    times = np.ascontiguousarray(times, dtype=np.float64)
    data = np.ascontiguousarray(data, dtype=np.float64)
    n, m = data.shape
    if len(codes) != m:
        raise ValueError(f"row_text: {len(codes)} codes for {m} columns")
    if _rowtext is None:
        return RowText(n, m + 1, cells=_reference_row_text(times, data, codes))
    text, ends = _rowtext.row_text(times, data, m, codes)
    return RowText(n, m + 1, text, ends)


def _reference_row_text(times, data, codes):
    cols = [_texts(times, "R")] + [_texts(data[:, j], chr(c)) for j, c in enumerate(codes)]
    return [list(row) for row in zip(*cols)]


def _texts(values, code):
    if code == "B":
        return ["1" if v else "0" for v in (values != 0).tolist()]
    if code != "R":
        return list(map(str, values.astype(np.int64).tolist()))
    return [repr(v) for v in values.tolist()]  # nan, inf, -inf as CSV writes them


def csv_rows(text):
    """CSV lines of a block: ``t,v1,...,vm``, one per row.

    Parameters
    ----------
    text : RowText
        The block's text.

    Returns
    -------
    bytes
    """
    if text.cells is not None or _rowtext is None:
        return _reference_csv_rows(text)
    return _rowtext.csv_text(text.text, text.ends, text.m1)


def _reference_csv_rows(text):
    return "".join(",".join(row) + "\n" for row in text.rows()).encode()


_JSON_SPECIAL = {"nan": "NaN", "inf": "Infinity", "-inf": "-Infinity"}


class Messages:
    """n messages in one buffer, what the MCAP writer takes (no bytes object per message):
    message i is ``payload[ends[i]:ends[i + 1]]``.

    Parameters
    ----------
    payload : bytes
        The messages, one after the other.
    ends : numpy.ndarray of int64, shape (n + 1,)
        Where each message begins in ``payload``, and where the last ends.
    """

    __slots__ = ("payload", "ends")

    def __init__(self, payload, ends):
        self.payload, self.ends = payload, ends

    @classmethod
    def of(cls, messages):
        """From a list of bytes."""
        ends = np.zeros(len(messages) + 1, np.int64)
        np.cumsum(np.fromiter(map(len, messages), np.int64, len(messages)), out=ends[1:])
        return cls(b"".join(messages), ends)

    def __len__(self):
        return len(self.ends) - 1

    def sizes(self):
        """Each message's length in bytes, shape (n,)."""
        return np.diff(self.ends)

    def rows(self, start, stop):
        """Messages start to stop - 1 (the same payload)."""
        return Messages(self.payload, self.ends[start:stop + 1])

    def tolist(self):
        """The messages as a list of bytes."""
        e = self.ends.tolist()
        return [self.payload[a:b] for a, b in zip(e, e[1:])]


def json_messages(text, strings, layout, joined=False):
    """One JSON message per row, byte for byte what ``json.dumps`` writes.

    Parameters
    ----------
    text : RowText
        The block's text (the ``time`` field and the numeric columns).
    strings : dict of str to sequence of str
        The String columns (each of length n).
    layout : MessageLayout
        The message's fields.
    joined : bool, optional
        Return them as one :class:`Messages` buffer.

    Returns
    -------
    list of bytes, length n, or Messages
    """
    if text.cells is not None or _rowtext is None or any(k in ("String", "Binary", "Int64") for k in layout.kinds):
        out = _reference_json_messages(text, strings, layout)
        return Messages.of(out) if joined else out
    out = _rowtext.json_text(text.text, text.ends, text.m1, layout._parts, layout._codes, tuple(layout.keys), joined)
    return Messages(out[0], np.frombuffer(out[1], np.int64)) if joined else out


def _json_values(values, kind):
    """The JSON text of the values of an object column (String, Binary, Int64)."""
    if kind == "String":
        return list(map(json.dumps, values))
    if kind == "Binary":
        return ['"' + base64.b64encode(v).decode() + '"' for v in values]
    return [str(v) if -2**53 <= v <= 2**53 else f'"{v}"' for v in values]


def _reference_json_messages(text, strings, layout):
    rows = text.rows()
    special = _JSON_SPECIAL.get
    cols = [[special(r[0], r[0]) for r in rows]]
    for kind, key in zip(layout.kinds, layout.keys):
        if kind in ("String", "Binary", "Int64"):
            cols.append(_json_values(strings[key], kind))
        elif kind == "Boolean":
            cols.append(["false" if r[key + 1] == "0" else "true" for r in rows])
        elif kind == "Real":
            cols.append([special(r[key + 1], r[key + 1]) for r in rows])
        else:
            cols.append([r[key + 1] for r in rows])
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
    messages : sequence of Messages or of list of bytes
        Per channel, its n payloads.

    Returns
    -------
    bytes
        Each record: opcode 0x05, record length (u64), channel id (u16), sequence (u32), log
        time and publish time (u64), payload; little-endian.
    """
    log_times = np.ascontiguousarray(log_times, dtype="<u8")
    sequences = np.ascontiguousarray(sequences, dtype="<u8")
    messages = [m if isinstance(m, Messages) else Messages.of(m) for m in messages]
    if _rowtext is None:
        return _reference_mcap_messages(log_times, sequences, channel_ids, [m.tolist() for m in messages])
    return _rowtext.mcap_messages(log_times.tobytes(), sequences.tobytes(), tuple(channel_ids),
                                  tuple(m.payload for m in messages),
                                  tuple(np.ascontiguousarray(m.ends, np.int64) for m in messages))


def _reference_mcap_messages(log_times, sequences, channel_ids, messages):
    parts = []
    for i, (t, seq) in enumerate(zip(log_times.tolist(), sequences.tolist())):
        for cid, data in zip(channel_ids, messages):
            parts.append(_MESSAGE.pack(0x05, len(data[i]) + 22, cid, seq & 0xFFFFFFFF, t, t))
            parts.append(data[i])
    return b"".join(parts)
