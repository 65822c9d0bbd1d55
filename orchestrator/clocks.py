"""FMI 3.0 clocks of co-simulation FMUs, hosted at the master's communication points.

What dobsim hosts (FMI 3.0 2.2.8 "Clocks", Co-Simulation with Event Mode):

* **periodic input clocks with a constant interval** (``intervalVariability="constant"``,
  ``intervalDecimal``, optional ``shiftDecimal``): they tick at start + shift + i interval,
  i = 0, 1, ... Ticks happen at communication points only, so the interval and the shift must
  be multiples of the macro step (one clear line names the clock otherwise);
* **triggered output clocks** (``intervalVariability="triggered"``, causality output): read with
  fmi3GetClock in every Event Mode of the FMU; a Clock connection (SSP connectors of type Clock)
  hands an activation to the **triggered input clocks** it feeds, in the same event instant;
* clocked variables are ordinary outputs for the master: read at the communication points
  after the event, so between ticks a clocked output is recorded with the value of its last
  tick.

At a tick time t (the end of a macro step, or the start time), :meth:`ClockHost.tick` puts every
component whose clocks are active into Event Mode in the order of the clock connections
(fmi3EnterEventMode, fmi3SetClock of its active input clocks, fmi3GetClock of its output clocks,
fmi3UpdateDiscreteStates until settled, fmi3GetClock again, fmi3EnterStepMode), hands the active
output clocks on, and re-reads and re-publishes the outputs of those components at t. The compiled
kernel does not do this: a system with clocks runs on the Python loop.

Refused by name (:func:`unsupported`): every other interval variability (fixed, tunable,
changing, countdown), clocks given only as fractions, periodic output clocks, clocks of an FMU
without Event Mode or run through Model Exchange, clock loops, and clocked components with a rate
other than 1. Scheduled Execution FMUs are refused when read (:mod:`orchestrator.fmumodel`).
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass

from dobsim.orchestrator.problems import SSPError

HOSTED = {("input", "constant"), ("input", "triggered"), ("output", "triggered")}


@dataclass(frozen=True)
class Clock:
    """One Clock variable as declared: ``interval`` and ``shift`` [s] of a periodic clock (None
    for a triggered one)."""
    name: str
    vr: int
    causality: str
    variability: str          # intervalVariability
    interval: float | None
    shift: float


def clocks_of(fmu):
    """The Clock variables of an FMU, in modelDescription order.

    Parameters
    ----------
    fmu : FmuModel

    Returns
    -------
    list of Clock
    """
    root = fmu.root
    mv = root.find("ModelVariables") if root is not None else None
    out = []
    for e in (mv if mv is not None else ()):
        if e.tag != "Clock":
            continue
        interval = e.get("intervalDecimal")
        out.append(Clock(e.get("name"), int(e.get("valueReference")), e.get("causality", "local"),
                         e.get("intervalVariability", ""), float(interval) if interval else None,
                         float(e.get("shiftDecimal") or 0)))
    return out


def unsupported(fmu):
    """Why dobsim cannot host the clocks of ``fmu`` (one line naming the clocks), or None.

    Parameters
    ----------
    fmu : FmuModel

    Returns
    -------
    str or None
    """
    clocks = [c for c in clocks_of(fmu) if c.causality in ("input", "output")]
    if not clocks:
        return None
    names = ", ".join(f'"{c.name}"' for c in clocks)
    cs = getattr(fmu.md, "coSimulation", None)
    if cs is None or not cs.hasEventMode:
        return (f"FMI 3.0 clocks need Event Mode, which this FMU does not offer (hasEventMode is false): "
                f"Clock variable{'s' * (len(clocks) > 1)} {names}")
    bad = [c for c in clocks if (c.causality, c.variability) not in HOSTED
           or (c.variability == "constant" and not (c.interval and c.interval > 0))]
    if bad:
        what = "; ".join(f'"{c.name}" ({c.causality}, intervalVariability="{c.variability}"'
                         + (", no intervalDecimal" if c.variability == "constant" and not c.interval else "") + ")"
                         for c in bad)
        return ("dobsim hosts periodic input clocks with a constant intervalDecimal and triggered input and "
                f"output clocks; not the Clock variable{'s' * (len(bad) > 1)} {what}")
    return None


def off_grid(clock, h):
    """Why periodic clock ``clock`` does not tick on the communication points of step h, or None.

    Parameters
    ----------
    clock : Clock
        A periodic input clock (constant interval).
    h : float
        The communication step [s].

    Returns
    -------
    str or None
    """
    if _multiple(clock.interval, h) and _multiple(clock.shift, h) is not None:
        return None
    return (f'periodic input clock "{clock.name}" (intervalDecimal {clock.interval:g} s, shiftDecimal '
            f"{clock.shift:g} s) does not tick on the communication points: dobsim ticks clocks at communication "
            f"points only, so interval and shift must be multiples of the step {h:g} s")


def _multiple(x, h):
    """x / h when it is a whole number (to 1e-9), else None."""
    n = round(x / h)
    return n if abs(n * h - x) <= 1e-9 * max(abs(x), h) else None


class ClockHost:
    """The clocks of a loaded system and their ticks (see the module text).

    Parameters
    ----------
    system : orchestrator.system.System
    instances : dict or None
        ``{component: Instance}`` (FMI 3.0 co-simulation instances have ``output_clocks``); None
        checks the system's clocks only (:func:`system_refusal`).
    h : float
        The macro step [s].
    rates : dict
        ``{component: rate}``.

    Raises
    ------
    SSPError
        A clock dobsim does not host, a periodic clock off the communication grid, a clocked
        component with a rate other than 1, or a loop of clock connections.
    """

    def __init__(self, system, instances, h, rates):
        self.periodic = {}   # component -> [(vr, first step index, steps per interval)]
        self.links = {}      # (component, output clock vr) -> [(component, input clock vr)]
        self.outputs = {}    # component -> [output clock vr]
        clocked = []
        for name, comp in system.components.items():
            clocks = [c for c in clocks_of(comp.fmu) if c.causality in ("input", "output")]
            if not clocks:
                continue
            why = unsupported(comp.fmu)
            inst = instances[name] if instances is not None else None
            if inst is None:  # a check of the system only (orchestrator/check): no instance to ask
                pass
            elif why is None and (not inst.fmi3 or getattr(inst, "interface", "cs") == "me"):
                why = "FMI 3.0 clocks are hosted in Co-Simulation only, not through Model Exchange"
            elif why is None and not inst.event_mode:
                why = ("FMI 3.0 clocks need Event Mode, which this run declines (--no-event-mode, event_mode=False "
                       "or the fmpy convention)")
            if why:
                raise SSPError(f"component {name!r}: {why}")
            if rates.get(name, 1) != 1:
                raise SSPError(f"component {name!r} has clocks and rate {rates[name]}: clocked components step "
                               "at every macro step (rate 1)")
            clocked.append(name)
            for c in clocks:
                if c.causality == "output":
                    self.outputs.setdefault(name, []).append(c.vr)
                elif c.variability == "constant":
                    why = off_grid(c, h)
                    if why:
                        raise SSPError(f"component {name!r}: {why}")
                    self.periodic.setdefault(name, []).append((c.vr, _multiple(c.shift, h), _multiple(c.interval, h)))
            if inst is not None:
                inst.output_clocks = list(self.outputs.get(name, ()))
        for w in system.wires:
            if w.output.type == "Clock" or w.input.type == "Clock":
                self.links.setdefault((w.start, w.output.vr), []).append((w.end, w.input.vr))
        self.order = self._order(clocked)

    def _order(self, clocked):
        """Components in the order clock activations flow (a loop is refused by name)."""
        after = {n: set() for n in clocked}
        for (src, _), dests in self.links.items():
            for dst, _ in dests:
                if dst != src:
                    after[dst].add(src)
                else:
                    raise SSPError(f"component {src!r}: a clock connection from its own output clock to its "
                                   "input clock is a loop (dobsim hands clocks on within one event instant)")
        order = []
        while len(order) < len(clocked):
            ready = [n for n in clocked if n not in order and after[n] <= set(order)]
            if not ready:
                raise SSPError("a loop of clock connections between components "
                               + ", ".join(n for n in clocked if n not in order))
            order.append(ready[0])
        return order

    def __bool__(self):
        return bool(self.order)

    def tick(self, ex, k):
        """The clock events at t_k: Event Mode for every component with an active clock, the
        output clocks handed on, and those components' outputs re-read and published at t_k.

        Parameters
        ----------
        ex : orchestrator.execution.Execution
            The execution (its instances, ``time``, ``fetch`` and ``publish``).
        k : int
            The step index of the communication point (0: the start time).

        Returns
        -------
        list of str
            The components that had an event.
        """
        t = ex.time(k)
        active = {n: [vr for vr, first, every in self.periodic.get(n, ())
                      if k >= first and (k - first) % every == 0] for n in self.order}
        had = []
        for name in self.order:
            inst = ex.instances[name]
            pending = list(inst.clocks_ticked)  # raised in a doStep's Event Mode at this step's end
            inst.clocks_ticked.clear()
            if active[name]:
                if inst.clock_event(t, active[name]):
                    ex.ended_by = ex.ended_by or (name, t)
                pending += inst.clocks_ticked
                inst.clocks_ticked.clear()
            if active[name] or pending:
                had.append(name)
            for vr in dict.fromkeys(pending):
                for dst, ivr in self.links.get((name, vr), ()):
                    active[dst].append(ivr)
        for name in had:
            ex.fetch(name)
            ex.publish(name, t)
        return had


def system_refusal(system, h, rates):
    """Why ``dobsim run`` would refuse the clocks of ``system`` at step h and these rates (one
    line), or None: what :class:`ClockHost` checks before any FMU is instantiated.

    Parameters
    ----------
    system : orchestrator.system.System
    h : float
        The macro step [s].
    rates : dict
        ``{component: rate}``.

    Returns
    -------
    str or None
    """
    try:
        ClockHost(system, None, h, rates)
    except SSPError as err:
        return str(err)
    return None


def set_clocks(inst, vrs):
    """fmi3SetClock(vrs, active) on an instance in Event Mode.

    Parameters
    ----------
    inst : orchestrator.fmu.Instance3
    vrs : sequence of int
        Value references of input clocks.
    """
    n = len(vrs)
    inst.call("fmi3SetClock", (ctypes.c_uint * n)(*vrs), n, (ctypes.c_bool * n)(*([True] * n)))


def get_clocks(inst, vrs):
    """The active ones among output clocks ``vrs`` (fmi3GetClock).

    Parameters
    ----------
    inst : orchestrator.fmu.Instance3
    vrs : sequence of int
        Value references of output clocks.

    Returns
    -------
    list of int
    """
    n = len(vrs)
    if not n:
        return []
    values = (ctypes.c_bool * n)()
    inst.call("fmi3GetClock", (ctypes.c_uint * n)(*vrs), n, values)
    return [vr for vr, on in zip(vrs, values) if on]
