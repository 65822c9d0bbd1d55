"""Simulation results in memory: time (K,), numeric data (K, n) and String columns, by name.

Numeric signals (Real, Integer, Enumeration, Boolean as 0/1) are float64 columns; String signals
are lists. Rows arrive in chunks from the run (:class:`orchestrator.observers.Recorder`) and are
joined on first access.
"""
from __future__ import annotations

import csv
import io
import struct
import warnings
from pathlib import Path

import numpy as np


class Result:
    """Recorded signals of one run.

    Parameters
    ----------
    names, units : sequence of str
        The numeric columns (``component.variable``) and their units.
    meta : dict
        The run's metadata.
    types : sequence of str, optional
        The numeric columns' types (default: Real).
    string_names : sequence of str, optional
        The object columns: String, Binary and 64-bit integer signals.
    string_types : sequence of str, optional
        Their kinds, "String", "Binary" (values are bytes) or "Int64" (Python ints; default: String).

    Attributes
    ----------
    names, units, types : list of str
        Every column ``component.variable``, its unit ('' when none) and FMI type: the numeric
        columns first, then the object columns (type "String", "Binary" or "Int64").
    numeric_names : list of str
        The numeric columns, those of :attr:`data` in order.
    strings : dict
        String column name -> list of values, one per row.
    meta : dict
        System, master, step, parameters, seeds and how the run ended.
    """

    def __init__(self, names, units, meta, types=None, string_names=(), string_types=None):
        self.numeric_names, self._units, self.meta = list(names), list(units), dict(meta)
        self._types = list(types) if types is not None else ["Real"] * len(self.numeric_names)
        self._index = {n: i for i, n in enumerate(self.numeric_names)}
        self.strings = {n: [] for n in string_names}
        self._string_types = list(string_types) if string_types else ["String"] * len(self.strings)
        self._chunks_t, self._chunks = [], []
        self._time, self._data = np.empty(0), np.empty((0, len(self.numeric_names)))
        self.snapshot = None

    @property
    def names(self):
        return self.numeric_names + list(self.strings)

    @property
    def units(self):
        return self._units + [""] * len(self.strings)

    @property
    def types(self):
        return self._types + self._string_types

    def to_pandas(self):
        """The rows as a pandas DataFrame: column ``time`` [s], then every signal (numbers as
        float64, Strings as text); ``frame.attrs["units"]`` maps each column to its unit.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd
        frame = pd.DataFrame({"time": self.time, **{n: self.data[:, i] for i, n in enumerate(self.numeric_names)},
                              **{n: list(v) for n, v in self.strings.items()}})
        frame.attrs["units"] = {"time": "s", **dict(zip(self.names, self.units))}
        return frame

    def add(self, times, data, strings=None):
        """Append rows: times (m,), data (m, n), strings {name: list of m values}.

        Parameters
        ----------
        times : array_like of float, shape (m,)
            Times of the rows [s].
        data : array_like of float, shape (m, n)
            The numeric columns, n = len(names).
        strings : dict, optional
            ``{String column name: list of m str}``.
        """
        if len(times):
            self._chunks_t.append(np.array(times, dtype=float))
            self._chunks.append(np.array(data, dtype=float).reshape(len(times), len(self.numeric_names)))
        for name, values in (strings or {}).items():
            self.strings[name].extend(values)

    def _join(self):
        if self._chunks:
            self._time = np.concatenate([self._time, *self._chunks_t])
            self._data = np.concatenate([self._data, *self._chunks])
            self._chunks_t, self._chunks = [], []

    @property
    def rows(self):
        return len(self._time) + sum(len(c) for c in self._chunks_t)

    @property
    def time(self):
        self._join()
        return self._time

    @property
    def data(self):
        self._join()
        return self._data

    def __getitem__(self, name):
        if name in self.strings:
            return self.strings[name]
        try:
            i = self._index[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}; recorded: {', '.join(self.names)}") from None
        return self.data[:, i]

    def __contains__(self, name):
        return name in self._index or name in self.strings

    def vector(self, name):
        """Columns name[1], name[2], ... stacked as (K, n).

        Parameters
        ----------
        name : str
            ``component.variable`` of an array variable (or of a scalar).

        Returns
        -------
        numpy.ndarray of float64, shape (K, n)
            The element columns in recorded order; a scalar signal as shape (K, 1).
        """
        cols = [i for n, i in self._index.items() if n.startswith(name + "[")]
        if not cols:
            return self[name][:, None]
        return self.data[:, cols]

    def window(self, name, t0, t1=np.inf):
        """Values of a signal for t0 <= t <= t1.

        Parameters
        ----------
        name : str
            ``component.variable``.
        t0 : float
            Start of the window [s].
        t1 : float, optional
            End of the window [s] (default: the end of the run).

        Returns
        -------
        numpy.ndarray of float64, shape (k,)
            The samples inside the window (bounds widened by 1e-12 s).
        """
        mask = (self.time >= t0 - 1e-12) & (self.time <= t1 + 1e-12)
        return self[name][mask]


def _ends_inside_a_line(path):
    with open(path, "rb") as f:
        if f.seek(0, io.SEEK_END) == 0:
            return False
        f.seek(-1, io.SEEK_END)
        return f.read(1) != b"\n"


def _numbers(path, header, body, cols):
    """The columns ``cols`` of ``body`` as a (K, len(cols)) float array; ValueError names the
    first field that is not a number."""
    try:
        return np.array([[float(r[j]) for j in cols] for r in body]).reshape(len(body), len(cols))
    except ValueError:
        for k, r in enumerate(body, 2):
            for j in cols:
                try:
                    float(r[j])
                except ValueError:
                    raise ValueError(f"{path}, line {k}, column {header[j]}: {r[j]!r} is not a number") from None
        raise


def read_csv(path):
    """Read a results.csv (and results.units.csv beside it) back as a Result (String columns
    are read as text).

    Parameters
    ----------
    path : str or pathlib.Path
        The results.csv: a header line ``time,<signal>,...`` and one row per time.

    Returns
    -------
    Result
        The recorded signals (units from results.units.csv when present; ``meta`` empty).

    Raises
    ------
    ValueError
        The file is not such a table (names the file, and the line and column where it is not).
    """
    path = Path(path)
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except (UnicodeDecodeError, csv.Error) as err:
        raise ValueError(f"{path}: not a results.csv ({err})") from None
    if _ends_inside_a_line(path):  # a kill -9 inside a write may cut the last row
        rows.pop()
        warnings.warn(f"{path}: the last line is cut (the run was killed while writing it); "
                      "it is left out", stacklevel=2)
    if not rows or not rows[0]:
        raise ValueError(f"{path}: no header line; expected time and the signal names")
    header, body = rows[0], rows[1:]
    for k, r in enumerate(body, 2):
        if len(r) != len(header):
            raise ValueError(f"{path}, line {k}: {len(r)} fields, expected {len(header)} as in the header")
    units_path = path.with_name(path.stem + ".units.csv")
    units, types = [""] * len(header), ["Real"] * len(header)
    if units_path.exists():
        with open(units_path, newline="") as f:
            urows = list(csv.reader(f))
            units = urows[1] if len(urows) > 1 else units
            types = urows[2] if len(urows) > 2 and len(urows[2]) == len(header) else types
    numeric, strings = [], []
    for j, name in enumerate(header[1:], 1):
        if types[j] != "Real":  # the types row says (String columns may hold digits)
            (strings if types[j] in OBJECT_TYPES else numeric).append(j)
            continue
        try:
            [float(r[j]) for r in body[:1]]
            numeric.append(j)
        except ValueError:
            strings.append(j)
    kinds = [types[j] if types[j] in OBJECT_TYPES else "String" for j in strings]
    res = Result([header[j] for j in numeric], [units[j] for j in numeric], {}, [types[j] for j in numeric],
                 string_names=[header[j] for j in strings], string_types=kinds)
    data = _numbers(path, header, body, [0] + numeric)
    res.add(data[:, 0], data[:, 1:], {header[j]: [_from_text(r[j], k) for r in body] for j, k in zip(strings, kinds)})
    return res


def read_results(path):
    """A run's results read back as a :class:`Result`, from any of the files dobsim writes.

    Parameters
    ----------
    path : str or pathlib.Path
        A ``results.csv``, a ``results.mcap``, a campaign's ``runs/<case-id>.parquet``, or a
        results folder (its results.csv).

    Returns
    -------
    Result
        The same names, units, types and arrays whichever file of a run is read (``meta``: the
        MCAP's metadata record, else empty).

    Raises
    ------
    ValueError
        The file is not one of these (the message names the format expected), or a campaign's
        cases.parquet (a table of cases, not a run).
    """
    path = Path(path)
    if path.is_dir() and (path / "results.csv").is_file():
        path = path / "results.csv"
    suffix = path.suffix.lower()
    if not path.is_file():
        raise ValueError(f"{path}: no such file (expected a results.csv, results.mcap or a campaign's "
                         "runs/<case-id>.parquet)")
    if suffix == ".csv":
        return read_csv(path)
    if suffix == ".mcap":
        return read_mcap(path)
    if suffix == ".parquet":
        return read_parquet(path)
    raise ValueError(f"{path}: expected a results.csv, results.mcap or a campaign's runs/<case-id>.parquet")


def read_mcap(path):
    """A results.mcap read back as a :class:`Result` (see :func:`read_results`).

    Parameters
    ----------
    path : str or pathlib.Path
        The results.mcap: one JSON topic per component, as :class:`~orchestrator.observers.McapWriter` writes it.

    Returns
    -------
    Result

    Raises
    ------
    ValueError
        Not an MCAP file of dobsim's results.
    """
    path = Path(path)
    channels, meta, rows = _mcap_records(path)
    numeric, units, types, strings, kinds, time, data = [], [], [], {}, [], None, []
    for cid, (comp, fields) in channels.items():
        msgs = [m for _, m in sorted(rows[cid], key=lambda r: r[0])]
        if time is None:
            time = np.array([m["time"] for m in msgs], dtype=float)
        for var, prop in fields:
            key = f"{comp}.{var}"
            kind = prop.get("fmiType")
            if prop.get("type") == "string" or kind in OBJECT_TYPES:
                kind = kind if kind in OBJECT_TYPES else "String"
                strings[key] = [_from_json(m[var], kind) for m in msgs]
                kinds.append(kind)
                continue
            numeric.append(key)
            units.append(prop.get("unit", ""))
            types.append(prop.get("fmiType", {"integer": "Integer", "boolean": "Boolean"}.get(prop.get("type"), "Real")))
            data.append([float(m[var]) for m in msgs])
    res = Result(numeric, units, meta, types, list(strings), kinds)
    time = np.empty(0) if time is None else time
    res.add(time, np.array(data, dtype=float).T.reshape(len(time), len(numeric)), strings)
    return res


def _mcap_records(path):
    """({channel id: (component, [(field, JSON schema property)])}, dobsim's metadata,
    {channel id: [(sequence, message dict)]}) of a results.mcap; ValueError when it is not one."""
    import json

    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    channels, meta, rows = {}, {}, {}
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                raise ValueError("no summary (an unfinished run: recover it with `mcap recover`)")
            for cid, ch in summary.channels.items():
                schema = json.loads(summary.schemas[ch.schema_id].data)
                fields = [(k, p) for k, p in schema["properties"].items() if k != "time"]
                channels[cid] = (ch.topic.lstrip("/"), fields)
                rows[cid] = []
            for record in reader.iter_metadata():
                if record.name == "dobsim":
                    for k, v in record.metadata.items():
                        try:
                            meta[k] = json.loads(v)
                        except ValueError:
                            meta[k] = v
            for _, channel, message in reader.iter_messages(log_time_order=False):
                rows[channel.id].append((message.sequence, json.loads(message.data)))
    except (McapError, OSError, KeyError, ValueError, struct.error) as err:
        raise ValueError(f"{path}: not a results.mcap of dobsim ({err})") from None
    return channels, meta, rows


OBJECT_TYPES = ("String", "Binary", "Int64")  # the kinds of the object columns


def _from_text(text, kind):
    """A CSV field of an object column as its value (Binary: hex, Int64: decimal)."""
    return bytes.fromhex(text) if kind == "Binary" else int(text) if kind == "Int64" else text


def _from_json(value, kind):
    """An MCAP JSON field of an object column as its value (Binary: base64; Int64: an integer,
    or its decimal text beyond 2**53)."""
    import base64
    return base64.b64decode(value) if kind == "Binary" else int(value) if kind == "Int64" else value


def read_parquet(path):
    """A campaign's runs/<case-id>.parquet read back as a :class:`Result` (see :func:`read_results`).

    Parameters
    ----------
    path : str or pathlib.Path
        The trajectory: column ``time``, then one column per signal (units and types in the
        file's ``dobsim`` metadata).

    Returns
    -------
    Result

    Raises
    ------
    ValueError
        Not a trajectory (a campaign's cases.parquet is named as such), or not a parquet file.
    """
    import json
    path = Path(path)
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise ValueError(f"{path}: reading parquet needs pyarrow (pip install 'dobsim[sweep]')") from None
    try:
        table = pq.read_table(path)
    except Exception as err:  # pyarrow raises ArrowInvalid, OSError ...
        raise ValueError(f"{path}: not a parquet file ({err})") from None
    cols = table.column_names
    if "time" not in cols:
        if "status" in cols:
            raise ValueError(f"{path}: a campaign's table of cases, not a run's results: plot a metric with "
                             f"--x PARAM --y METRIC (columns: {', '.join(cols)})")
        raise ValueError(f"{path}: expected a campaign's runs/<case-id>.parquet (a time column, then the signals)")
    info = json.loads((table.schema.metadata or {}).get(b"dobsim", b"{}"))
    units, types = info.get("units", {}), info.get("types", {})
    numeric = [c for c in cols if c != "time" and types.get(c) != "String"]
    strings = {c: table.column(c).to_pylist() for c in cols if types.get(c) == "String"}
    res = Result(numeric, [units.get(c, "") for c in numeric], {}, [types.get(c, "Real") for c in numeric],
                 list(strings))
    time = table.column("time").to_numpy()
    data = np.column_stack([table.column(c).to_numpy() for c in numeric]) if numeric else np.empty((len(time), 0))
    res.add(time, data, strings)
    return res
