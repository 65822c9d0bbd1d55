"""The life cycle of a run's FMU instances: opened, instantiated with their parameters, through
initialization mode, saved and restored, freed; the work folder they are unpacked into; and the
snapshot of a running system (:class:`Snapshot`, a base of the Execution)."""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from dobsim.orchestrator import me


class LifeCycle:
    """The instances of one run, in the system's component order.

    Parameters
    ----------
    workdir : path, optional
        Where the system is unpacked (default: a temporary folder removed by :meth:`close`).
    """

    def __init__(self, workdir=None):
        self.own_workdir = workdir is None
        self.workdir = Path(tempfile.mkdtemp(prefix="dobsim_run_")) if workdir is None else Path(workdir)
        self.instances = {}

    def open(self, system, interface, solver, settings):
        """Load every component's FMU (co-simulation or Model Exchange).

        Parameters
        ----------
        system : orchestrator.system.System
        interface : dict
            {component: 'cs' | 'me'}.
        solver : dict
            The Model Exchange integrator's options (:func:`orchestrator.me.solver_options`).
        settings : orchestrator.options.Settings
            Event Mode and early return may be declined there (FMI 3.0).

        Returns
        -------
        dict
            {component: Instance}.
        """
        for name, comp in system.components.items():
            inst = me.open_instance(name, comp.fmu, None, interface[name], solver)
            if inst.fmi3:  # FMI 3.0 capabilities the run may decline
                inst.event_mode &= settings.event_mode
                inst.early_return_allowed &= settings.early_return
            self.instances[name] = inst
        return self.instances

    def instantiate(self, system, start, stop):
        """Instantiate every instance and set its parameters (FMI 3.0 structural parameters first:
        they size the arrays set after them).

        Parameters
        ----------
        system : orchestrator.system.System
            The components' parameters.
        start, stop : float
            The run's start and stop time [s].
        """
        for name, inst in self.instances.items():
            inst.instantiate(start, stop)
            comp = system.components[name]
            for pname, value in sorted(comp.parameters.items(),
                                       key=lambda kv: comp.fmu.by_name[kv[0]].causality != "structuralParameter"):
                inst.set_value(comp.fmu.by_name[pname], value)

    def enter_initialization(self, drive):
        """Enter initialization mode, each instance's table-driven inputs set right after.

        Parameters
        ----------
        drive : callable
            ``drive(component, None)`` sets the inputs a table drives at the start time.
        """
        for name, inst in self.instances.items():
            inst.enter_initialization()
            drive(name, None)

    def exit_initialization(self):
        """Exit initialization mode."""
        for inst in self.instances.values():
            inst.exit_initialization()

    def save(self):
        """Every FMU's serialized state.

        Returns
        -------
        dict
            {component: state}.
        """
        return {name: inst.get_state() for name, inst in self.instances.items()}

    def restore(self, states, t):
        """Put every FMU back into a saved state (a Model Exchange integrator starts again at ``t``).

        Parameters
        ----------
        states : dict
            As :meth:`save` returns it.
        t : float
            The time of the state [s].
        """
        for name, inst in self.instances.items():
            inst.set_state(states[name])
            if getattr(inst, "interface", "cs") == "me":  # its integrator starts again there
                inst.restart(t)

    def remove_workdir(self):
        """Remove the work folder if this life cycle made it."""
        if self.own_workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def close(self):
        """Free every instance; remove the work folder if this life cycle made it."""
        for inst in self.instances.values():
            inst.free()
        self.remove_workdir()


class Snapshot:
    """An :class:`~orchestrator.execution.Execution`'s snapshots: the master's step ``k``, time
    ``t`` and signals with every FMU's state (its :class:`LifeCycle` ``life``)."""

    def save_state(self):
        """Snapshot of the running system: every FMU's serialized state plus the master's.

        Returns
        -------
        dict
            ``k``, ``t`` [s], ``sig`` (float64, one per signal), ``strings`` and ``fmus`` (``{name: state}``).
        """
        return {"k": self.k, "t": self.t, "sig": self.sig.copy(), "strings": list(self.strings),
                "fmus": self.life.save()}

    def restore_state(self, snapshot):
        """Continue from a snapshot of the same system (after the Execution's ``initialize``).

        Parameters
        ----------
        snapshot : dict
            As :meth:`save_state` returns it.
        """
        self.life.restore(snapshot["fmus"], snapshot["t"])
        self.k, self.t, self.sig[:] = snapshot["k"], snapshot["t"], snapshot["sig"]
        self.strings[:] = snapshot.get("strings", self.strings)
