"""Simulation results in memory: time (K,), numeric data (K, n) and String columns, by name.

Numeric signals (Real, Integer, Enumeration, Boolean as 0/1) are float64 columns; String signals
are lists. Rows arrive in chunks from the run (:class:`orchestrator.observers.Recorder`) and are
joined on first access.
"""
from __future__ import annotations

import csv
import io
import warnings
from pathlib import Path

import numpy as np


class Result:
    """Recorded signals of one run.

    Attributes
    ----------
    names, units, types : list of str
        Column ``component.variable``, its unit ('' when none) and FMI type, numeric columns first.
    strings : dict
        String column name -> list of values, one per row.
    meta : dict
        System, master, step, parameters, seeds and how the run ended.
    """

    def __init__(self, names, units, meta, types=None, string_names=()):
        self.names, self.units, self.meta = list(names), list(units), dict(meta)
        self.types = list(types) if types is not None else ["Real"] * len(self.names)
        self._index = {n: i for i, n in enumerate(self.names)}
        self.strings = {n: [] for n in string_names}
        self._chunks_t, self._chunks = [], []
        self._time, self._data = np.empty(0), np.empty((0, len(self.names)))
        self.snapshot = None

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
            self._chunks.append(np.array(data, dtype=float).reshape(len(times), len(self.names)))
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
            raise KeyError(f"no signal {name!r}; recorded: {', '.join(self.names + list(self.strings))}") from None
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
                      "it is left out")
    if not rows or not rows[0]:
        raise ValueError(f"{path}: no header line; expected time and the signal names")
    header, body = rows[0], rows[1:]
    for k, r in enumerate(body, 2):
        if len(r) != len(header):
            raise ValueError(f"{path}, line {k}: {len(r)} fields, expected {len(header)} as in the header")
    units_path = path.with_name(path.stem + ".units.csv")
    units = [""] * len(header)
    if units_path.exists():
        with open(units_path, newline="") as f:
            urows = list(csv.reader(f))
            units = urows[1] if len(urows) > 1 else units
    numeric, strings = [], []
    for j, name in enumerate(header[1:], 1):
        try:
            [float(r[j]) for r in body[:1]]
            numeric.append(j)
        except ValueError:
            strings.append(j)
    res = Result([header[j] for j in numeric], [units[j] for j in numeric], {},
                 string_names=[header[j] for j in strings])
    data = _numbers(path, header, body, [0] + numeric)
    res.add(data[:, 0], data[:, 1:], {header[j]: [r[j] for r in body] for j in strings})
    return res
