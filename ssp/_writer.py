"""Write SSP 1.0 system sources (.ssd, .ssv) from a short Python description.

Connectors and units are read from the wrapper classes in fmus/, so what is written always
matches the built FMUs; the files are written by dobsim.orchestrator.sspwriter. Used by the
``make.py`` of each folder; not needed to run a system.

    s = System("s1", "Liu 2024, scenario S1", stop=20, step=1e-4, master="gauss-seidel")
    s.component("plant", "ContinuumArm", {"c0": 0.0, "x0": [1, 1, 1]})
    s.component("ctrl", "Liu2024Controller")
    s.connect("plant.y", "ctrl.z")               # vectors connect element-wise
    s.write(Path(__file__).parent / "s1.ssd")
"""
from __future__ import annotations

import numpy as np

from dobsim.fmus._component import indices
from dobsim.orchestrator import sspwriter
from dobsim.orchestrator.sspwriter import (Component, Connection, Connector, Experiment, Parameter, ParameterSet,
                                           SystemStructure)

_classes = None


def _component_class(model):
    global _classes
    if _classes is None:
        from dobsim.fmus.tooling.pipeline import component_classes
        _classes = component_classes()
    try:
        return _classes[model][1]
    except KeyError:
        raise KeyError(f"unknown FMU model {model!r}; known: {', '.join(sorted(_classes))}") from None


def _expand(cls, name):
    """'y' -> ['y[1]', 'y[2]'] for a vector port, ['y'] for a scalar or an indexed name."""
    if "[" in name:
        return [name]
    for group in (cls.inputs, cls.outputs, cls.parameters):
        for item in group:
            if item.name == name:
                shape = item.shape if hasattr(item, "shape") else np.shape(item.start)
                return [name + sfx for _, sfx in indices(tuple(shape))]
    raise KeyError(f"{cls.__name__} has no variable {name!r}")


def parameter_values(cls, values):
    """Flatten {name: scalar|array} to {'A[1,2]': float} for the wrapper class."""
    flat = {}
    for name, value in values.items():
        arr = np.asarray(value, dtype=float)
        names = _expand(cls, name)
        if len(names) == 1 and arr.ndim == 0:
            flat[names[0]] = float(arr)
        else:
            par = next((p for p in cls.parameters if p.name == name), None)
            if par is None or tuple(np.shape(par.start)) != arr.shape:
                raise ValueError(f"{cls.__name__}.{name}: expected shape "
                                 f"{np.shape(par.start) if par else '?'}, got {arr.shape}")
            for (ix, sfx) in indices(arr.shape):
                flat[name + sfx] = float(arr[ix])
    return flat


def _is_integer(cls, flat_name):
    base = flat_name.split("[")[0]
    return any(p.name == base and p.integer for p in cls.parameters)


class System:
    def __init__(self, name, description, stop, step, start=0.0, master="gauss-seidel",
                 rates=None, order=None, divergence_limit=1e8):
        # the paper systems keep the limit every system had before dobsim 0.3 (none by default now)
        self.name, self.description = name, description
        self.divergence_limit = divergence_limit
        self.start, self.stop, self.step, self.master = start, stop, step, master
        self.rates, self.order = dict(rates or {}), list(order or [])
        self.components, self.connections = {}, []

    def component(self, name, model, params=None):
        cls = _component_class(model)
        self.components[name] = (model, cls, parameter_values(cls, params or {}))
        return self

    def connect(self, src, dst, factor=None, offset=None):
        (sc, sv), (dc, dv) = src.split(".", 1), dst.split(".", 1)
        s_names = _expand(self.components[sc][1], sv)
        d_names = _expand(self.components[dc][1], dv)
        if len(s_names) != len(d_names):
            raise ValueError(f"{src} has {len(s_names)} elements, {dst} has {len(d_names)}")
        for a, b in zip(s_names, d_names):
            self.connections.append((sc, a, dc, b, factor, offset))
        return self

    def structure(self):
        """The system as sspwriter's model (SSP 1.0: vectors as their elements 'q[1]', 'q[2]')."""
        components = []
        for cname, (model, cls, flat) in self.components.items():
            # only connected inputs are declared: an input the SSD leaves open keeps its start
            # value everywhere (FMPy's SSP runner mis-wires a declared but open input)
            fed = {b for _, _, dc, b, _, _ in self.connections if dc == cname}
            connectors = [Connector(item.name + sfx, kind, unit=item.unit or None, description=item.description)
                          for kind, group in (("input", cls.inputs), ("output", cls.outputs)) for item in group
                          for _, sfx in indices(tuple(item.shape)) if kind == "output" or item.name + sfx in fed]
            for pname in flat:
                par = next(p for p in cls.parameters if p.name == pname.split("[")[0])
                connectors.append(Connector(pname, "parameter", "Integer" if par.integer else "Real",
                                            None if par.integer else par.unit or None, description=par.description))
            values = [Parameter(n, v, "Integer" if _is_integer(cls, n) else "Real") for n, v in flat.items()]
            components.append(Component(cname, f"resources/{model}.fmu", connectors,
                                        ParameterSet(f"{cname} parameters", values) if flat else None, cls.description))
        connections = [Connection(sc, a, dc, b, factor=factor, offset=offset)
                       for sc, a, dc, b, factor, offset in self.connections]
        experiment = Experiment(start=self.start, stop=self.stop, step=self.step, algorithm=self.master,
                                divergence_limit=self.divergence_limit, rates=dict(self.rates), order=tuple(self.order))
        return SystemStructure(self.name, components, connections, experiment, self.description,
                               "dobsim ssp._writer")

    def write(self, path):
        return sspwriter.write(self.structure(), path, "1.0")


def write_ssv(path, name, values, integers=()):
    """Write a parameter set {'component.variable': value} (arrays are flattened).

    Names ending in 'seed' and the names listed in ``integers`` are written as ssv:Integer."""
    flat = {}
    for key, value in values.items():
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            flat[key] = float(arr)
        else:
            for ix, sfx in indices(arr.shape):
                flat[key + sfx] = float(arr[ix])
    kind = {key: "Integer" if key.rsplit(".", 1)[-1] == "seed" or key in integers else "Real" for key in flat}
    values = ParameterSet(name, [Parameter(key, value, kind[key]) for key, value in flat.items()])
    return sspwriter.write(values, path, "1.0")
