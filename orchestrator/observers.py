"""Observers of a run (libcosim's ``observer``): they see the recorded rows, never step anything.

A run calls ``started(columns, meta)`` once, ``recorded(times, data, strings, k)`` for every
chunk of rows (at least once per second of wall time, so files on disk trail the run by at most
that), and ``finished(status, message)`` once, also after a fault or an interrupt.

* :class:`Recorder` keeps the rows in memory as a :class:`~orchestrator.results.Result`.
* :class:`CsvWriter`: ``results.csv`` (header ``time,component.variable,...``; Boolean as 0/1,
  String columns quoted) and ``results.units.csv`` (the header, then one row of units and
  one of types).
* :class:`McapWriter`: ``results.mcap`` — one topic per component (``/component``), JSON
  messages holding the simulation ``time`` and that component's outputs (numbers, integers,
  booleans, strings as their types; each field's schema names its unit and FMI type, which
  :func:`~orchestrator.results.read_mcap` reads back), log_time in ns (of time - start when the start time is
  negative: MCAP times are unsigned), and a ``dobsim`` metadata record.
* :class:`Progress`: a progress bar over macro steps.

The two file writers of a run share each block's text (:class:`BlockText`: every number is
formatted once, the shortest text that reads back, for both files) and write on a thread of their
own (:class:`BlockWriter`) where the process may use more than one core: the stepping thread hands
each chunk over (a copy) and steps on while the rows are formatted (the compiled row text releases
the GIL while it formats), compressed and written; on one core they are written on the stepping
thread. ``finished`` waits until every row handed over is on disk, so a fault, a stop signal or
the hung-FMU watchdog still keeps every row; a failed write (a full disk) is raised, as OSError,
at the next chunk or by ``finished``.
* :class:`Summary`: only the row count and the last time (bounded memory for any run length).
"""
from __future__ import annotations

import csv
import io
import json
import os
import queue
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dobsim.orchestrator.mcapfile import McapFile
from dobsim.orchestrator.results import Result
from dobsim.orchestrator.rowtext import MessageLayout, codes_of, csv_rows, json_messages, row_text


@dataclass(frozen=True)
class Columns:
    """What is recorded: numeric columns (names, units, types) and object columns (String,
    Binary, 64-bit integers; named ``string_*`` for history), and per component its fields as
    (variable name, kind, numeric column index or object column name)."""
    names: list
    units: list
    types: list
    string_names: list
    string_units: list
    groups: list   # [(component, [(variable, type, key)])]
    string_kinds: list = ()  # per String column: String, Binary or Int64 (fmumodel.column_kind)


class Observer:
    def started(self, columns, meta):
        """Called once before the first row.

        Parameters
        ----------
        columns : Columns
            What is recorded.
        meta : dict
            The run's metadata (:meth:`~orchestrator.execution.Execution.metadata`).
        """

    def recorded(self, times, data, strings, k):
        """Called with every chunk of recorded rows.

        Parameters
        ----------
        times : numpy.ndarray of float64, shape (R,)
            Times of the rows [s].
        data : numpy.ndarray of float64, shape (R, len(columns.names))
            The numeric columns of the rows.
        strings : dict
            ``{String column name: list of R str}``.
        k : int
            Index of the macro step reached.
        """

    def finished(self, status, message=""):
        """Called once at the end, also after a fault or an interrupt.

        Parameters
        ----------
        status : str
            How the run ended: ``"done"``, ``"snapshot"``, ``"ended"``, ``"fault"`` or ``"interrupted"``.
        message : str, optional
            The fault's message.
        """


class Recorder(Observer):
    """Keeps every recorded row in :attr:`result`."""

    def __init__(self):
        self.result = None

    def started(self, columns, meta):
        """Start an empty :class:`~orchestrator.results.Result`.

        Parameters
        ----------
        columns, meta
            As in :class:`Observer`.
        """
        self.result = Result(columns.names, columns.units, meta, columns.types, columns.string_names,
                             columns.string_kinds)

    def recorded(self, times, data, strings, k):
        """Append the rows to :attr:`result`.

        Parameters
        ----------
        times, data, strings, k
            As in :class:`Observer`.
        """
        self.result.add(times, data, strings)


class Summary(Observer):
    """How many rows were recorded and the last time, nothing else."""

    def __init__(self):
        self.rows, self.last = 0, None

    def recorded(self, times, data, strings, k):
        """Count the rows and keep the last time.

        Parameters
        ----------
        times, data, strings, k
            As in :class:`Observer`.
        """
        self.rows += len(times)
        self.last = float(times[-1]) if len(times) else self.last


def _cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # no affinity on this platform
        return os.cpu_count() or 1


# A writer thread pays only where it has a core besides the stepping thread's (the compiled row
# text formats without the GIL); pinned to one core the blocks are written on the stepping thread.
THREADED = _cores() > 1


class BlockWriter:
    """A thread that writes the blocks of rows handed to it, in order.

    Parameters
    ----------
    name : str
        The thread's name.
    write : callable
        ``write(times, data, strings, k)``, called on the thread for each block.
    depth : int, optional
        Blocks waiting at most besides the one being written: the stepping thread waits when
        writing is slower than the run, so memory stays bounded and the files trail the run by
        little more than a block (what a SIGKILL can lose).
    """

    def __init__(self, name, write, depth=1):
        self._write, self.error, self._thread = write, None, None
        if THREADED:
            self._queue = queue.Queue(maxsize=depth)
            self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
            self._thread.start()

    def _loop(self):
        while (block := self._queue.get()) is not None:
            if self.error is None:  # after a failure the blocks are dropped: the file ends at whole rows
                try:
                    self._write(*block)
                except BaseException as err:
                    self.error = err

    def put(self, times, data, strings, k):
        """Hand a block over (the arrays are copied: the run reuses its buffers).

        Parameters
        ----------
        times, data, strings, k
            As in :meth:`Observer.recorded`.

        Raises
        ------
        OSError
            An earlier block could not be written.
        """
        self._raise()
        if self._thread is None:  # one core: written here, at once
            self._write(times, data, strings, k)
            return
        self._queue.put((np.array(times, dtype=float), np.array(data, dtype=float),
                         {n: list(v) for n, v in strings.items()}, k))

    def close(self):
        """Write what is waiting and end the thread.

        Raises
        ------
        OSError
            A block could not be written.
        """
        if self._thread is not None and self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        self._raise()

    def _raise(self):
        if self.error is not None:
            err, self.error = self.error, None
            raise err


class BlockText:
    """The text of each recorded block (:func:`~orchestrator.rowtext.row_text`), made once for the
    file writers that share it: the first writer to reach block i formats it, the others copy
    its text (each writer asks for its blocks in order, on its own thread or on the stepping one).

    Parameters
    ----------
    users : int, optional
        How many writers share it.
    """

    def __init__(self, users=1):
        self._users, self._lock, self._made = users, threading.Lock(), {}

    def of(self, i, times, data, codes):
        """The text of block i (times, data as in :meth:`Observer.recorded`; codes per column)."""
        with self._lock:
            entry = self._made.get(i)
            if entry is None:
                entry = self._made[i] = [row_text(times, data, codes), 0]
            entry[1] += 1
            if entry[1] == self._users:
                del self._made[i]
            return entry[0]


class CsvWriter(Observer):
    """``results.csv`` and ``results.units.csv``.

    Parameters
    ----------
    out_dir : str or Path
        The folder.
    text : BlockText, optional
        The row text, shared with another writer of the same run (the MCAP writer).
    """

    def __init__(self, out_dir, text=None):
        self.out_dir = Path(out_dir)
        self._text = text or BlockText()
        self._f = None
        self._writer = None

    def started(self, columns, meta):
        """Write results.units.csv and the header of results.csv (kept open).

        Parameters
        ----------
        columns, meta
            As in :class:`Observer`.
        """
        self.path = self.out_dir / "results.csv"
        header = ["time"] + columns.names + columns.string_names
        with open(self.out_dir / "results.units.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            w.writerow(["s"] + columns.units + columns.string_units)
            kinds = list(columns.string_kinds) or ["String"] * len(columns.string_names)
            w.writerow(["Real"] + columns.types + kinds)  # read_csv's types
        self._strings = list(columns.string_names)
        self._kinds = list(columns.string_kinds) or ["String"] * len(self._strings)
        self._codes, self._block = codes_of(columns.types), 0
        self._f = open(self.path, "wb", buffering=0)
        self._write((",".join(header) + "\n").encode())
        self._writer = BlockWriter("dobsim-csv", self._rows)

    def _write(self, data):
        """Append whole rows or nothing: a failed write (a full disk) is cut back."""
        end = self._f.tell()
        try:
            view = memoryview(data)
            while view:
                view = view[self._f.write(view):]
        except OSError:
            self._f.truncate(end)
            raise

    def recorded(self, times, data, strings, k):
        """Hand the rows to the writer thread, which appends them to results.csv (numbers as
        ``repr``, the shortest text that reads back; whole rows or nothing).

        Parameters
        ----------
        times, data, strings, k
            As in :class:`Observer`.

        Raises
        ------
        OSError
            An earlier write failed (results.csv is cut back to its last whole row).
        """
        if len(times):
            self._writer.put(times, data, strings, k)

    def _rows(self, times, data, strings, k):
        text, self._block = self._text.of(self._block, times, data, self._codes), self._block + 1
        if not self._strings:
            self._write(csv_rows(text))
            return
        out = io.StringIO()
        w = csv.writer(out, quoting=csv.QUOTE_MINIMAL, lineterminator="\n")
        cols = [[v.hex() for v in strings[n]] if kind == "Binary" else strings[n]
                for n, kind in zip(self._strings, self._kinds)]
        for i, row in enumerate(text.rows()):
            w.writerow(row + [c[i] for c in cols])
        self._write(out.getvalue().encode())

    def finished(self, status, message=""):
        """Write the rows handed over and close results.csv.

        Parameters
        ----------
        status, message
            As in :class:`Observer`.

        Raises
        ------
        OSError
            A write failed (results.csv is cut back to its last whole row).
        """
        try:
            if self._writer is not None:
                self._writer, writer = None, self._writer
                writer.close()
        finally:
            if self._f is not None:
                self._f.close()
                self._f = None


def _hex(value):
    """JSON for a Binary parameter value in the metadata: its hex text, as in an .ssv file."""
    if isinstance(value, (bytes, bytearray)):
        return bytes(value).hex()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


class McapWriter(Observer):
    """``results.mcap``.

    Parameters
    ----------
    out_dir : str or Path
        The folder.
    text : BlockText, optional
        The row text, shared with another writer of the same run (the CSV writer).
    """
    # Binary is base64 text; a 64-bit integer is a JSON integer within +-2**53 (what a double,
    # and so a JavaScript reader such as Foxglove, holds exactly), its decimal text beyond
    JSON_TYPES = {"Real": {"type": "number"}, "Integer": {"type": "integer"}, "Enumeration": {"type": "integer"},
                  "Boolean": {"type": "boolean"}, "String": {"type": "string"},
                  "Binary": {"type": "string", "contentEncoding": "base64"},
                  "Int64": {"type": ["integer", "string"]}}

    def __init__(self, out_dir, text=None):
        self.path = Path(out_dir) / "results.mcap"
        self._text = text or BlockText()
        self._f = None
        self._writer = None

    def started(self, columns, meta):
        """Open results.mcap: one JSON-schema channel per component, the metadata record.

        Parameters
        ----------
        columns, meta
            As in :class:`Observer`.
        """
        self._f = open(self.path, "wb", buffering=0)
        self._mcap = McapFile(self._f, library="dobsim")
        self._channels = []
        for comp, fields in columns.groups:
            schema = {"type": "object", "title": comp,
                      "properties": {"time": {"type": "number", "description": "simulation time [s]"},
                                     **{v: self._property(columns, t, key) for v, t, key in fields}}}
            sid = self._mcap.schema(comp, "jsonschema", json.dumps(schema).encode())
            cid = self._mcap.channel(f"/{comp}", "json", sid)
            self._channels.append((cid, MessageLayout.of(fields)))
        self._mcap.metadata("dobsim", {k: v if isinstance(v, str) else json.dumps(v, default=_hex)
                                       for k, v in meta.items()})
        self._seq, self._codes, self._block = 0, codes_of(columns.types), 0
        self._origin = min(0.0, float(meta.get("start", 0.0)))  # MCAP times are unsigned
        self._writer = BlockWriter("dobsim-mcap", self._rows)

    def _property(self, columns, typ, key):
        """A field's JSON schema: its type, and its unit and FMI type (read back by read_mcap)."""
        unit = (columns.string_units[columns.string_names.index(key)] if typ in ("String", "Binary", "Int64")
                else columns.units[key])
        prop = {**self.JSON_TYPES[typ], "fmiType": typ}
        if unit:
            prop.update(unit=unit, description=f"[{unit}]")
        return prop

    def recorded(self, times, data, strings, k):
        """Hand the rows to the writer thread: one message per component and row (log_time in
        ns), written as whole chunks.

        Parameters
        ----------
        times, data, strings, k
            As in :class:`Observer`.

        Raises
        ------
        OSError
            An earlier write failed (the file ends at its last whole chunk).
        """
        if len(times):
            self._writer.put(times, data, strings, k)

    def _rows(self, times, data, strings, k):
        n = len(times)
        text, self._block = self._text.of(self._block, times, data, self._codes), self._block + 1
        messages = [(cid, json_messages(text, strings, layout, joined=True)) for cid, layout in self._channels]
        log_times = np.rint((times - self._origin) * 1e9).astype(np.uint64)
        self._mcap.rows(log_times, np.arange(self._seq, self._seq + n), messages)
        self._seq += n

    def finished(self, status, message=""):
        """Write the rows handed over, finish and close results.mcap.

        Parameters
        ----------
        status, message
            As in :class:`Observer`.

        Raises
        ------
        OSError
            A write failed (the file ends at its last whole chunk, without a summary).
        """
        if self._f is None:
            return
        try:
            if self._writer is not None:
                self._writer, writer = None, self._writer
                writer.close()
            self._mcap.finish()
        finally:
            self._f.close()
            self._f = None


class Progress(Observer):
    def __init__(self, total, initial=0, desc=""):
        self.total, self.initial, self.desc, self.bar = total, initial, desc, None

    def started(self, columns, meta):
        """Open the progress bar over macro steps.

        Parameters
        ----------
        columns, meta
            As in :class:`Observer`.
        """
        from tqdm import tqdm
        self.bar = tqdm(total=self.total, initial=self.initial, unit="step", desc=self.desc, mininterval=0.5)

    def recorded(self, times, data, strings, k):
        """Advance the bar to step k.

        Parameters
        ----------
        times, data, strings, k
            As in :class:`Observer`.
        """
        self.bar.update(k - self.bar.n)

    def finished(self, status, message=""):
        """Close the bar.

        Parameters
        ----------
        status, message
            As in :class:`Observer`.
        """
        if self.bar is not None:
            self.bar.close()
