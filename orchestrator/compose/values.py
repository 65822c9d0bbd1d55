"""A System's parameter values, named parameter sets and experiment, checked as the reader checks bindings."""
from __future__ import annotations

import numpy as np

from dobsim.errors import CompositionError
from dobsim.orchestrator.compose.parts import _raise
from dobsim.orchestrator.problems import Problem
from dobsim.orchestrator.system import EnumItem, Experiment, _bind


class ParameterValues:
    """Parameter values bound inline, named sets (.ssv) and the default experiment of a System."""

    def _binding(self, cname, var, value):
        """(problems, value as written) of a value for cname.var, with the reader's rules."""
        part = self.components[cname]
        arrays = {v.array: v for v in part.fmu.variables if v.array}
        if var in arrays:  # a whole FMI 3.0 array: a row-major value list of its shape
            first = arrays[var]
            values = np.asarray(value)
            if values.shape != first.shape and values.size != first.size:
                return [Problem(self.name, f'parameter "{cname}.{var}"', "ssp-parameter-binding",
                                f"{values.size} values for an array of shape {first.shape}")], value
            P = []
            for item in np.ravel(values)[:1]:
                P += _bind(self.name, cname, part.fmu, first.name, item.item() if hasattr(item, "item") else item)[0]
            return P, values.reshape(first.shape)
        v = part.fmu.by_name.get(var)
        if v is not None and v.type == "Enumeration" and isinstance(value, str):
            P, _ = _bind(self.name, cname, part.fmu, var, EnumItem(value))
            return P, value
        if v is not None and v.type == "Enumeration" and not isinstance(value, bool) and isinstance(value, int):
            names = {val: item for item, val in v.items}
            if value not in names:
                return [Problem(self.name, f'parameter "{cname}.{var}"', "ssp-parameter-binding",
                                f"{value} is not a value of its enumeration ({', '.join(map(str, names))})")], value
        P, _ = _bind(self.name, cname, part.fmu, var, value)
        return P, value

    def _checked(self, values):
        out = {}
        for key, value in values.items():
            cname, dot, var = str(key).partition(".")
            if not dot or not var:
                raise CompositionError(f"parameter {key!r}: expected 'component.variable'")
            self._part(cname)
            P, out[(cname, var)] = self._binding(cname, var, value)
            _raise(P)
        return out

    def parameters(self, values: dict | None = None):
        """Bind parameter (or start) values to the components, inline in the SSD.

        Parameters
        ----------
        values : dict, optional
            ``{"component.variable": value}``: a number, bool, str (String; an Enumeration's item
            name), an int for an Enumeration's value, a nested list / array for an FMI 3.0 array.

        Returns
        -------
        dict
            ``{"component.variable": value}`` of every value bound so far.

        Raises
        ------
        CompositionError
            A value the reader would refuse: no such component or variable, not settable, the
            wrong type, an item not in the enumeration.
        """
        merged = dict(values or {})
        for (cname, var), value in self._checked(merged).items():
            self.components[cname].parameters[var] = value
        return {f"{n}.{v}": x for n, p in self.components.items() for v, x in p.parameters.items()}

    def ssv(self, name: str, values: dict):
        """A named parameter set, written as ``resources/<name>.ssv`` (``dobsim run --ssv``).

        Parameters
        ----------
        name : str
            The set's name (file stem).
        values : dict
            ``{"component.variable": value}``, checked as in :meth:`parameters`.

        Returns
        -------
        System
            self.

        Raises
        ------
        CompositionError
            As for :meth:`parameters`.
        """
        self._checked(values)
        self.parameter_sets[str(name)] = dict(values)
        return self

    def experiment(self, step: float | None = None, stop: float | None = None, start: float | None = None,
                   master: str | None = None, rates: dict | None = None, order=None):
        """Set the default experiment (each argument left None keeps its current value).

        Parameters
        ----------
        step : float, optional
            Communication step [s] (dobsim's annotation).
        stop, start : float, optional
            DefaultExperiment stopTime and startTime [s].
        master : {"gauss-seidel", "jacobi"}, optional
            The master algorithm.
        rates : dict, optional
            ``{component: N}``: it steps every N macro steps.
        order : sequence of str, optional
            Gauss-Seidel order of the components.

        Returns
        -------
        Experiment
            The experiment written.

        Raises
        ------
        CompositionError
            An unknown master, a component that is not in the system, a step or rate that is not positive.
        """
        from dobsim.orchestrator.algorithms import ALGORITHMS
        exp = self._experiment or Experiment()
        if master is not None and master not in ALGORITHMS:
            raise CompositionError(f"master {master!r}: expected one of {', '.join(ALGORITHMS)}")
        if step is not None and not float(step) > 0:
            raise CompositionError(f"step {step!r}: expected a positive number of seconds")
        for comp in list(rates or ()) + list(order or ()):
            self._part(comp)
        if any(int(n) < 1 for n in (rates or {}).values()):
            raise CompositionError(f"rates {rates!r}: expected whole numbers >= 1")
        if start is None and exp.start is None and stop is not None:
            start = 0.0
        self._experiment = Experiment(
            start=exp.start if start is None else float(start), stop=exp.stop if stop is None else float(stop),
            step=exp.step if step is None else float(step), algorithm=master or exp.algorithm,
            divergence_limit=exp.divergence_limit,
            rates=exp.rates if rates is None else {k: int(v) for k, v in rates.items()},
            order=exp.order if order is None else tuple(order))
        return self._experiment
