"""The stepping loop of an :class:`~orchestrator.execution.Execution`: initialise, step to the end
(the Python reference loop or the compiled kernel), hand rows to a
:class:`~orchestrator.delivery.Delivery`, and end the process cleanly when a doStep does not
return (:class:`~orchestrator.stopping.Watchdog`)."""
from __future__ import annotations

import os
import signal
import sys
import time as _time

import numpy as np

from dobsim.errors import OutputError
from dobsim.orchestrator import stopping
from dobsim.orchestrator.delivery import Delivery
from dobsim.orchestrator.fmu import FMUError, remove_unpacked


def run(ex, observers=(), flush_seconds=1.0, chunk_rows=4096):
    """Initialise ``ex`` and step it to the end (:meth:`Execution.run <orchestrator.execution.Execution.run>`).

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        The loaded system.
    observers : sequence of Observer, optional
        Who sees the rows.
    flush_seconds : float, optional
        Longest wall time between deliveries [s].
    chunk_rows : int, optional
        Rows buffered per delivery at most.

    Returns
    -------
    str
        ``"done"``, ``"snapshot"``, ``"ended"`` (a component ended the simulation: ``ex.ended_by``)
        or ``"interrupted"`` (a stop was requested).

    Raises
    ------
    FMUError
        An FMU call failed or a signal diverged; the rows before are delivered first.
    OutputError
        An observer could not write its results (the others keep every row).
    """
    o = ex.options
    out = Delivery(observers, ex.columns, ex.metadata(), ex.sig, ex.strings, ex.record, ex.record_strings,
                   lambda: ex.k, chunk_rows, flush_seconds)
    status, message, completed = "fault", "", False  # a stop requested while loading ends the run at once
    watchdog = _watchdog(ex, out)
    try:
        ended = _step_to_end(ex, out)
        status = "ended" if ended else ("snapshot" if o.save_state_at is not None else "done")
        if stopping.requested() is not None:
            status = "interrupted"
        elif o.save_state_at is not None:
            ex.snapshot = ex.save_state()
        out.deliver()
        completed = True
        return status
    except (FMUError, OutputError) as err:
        message = str(err)
        raise
    except BaseException:
        status = "interrupted"
        raise
    finally:
        if watchdog is not None:
            watchdog.done.set()
        out.finish(status, message, completed)


def _watchdog(ex, out):
    """The started Watchdog of ``ex`` (:func:`take_over` when a doStep does not return) when it
    has a step timeout or stop signals are watched; else None."""
    watchdog = None
    if ex.settings.step_timeout is not None or stopping.watching():
        watchdog = stopping.Watchdog(ex.progress, ex.settings.step_timeout, lambda signum: take_over(ex, out, signum))
        watchdog.start()
    return watchdog


def _step_to_end(ex, out):
    """Initialise ``ex`` (resumed from ``resume_from``), keep its first row, step it with its
    kernel's loop to the end (or to ``save_state_at``) and keep the last row computed; True when
    a component ended the run."""
    s, o = ex.settings, ex.options
    ex.initialize()
    if o.resume_from is not None:
        ex.restore_state(o.resume_from)
    out.keep(ex.t)
    stop_k = s.n_steps if o.save_state_at is None else int(round((o.save_state_at - s.start) / s.step))
    every = s.record_every
    loop = compiled_loop if ex.kernel == "compiled" else python_loop
    ended = loop(ex, stop_k, every, out)
    if (ended or stopping.requested() is not None) and ex.k % every and ex.k != stop_k:
        out.keep(ex.t)  # the last row computed
    return ended


def python_loop(ex, stop_k, every, out):
    """The reference loop: one macro step at a time through the algorithm.

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        Initialised.
    stop_k : int
        The macro step to stop at.
    every : int
        Keep every ``every``-th row (and the last).
    out : orchestrator.delivery.Delivery
        Where rows go.

    Returns
    -------
    bool
        True when a component ended the run.
    """
    while ex.k < stop_k and stopping.requested() is None:
        if not ex.step():
            return True
        if ex.k % every == 0 or ex.k == stop_k:
            out.keep(ex.t)
            out.due()
        if ex.ended_by is not None:  # completed, and a component asked to end here
            return True
    return False


def compiled_loop(ex, stop_k, every, out):
    """The same loop in compiled code (:mod:`orchestrator.kernel`), a chunk of steps per call
    (sized to take about 0.1 s, so rows still reach the observers every second).

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        Initialised.
    stop_k : int
        The macro step to stop at.
    every : int
        Keep every ``every``-th row (and the last).
    out : orchestrator.delivery.Delivery
        Where rows go; ``out.kernel_buffers`` holds the kernel's row buffers while it steps.

    Returns
    -------
    bool
        True when a component ended the run.
    """
    from dobsim.orchestrator import kernel, plan
    wide = plan.Wide(ex)  # the Int64 / UInt64 signals, exact: an int64 vector while the kernel steps
    wide.load(ex.strings)
    K = plan.for_execution(ex, ex.record, wide)
    steps, cap = 64, 0
    while ex.k < stop_k and stopping.requested() is None:
        k_end = min(stop_k, ex.k + steps)
        if (k_end - ex.k) // every + 2 > cap:
            cap = 2 * ((k_end - ex.k) // every + 2)
            t_buf, r_buf = np.empty(cap), np.empty((cap, len(ex.names)))
            i_buf = np.empty((cap, len(wide.record)), dtype=np.int64)
        t0 = _time.monotonic()
        out.kernel_buffers = (t_buf, r_buf, i_buf, wide)
        code, k, n, c, detail = K.run(ex.k, k_end, stop_k, every, t_buf, r_buf, ex.progress, i_buf)
        out.kernel_buffers = None
        ex.k, ex.t = k, ex.time(k)
        wide.store(ex.strings)
        out.keep_block(t_buf[:n], r_buf[:n], wide.rows(i_buf[:n]) if len(wide.record) else None)
        if code == kernel.OK:
            took = _time.monotonic() - t0
            steps = steps * 2 if took < 0.05 else (max(1, steps // 2) if took > 0.2 else steps)
            continue
        kernel_stopped(ex, code, c, detail)  # raises on a fault
        return True
    return False


def kernel_stopped(ex, code, c, detail):
    """What a stop of the compiled kernel is in the Python loop's terms: TERMINATED sets
    ``ex.ended_by``; a fault raises the FMUError that the Python loop raises.

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        The execution the kernel stepped.
    code : int
        The stop's code (:mod:`orchestrator.kernel`: TERMINATED, DIVERGED, FMI_ERROR or
        EARLY_RETURN).
    c : int
        The stopping component's index (order of ``ex.instances``).
    detail : object
        The stop's details, as ``Kernel.run`` returns them.

    Raises
    ------
    FMUError
        On every code but TERMINATED.
    """
    from dobsim.orchestrator import kernel
    name = list(ex.instances)[c]
    inst, rate = ex.instances[name], ex.algorithm.rates[name]
    if hasattr(inst, "kernel_stopped"):  # Model Exchange: its own faults and end time (orchestrator/me.py)
        detail = inst.kernel_stopped(code, detail)
    if code == kernel.TERMINATED:
        ex.ended_by = (name, detail)
        return
    if code == kernel.DIVERGED:
        i, value, t = detail
        real = [v for port in ex.wired[name].real_outs for v in port.variables]
        raise ex.watch.error(name, real[i].name, value, t)
    if code == kernel.EARLY_RETURN:
        t, last = detail
        inst.early_return(t, ex.h * rate, last)
    fname, status, t = detail  # an error-explained Discard end comes here too
    inst.fault(f"{fname}(t={t:.9g}, h={ex.h * rate:g})" if fname.endswith("DoStep") else fname, status)


def take_over(ex, out, signum):
    """The watchdog's: a doStep does not return (:class:`~orchestrator.stopping.Watchdog`). Keep
    and write the rows computed so far, finish the observers, say so on stderr and end the
    process (status 1 on a step timeout, 128 + the signal number on a stop signal).

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        The running execution.
    out : orchestrator.delivery.Delivery
        Its rows.
    signum : int or None
        The stop signal (None: the step timeout passed).
    """
    p = ex.progress
    name = list(ex.instances)[int(p[1])]
    what = (f"component {name!r} did not return from "
            f"{'fmi3DoStep' if ex.instances[name].fmi3 else 'fmi2DoStep'} at t={p[2]:.9g}")
    if signum is None:
        what += f" within the step timeout of {ex.settings.step_timeout:g} s"
    bufs = out.kernel_buffers
    n = int(p[3])
    block = None if bufs is None else (bufs[0][:n], bufs[1][:n], bufs[3].rows(bufs[2][:n]) if len(bufs[3].record) else None)
    files = out.abandon("interrupted" if signum else "fault", what, block)
    kept = (f"kept in {' and '.join(files)}" if files else
            "not written (no results folder; rows kept in memory are lost)")
    if signum is None:
        print(f"error: {ex.system.name}: {what}\n{out.delivered} rows up to the fault {kept}",
              file=sys.stderr, flush=True)
    else:
        print(f"{signal.Signals(signum).name}: {ex.system.name}: {what}; {out.delivered} rows {kept}",
              file=sys.stderr, flush=True)
    ex.life.remove_workdir()
    remove_unpacked()
    os._exit(1 if signum is None else 128 + signum)
