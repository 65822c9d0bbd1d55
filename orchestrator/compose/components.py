"""Adding, removing and replacing a System's components."""
from __future__ import annotations

from dataclasses import replace as _replace
from pathlib import Path

from dobsim.errors import CompositionError
from dobsim.orchestrator.compose.parts import _Part, _raise
from dobsim.orchestrator.fmumodel import read_fmu


class ComponentEditing:
    """The components of a System (``self.components``, ``self.connections``, ``self.parameter_sets``,
    ``self._experiment``): add, remove, replace, look one up."""

    def _read(self, name, fmu):
        model, problems = read_fmu(Path(fmu), str(fmu))
        _raise(problems)
        return _Part(name, fmu, model)

    def add(self, name: str, fmu, parameters: dict | None = None):
        """Add a component: read its FMU and declare its ports.

        Parameters
        ----------
        name : str
            The component's name (unique, without '.').
        fmu : str or pathlib.Path
            The FMU file (FMI 2.0 or 3.0, co-simulation).
        parameters : dict, optional
            ``{variable: value}`` bound to it (see :meth:`parameters`).

        Returns
        -------
        System
            self, to chain calls.

        Raises
        ------
        CompositionError
            A name already used or with a '.', an FMU that cannot be read, a bad parameter.
        """
        name = str(name)
        if not name or "." in name or "[" in name:
            raise CompositionError(f"component name {name!r}: expected a non-empty name without '.' or '['")
        if name in self.components:
            raise CompositionError(f"system {self.name!r}: a component named {name!r} already exists")
        self.components[name] = self._read(name, fmu)
        try:
            self.parameters({f"{name}.{k}": v for k, v in (parameters or {}).items()})
        except CompositionError:
            del self.components[name]
            raise
        return self

    def remove(self, name: str):
        """Remove a component with its connections, parameter values and rates.

        Parameters
        ----------
        name : str
            The component.

        Returns
        -------
        System
            self.

        Raises
        ------
        CompositionError
            No such component.
        """
        self._part(name)
        del self.components[name]
        self.connections = [c for c in self.connections if name not in (c.start_element, c.end_element)]
        for values in self.parameter_sets.values():
            for key in [k for k in values if k.partition(".")[0] == name]:
                del values[key]
        if self._experiment is not None:
            self._experiment = _replace(self._experiment, rates={k: v for k, v in self._experiment.rates.items()
                                                                 if k != name},
                                        order=tuple(c for c in self._experiment.order if c != name))
        return self

    def replace(self, name: str, fmu):
        """Swap a component's FMU, keeping its name, connections and parameter values.

        Parameters
        ----------
        name : str
            The component.
        fmu : str or pathlib.Path
            The new FMU file.

        Returns
        -------
        System
            self.

        Raises
        ------
        CompositionError
            The new FMU lacks a connected port or a bound parameter, or a connection or value no
            longer fits it (nothing is changed then).
        """
        old = self._part(name)
        new = self._read(name, fmu)
        new.parameters = dict(old.parameters)
        self.components[name] = new
        try:
            self._check_all()
        except CompositionError:
            self.components[name] = old
            raise
        return self

    def _part(self, name):
        if name not in self.components:
            raise CompositionError(f"system {self.name!r}: no component {name!r} "
                                   f"(components: {', '.join(self.components) or 'none'})")
        return self.components[name]
