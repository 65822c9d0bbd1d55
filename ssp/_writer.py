"""Write SSP 1.0 system sources (.ssd, .ssv) from a short Python description.

Connectors and units are read from the wrapper classes in fmus/, so what is written always
matches the built FMUs. Used by the ``make.py`` of each folder; not needed to run a system.

    s = System("s1", "Liu 2024, scenario S1", stop=20, step=1e-4, master="gauss-seidel")
    s.component("plant", "ContinuumArm", {"c0": 0.0, "x0": [1, 1, 1]})
    s.component("ctrl", "Liu2024Controller")
    s.connect("plant.y", "ctrl.z")               # vectors connect element-wise
    s.write(Path(__file__).parent / "s1.ssd")
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from lxml import etree

from dobsim.fmus._component import indices

from dobsim.orchestrator._xml import DOBSIM_ANNOTATION, NS as NSMAP, SSC, SSD, SSV, DOBSIM_NS as DOBSIM

_classes = None


def _component_class(model):
    global _classes
    if _classes is None:
        from dobsim.fmus.tooling.fmi2 import component_classes
        _classes = component_classes()
    try:
        return _classes[model][1]
    except KeyError:
        raise KeyError(f"unknown FMU model {model!r}; known: {', '.join(sorted(_classes))}") from None


def _q(ns, tag):
    return f"{{{ns}}}{tag}"


def _fmt(value):
    return repr(float(value))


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


def _parameter_set(parent, name, flat, cls_of=None):
    ps = etree.SubElement(parent, _q(SSV, "ParameterSet"), version="1.0", name=name, nsmap={"ssv": SSV})
    params = etree.SubElement(ps, _q(SSV, "Parameters"))
    for pname, value in flat.items():
        p = etree.SubElement(params, _q(SSV, "Parameter"), name=pname)
        is_int = cls_of is not None and cls_of(pname)
        if is_int:
            etree.SubElement(p, _q(SSV, "Integer"), value=str(int(value)))
        else:
            etree.SubElement(p, _q(SSV, "Real"), value=_fmt(value))
    return ps


def _is_integer(cls, flat_name):
    base = flat_name.split("[")[0]
    return any(p.name == base and p.integer for p in cls.parameters)


class System:
    def __init__(self, name, description, stop, step, start=0.0, master="gauss-seidel",
                 rates=None, order=None, divergence_limit=None):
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

    def element(self):
        root = etree.Element(_q(SSD, "SystemStructureDescription"), nsmap=NSMAP, version="1.0",
                             name=self.name, description=self.description,
                             generationTool="dobsim ssp._writer")
        system = etree.SubElement(root, _q(SSD, "System"), name=self.name, description=self.description)
        elements = etree.SubElement(system, _q(SSD, "Elements"))
        for cname, (model, cls, flat) in self.components.items():
            comp = etree.SubElement(elements, _q(SSD, "Component"), name=cname,
                                    type="application/x-fmu-sharedlibrary",
                                    source=f"resources/{model}.fmu", description=cls.description)
            conns = etree.SubElement(comp, _q(SSD, "Connectors"))
            # only connected inputs are declared: an input the SSD leaves open keeps its start
            # value everywhere (FMPy's SSP runner mis-wires a declared but open input)
            fed = {b for _, _, dc, b, _, _ in self.connections if dc == cname}
            for kind, group in (("input", cls.inputs), ("output", cls.outputs)):
                for item in group:
                    for _, sfx in indices(tuple(item.shape)):
                        if kind == "input" and item.name + sfx not in fed:
                            continue
                        c = etree.SubElement(conns, _q(SSD, "Connector"), name=item.name + sfx, kind=kind,
                                             description=item.description)
                        real = etree.SubElement(c, _q(SSC, "Real"))
                        if item.unit:
                            real.set("unit", item.unit)
            for pname in flat:
                par = next(p for p in cls.parameters if p.name == pname.split("[")[0])
                c = etree.SubElement(conns, _q(SSD, "Connector"), name=pname, kind="parameter",
                                     description=par.description)
                t = etree.SubElement(c, _q(SSC, "Integer" if par.integer else "Real"))
                if par.unit and not par.integer:
                    t.set("unit", par.unit)
            if flat:
                pbs = etree.SubElement(comp, _q(SSD, "ParameterBindings"))
                pb = etree.SubElement(pbs, _q(SSD, "ParameterBinding"))
                vals = etree.SubElement(pb, _q(SSD, "ParameterValues"))
                _parameter_set(vals, f"{cname} parameters", flat, lambda n, c=cls: _is_integer(c, n))
        if self.connections:
            cons = etree.SubElement(system, _q(SSD, "Connections"))
            for sc, a, dc, b, factor, offset in self.connections:
                con = etree.SubElement(cons, _q(SSD, "Connection"), startElement=sc, startConnector=a,
                                       endElement=dc, endConnector=b)
                if factor is not None or offset is not None:
                    etree.SubElement(con, _q(SSC, "LinearTransformation"),
                                     factor=_fmt(1.0 if factor is None else factor),
                                     offset=_fmt(0.0 if offset is None else offset))
        exp = etree.SubElement(root, _q(SSD, "DefaultExperiment"), startTime=_fmt(self.start),
                               stopTime=_fmt(self.stop))
        anns = etree.SubElement(exp, _q(SSD, "Annotations"))
        ann = etree.SubElement(anns, _q(SSC, "Annotation"), type=DOBSIM_ANNOTATION)
        m = etree.SubElement(ann, f"{{{DOBSIM}}}Master", nsmap={"dobsim": DOBSIM},
                             algorithm=self.master, step=_fmt(self.step))
        if self.divergence_limit is not None:
            m.set("divergenceLimit", _fmt(self.divergence_limit))
        for comp, every in self.rates.items():
            etree.SubElement(m, f"{{{DOBSIM}}}Rate", component=comp, every=str(int(every)))
        if self.order:
            etree.SubElement(m, f"{{{DOBSIM}}}Order").text = " ".join(self.order)
        return root

    def write(self, path):
        write_xml(self.element(), path)
        return Path(path)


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
    root = etree.Element(_q(SSV, "ParameterSet"), nsmap={"ssv": SSV}, version="1.0", name=name)
    params = etree.SubElement(root, _q(SSV, "Parameters"))
    for pname, value in flat.items():
        p = etree.SubElement(params, _q(SSV, "Parameter"), name=pname)
        if pname.rsplit(".", 1)[-1] == "seed" or pname in integers:
            etree.SubElement(p, _q(SSV, "Integer"), value=str(int(value)))
        else:
            etree.SubElement(p, _q(SSV, "Real"), value=_fmt(value))
    write_xml(root, path)
    return Path(path)


def write_xml(root, path):
    etree.indent(root, space="  ")
    Path(path).write_bytes(etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True))
