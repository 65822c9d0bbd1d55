"""Stopping a run from outside: stop requests (signals) and the watchdog of hung doStep calls.

:func:`request_stop` asks the running (or the next) run to stop after its macro step;
:func:`stop_on_signals` makes SIGINT and SIGTERM do that; :class:`Watchdog` is the thread that
hears a signal, or sees a step timeout pass, while the main thread waits in an FMU call that
does not return.
"""
from __future__ import annotations

import math
import os
import select
import signal
import threading
import time as _time


# signal: the stop requested; wakeup: (read end, write end) of stop_on_signals's wakeup channel,
# through which a watchdog thread hears a signal while the main thread waits in an FMU call that
# does not return (Python runs its signal handlers in the main thread only, between bytecodes)
_STOP = {"signal": None, "wakeup": None}
HUNG_GRACE = 0.5  # [s] a doStep still not returned this long after a stop signal is taken as hung
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def request_stop(signum):
    """Ask the running (or the next) run to stop after the current macro step (safe in a signal
    handler); simulate() forgets the request when it returns.

    Parameters
    ----------
    signum : int
        The signal received (recorded; the run then ends as ``"interrupted"``).
    """
    _STOP["signal"] = signum


def stop_on_signals():
    """Make SIGINT and SIGTERM stop runs of this process (call from the main thread).

    The first signal stops the run after the current macro step (:func:`request_stop`), with
    every row kept and the files finalised; a second acts at once (the default action). While an
    FMU's doStep does not return, a watchdog thread of :meth:`Execution.run` hears the signal
    through a wakeup pipe (:func:`signal.set_wakeup_fd`): when the call has still not returned
    :data:`HUNG_GRACE` seconds later (at once on a second signal), it writes the rows computed so
    far, finalises the files, prints ``component X did not return from fmi2DoStep at t=...`` and
    ends the process with status 128 + the signal number (the call cannot be abandoned).
    """
    def stop(signum, frame):  # finish the step, keep every row, finalise the files
        request_stop(signum)
        signal.signal(signum, signal.SIG_DFL)  # a second signal acts at once
    for sig in STOP_SIGNALS:
        signal.signal(sig, stop)
    if _STOP["wakeup"] is None:
        r, w = _wakeup_channel()
        signal.set_wakeup_fd(w if isinstance(w, int) else w.fileno(), warn_on_full_buffer=False)
        _STOP["wakeup"] = (r, w)


def _wakeup_channel():
    """A non-blocking (read end, write end) for :func:`signal.set_wakeup_fd`: a pipe's file
    descriptors, or on Windows (where it must be a socket) a socket pair."""
    if os.name == "posix":  # the socket module took a short run's time to import
        r, w = os.pipe()
        os.set_blocking(r, False)
        os.set_blocking(w, False)
        return r, w
    import socket
    r, w = socket.socketpair()
    r.setblocking(False)
    w.setblocking(False)
    return r, w


class Watchdog(threading.Thread):
    """Watches the doStep calls of a run (``Execution.progress``: calls, component, t; calls odd
    while a doStep has not returned) from another thread; calls ``take_over(signum)`` (None: the
    step timeout) when one exceeds ``limit`` seconds, or has not returned :data:`HUNG_GRACE`
    seconds after a stop signal. ``take_over`` does not return (it ends the process)."""

    def __init__(self, progress, limit, take_over):
        super().__init__(daemon=True, name="dobsim-watchdog")
        self.progress, self.limit, self.take_over = progress, limit, take_over
        self.done = threading.Event()
        self.wakeup = _STOP["wakeup"][0] if _STOP["wakeup"] is not None else None
        self._signals()  # drop what arrived before this run

    def _signals(self):
        if self.wakeup is None:
            return []
        try:
            got = os.read(self.wakeup, 256) if isinstance(self.wakeup, int) else self.wakeup.recv(256)
        except (BlockingIOError, InterruptedError):
            return []
        return [b for b in got if b in STOP_SIGNALS]

    def run(self):
        """Poll the progress and the wakeup channel until :attr:`done` is set."""
        p, seen, since = self.progress, -1.0, 0.0
        signum = signalled = None
        while not self.done.is_set():
            if self.wakeup is not None:
                select.select([self.wakeup], [], [], 0.05)
            else:
                self.done.wait(0.05)
            now, calls = _time.monotonic(), float(p[0])
            if calls != seen:
                seen, since = calls, now
            for b in self._signals():
                if signum is not None:
                    signalled = -math.inf  # a second signal: at once
                else:
                    signalled = now
                signum = b
            if signalled == -math.inf and calls % 2 != 1 and not self.done.is_set():
                # the first one's handler has not run (the main thread is held in native code
                # outside a doStep): the default action, as a second signal has otherwise
                os._exit(128 + signum)
            if self.done.is_set() or calls % 2 != 1:
                continue  # no doStep under way: the loop itself stops at the requested stop
            if signum is not None and now - max(since, signalled) >= HUNG_GRACE:
                self.take_over(signum)  # this doStep began before, or soon after, the signal
            if self.limit is not None and now - since > self.limit:
                self.take_over(None)




def requested():
    """The signal number of the stop requested (None: none)."""
    return _STOP["signal"]


def forget():
    """Forget the stop request (answered: the next run is not stopped by it)."""
    _STOP["signal"] = None


def watching():
    """Whether :func:`stop_on_signals` is in effect (a watchdog then hears the signals)."""
    return _STOP["wakeup"] is not None
