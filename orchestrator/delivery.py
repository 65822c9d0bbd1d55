"""Handing a run's rows to its observers: kept in a buffer, delivered in chunks.

A :class:`Delivery` starts the observers, keeps rows (one at a time from the Python loop, in
blocks from the compiled kernel), delivers them at least every ``flush_seconds`` of wall time
or when ``chunk_rows`` are buffered, drops an observer whose file cannot be written (the others
keep every row; the run then stops with :class:`~dobsim.errors.OutputError`) and finishes the
observers with the run's status.
"""
from __future__ import annotations

import time as _time

import numpy as np

from dobsim.errors import OutputError
from dobsim.orchestrator.observers import CsvWriter, McapWriter


class Delivery:
    """The rows of one run on their way to the observers.

    Parameters
    ----------
    observers : sequence of Observer
        Who sees the rows; each is started here (those started are finished with ``"fault"``
        when one fails to start, and the error is raised).
    columns : orchestrator.observers.Columns
        What is recorded.
    meta : dict
        The run's metadata.
    sig : numpy.ndarray
        The signal vector rows are taken from (updated in place by the run).
    strings : list
        The object signals (updated in place by the run).
    record, record_strings : numpy.ndarray or list, optional
        The slots recorded (None: all).
    position : callable, optional
        The macro step reached, handed to each observer with its rows.
    chunk_rows : int, optional
        Rows buffered per delivery at most.
    flush_seconds : float, optional
        Longest wall time between deliveries [s].
    """

    def __init__(self, observers, columns, meta, sig, strings, record=None, record_strings=None,
                 position=lambda: 0, chunk_rows=4096, flush_seconds=1.0):
        started = []
        try:
            for ob in observers:
                ob.started(columns, meta)
                started.append(ob)
        except BaseException as err:  # close what was opened: no half-written file left open
            for ob in started + [ob]:
                try:
                    ob.finished("fault", str(err))
                except Exception:
                    pass
            raise
        self.sig, self.strings, self.record, self.record_strings = sig, strings, record, record_strings
        self.string_names, self.position = columns.string_names, position
        self.chunk_rows, self.flush_seconds = chunk_rows, flush_seconds
        self.times, self.rows, self.strs = [], np.empty((chunk_rows, len(columns.names))), []
        self.last, self.alive, self.failures, self.delivered = _time.monotonic(), list(observers), [], 0
        self.kernel_buffers = None  # the compiled kernel's row buffers while it steps (the watchdog's)

    def keep(self, t):
        """Buffer the row of time ``t`` from the signals as they are now.

        Parameters
        ----------
        t : float
            Its time [s].
        """
        rec, rec_s = self.record, self.record_strings
        self.rows[len(self.times)] = self.sig if rec is None else self.sig[rec]
        self.times.append(t)
        self.strs.append(list(self.strings) if rec_s is None else [self.strings[i] for i in rec_s])

    def keep_block(self, ts, rs, strs=None):
        """Buffer rows of the compiled kernel, delivering when due.

        Parameters
        ----------
        ts : numpy.ndarray
            Their times [s].
        rs : numpy.ndarray
            The rows, shape (len(ts), recorded columns).
        strs : list of list, optional
            The rows' recorded object columns (the kernel's Int64 / UInt64 ones); default: none.
        """
        i, times = 0, self.times
        while i < len(ts):
            take = min(self.chunk_rows - len(times), len(ts) - i)
            self.rows[len(times):len(times) + take] = rs[i:i + take]
            times.extend(ts[i:i + take].tolist())
            self.strs.extend([[]] * take if strs is None else strs[i:i + take])
            i += take
            self.due()

    def due(self):
        """Deliver when the buffer is full or ``flush_seconds`` have passed since the last delivery."""
        if len(self.times) == self.chunk_rows or _time.monotonic() - self.last > self.flush_seconds:
            self.deliver()

    def deliver(self):
        """Hand the buffered rows to every observer still writing.

        Raises
        ------
        OutputError
            An observer could not write (it is dropped and finished; the others keep every row).
        """
        times, strs = self.times, self.strs
        if times:
            by_name = {n: [r[j] for r in strs] for j, n in enumerate(self.string_names)}
            for ob in list(self.alive):
                try:
                    ob.recorded(np.array(times), self.rows[:len(times)], by_name, self.position())
                except OSError as err:  # the others keep every row
                    self.alive.remove(ob)
                    try:
                        ob.finished("fault", str(err))
                    except OSError:
                        pass  # its file is closed; what it holds stays readable
                    self.failures.append(f"cannot write {getattr(ob, 'path', type(ob).__name__)}: "
                                         f"{err.strerror or err}")
            self.delivered += len(times)
            times.clear()
            strs.clear()
        self.last = _time.monotonic()
        if self.failures:
            raise OutputError(self.failures[0])

    def abandon(self, status, message, block=None):
        """Deliver what is buffered and finish every observer, ignoring write errors (the process
        is about to end: a doStep did not return).

        Parameters
        ----------
        status : str
            The status the observers are finished with.
        message : str
            Why.
        block : tuple, optional
            ``(times, rows)`` the compiled kernel wrote in the chunk under way, kept first.

        Returns
        -------
        list of str
            The results files written (CSV, MCAP).
        """
        try:
            if block is not None:
                self.keep_block(*block)
            self.deliver()
        except OutputError:
            pass
        for ob in self.alive:
            try:
                ob.finished(status, message)
            except OSError:
                pass
        return [str(ob.path) for ob in self.alive if isinstance(ob, (CsvWriter, McapWriter))]

    def finish(self, status, message, completed=False):
        """Deliver what is buffered (write errors already raised are not raised again), then
        finish every observer still writing.

        Parameters
        ----------
        status : str
            How the run ended.
        message : str
            The fault's message ("" otherwise).
        completed : bool, optional
            The run itself succeeded: a write error of an observer's last rows (its writer
            thread's: a full disk, say) is then raised.

        Raises
        ------
        OutputError
            With ``completed``, an observer could not write its last rows.
        """
        try:
            self.deliver()
        except OutputError:
            pass  # already raised, or raised by the loop's own deliver
        for ob in self.alive:
            try:
                ob.finished(status, message)
            except OSError as err:  # a writer thread's last rows
                self.failures.append(f"cannot write {getattr(ob, 'path', type(ob).__name__)}: {err.strerror or err}")
        if self.failures and completed:
            raise OutputError(self.failures[0])
