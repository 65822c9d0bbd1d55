"""What a System writes: the sspwriter model of its SSD and .ssv files, the archive or .ssd, a run
of it from a temporary archive."""
from __future__ import annotations

import os
import tempfile
import zipfile
from dataclasses import replace as _replace
from pathlib import Path, PurePosixPath

from dobsim.errors import CompositionError
from dobsim.orchestrator import sspwriter as W
from dobsim.orchestrator.compose.parts import _WIDE_INTEGERS
from dobsim.orchestrator.system import _elements


class SspWriting:
    """The SSD/SSV model of a System (:mod:`~dobsim.orchestrator.sspwriter`), written or run."""

    @property
    def version(self) -> str:
        """The SSP version :meth:`write` writes: "2.0" when a declared connector or parameter is
        an array or a 32/64-bit unsigned or 64-bit integer, or a connection names one element;
        else "1.0"."""
        wide = any(self._variable(part, n).fmi_type in _WIDE_INTEGERS for part in self.components.values()
                   for n in [*self._declared(part), *part.parameters])
        return "2.0" if wide else W.required_version(self._structure("1.0", {}))  # else only shapes decide

    def _declared(self, part):
        """The port and parameter names the SSD declares for a component."""
        linked = {(c.start_element, c.start_connector) for c in self.connections}
        linked |= {(c.end_element, c.end_connector) for c in self.connections}
        names = []
        for port, vs in part.ports().items():
            v = vs[0]
            if (part.name, port) in linked or (v.causality == "output" and v.type != "Enumeration"):
                names.append(port)
        return names + [p for p in part.parameters if p not in names]

    def _connector(self, part, name, version, units, enums):
        vs = _elements(part.fmu)[name]
        v = vs[0]
        declared = part.declared.get(v.array or v.name)
        shape = v.shape if v.array and len(vs) > 1 or (v.array and name == v.array) else ()
        typ = self._ssp_type(v, version)
        unit = enumeration = None
        if v.type == "Real" and v.unit:
            unit = v.unit
            units.add(unit)
        elif v.type == "Enumeration" and declared is not None and declared.declaredType is not None:
            enumeration = declared.declaredType.name
            enums[enumeration] = v.items
        return W.Connector(name, v.causality, typ, unit, tuple(shape), enumeration=enumeration)

    @staticmethod
    def _ssp_type(v, version):
        if version == "1.0" or v.fmi_type in ("", None):
            return {"Real": "Real", "Integer": "Integer"}.get(v.type, v.type)
        return v.fmi_type

    def _parameter(self, part, name, value, version):
        v = self._variable(part, name)
        declared = part.declared.get(v.array or v.name)
        enumeration = None
        if v.type == "Enumeration":
            enumeration = declared.declaredType.name if declared is not None and declared.declaredType else None
            if not isinstance(value, str):
                value = {val: item for item, val in v.items}[int(value)]
        return W.Parameter(name, value, self._ssp_type(v, version), tuple(v.shape) if v.array == name else (),
                           enumeration)

    def _sources(self):
        """{component: archive path of its FMU}: resources/<file name>, distinct FMUs distinct names."""
        names, sources = {}, {}
        for cname, part in self.components.items():
            fname = part.path.name
            other = names.get(fname)
            if other is not None and other.resolve() != part.path.resolve() and \
                    other.read_bytes() != part.path.read_bytes():
                stem, k = part.path.stem, 2
                while f"{stem}_{k}.fmu" in names:
                    k += 1
                fname = f"{stem}_{k}.fmu"
            names.setdefault(fname, part.path)
            sources[cname] = f"resources/{fname}"
        return sources

    def _structure(self, version, sources):
        units, enums, comps = set(), {}, []
        for cname, part in self.components.items():
            ports = part.ports()
            connectors = [self._connector(part, n, version, units, enums) for n in self._declared(part) if n in ports]
            values = [self._parameter(part, n, v, version) for n, v in part.parameters.items()]
            for p in values:  # a bound parameter is declared too (kind parameter); an input's value is its start
                if p.name not in ports:
                    connectors.append(W.Connector(p.name, "parameter", p.type, None, p.dimensions,
                                                  enumeration=p.enumeration))
                if p.enumeration:
                    enums[p.enumeration] = self._variable(part, p.name).items
            comps.append(W.Component(cname, sources.get(cname, f"resources/{part.path.name}"), connectors,
                                     W.ParameterSet(f"{cname} parameters", values) if values else None))
        definitions = {u.name: u for p in self.components.values() for u in p.fmu.md.unitDefinitions}
        return W.SystemStructure(self.name, comps, list(self.connections), self._experiment, self.description,
                                 generation_tool="dobsim.System", units=[_unit(u, definitions) for u in sorted(units)],
                                 enumerations=[W.Enumeration(e, tuple(items)) for e, items in enums.items()])

    @staticmethod
    def _variable(part, name):
        """The Variable of a scalar, or the first element of an FMI 3.0 array."""
        return next((v for v in part.fmu.variables if v.array == name), None) or part.fmu.by_name[name]

    def structure(self, version: str | None = None) -> W.SystemStructure:
        """The sspwriter model of what :meth:`write` writes.

        Parameters
        ----------
        version : {"1.0", "2.0"}, optional
            Default: :attr:`version`.

        Returns
        -------
        sspwriter.SystemStructure
            Components (sources ``resources/<FMU file>``), connectors, inline parameter sets,
            connections, units, enumerations, experiment.
        """
        return self._structure(version or self.version, self._sources())

    def _ssv_sets(self, version):
        out = {}
        for name, values in self.parameter_sets.items():
            params = []
            for key, value in values.items():
                cname, _, var = key.partition(".")
                p = self._parameter(self.components[cname], var, value, version)
                params.append(_replace(p, name=key))
            out[name] = W.ParameterSet(name, params)
        return out

    def write(self, path, version: str | None = None) -> Path:
        """Write the system: an .ssp archive (SSD, FMUs and .ssv files packed) or an .ssd file.

        Parameters
        ----------
        path : str or pathlib.Path
            ``*.ssp``: ``SystemStructure.ssd`` at the root, the FMUs and the named parameter sets
            under ``resources/``. ``*.ssd``: the SSD alone, its sources the FMUs' paths relative
            to its folder, the .ssv files beside it.
        version : {"1.0", "2.0"}, optional
            Default: :attr:`version` (1.0 where every port is a scalar).

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        CompositionError
            A system without components, or a file name that is neither .ssp nor .ssd.
        DescriptionError
            What the chosen SSP version cannot say (an array in SSP 1.0 ...).
        """
        path = Path(path)
        if not self.components:
            raise CompositionError(f"system {self.name!r}: no components to write")
        version = version or self.version
        suffix = path.suffix.lower()
        if suffix not in (".ssp", ".ssd"):
            raise CompositionError(f"{path}: expected an .ssp archive or an .ssd file")
        sets = {n: W.to_bytes(s, version) for n, s in self._ssv_sets(version).items()}
        path.parent.mkdir(parents=True, exist_ok=True)
        if suffix == ".ssd":
            sources = {n: PurePosixPath(Path(os.path.relpath(p.path.resolve(), path.parent.resolve())).as_posix())
                       .as_posix() for n, p in self.components.items()}
            path.write_bytes(W.to_bytes(self._structure(version, sources), version))
            for name, data in sets.items():
                (path.parent / f"{name}.ssv").write_bytes(data)
            return path
        sources = self._sources()
        ssd = W.to_bytes(self._structure(version, sources), version)
        fd, part = tempfile.mkstemp(dir=path.parent, suffix=".part")
        os.close(fd)
        try:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("SystemStructure.ssd", ssd)
                done = set()
                for cname, src in sources.items():
                    if src not in done:
                        z.write(self.components[cname].path, src)
                        done.add(src)
                files = {**self.ssv_files, **{f"resources/{n}.ssv": data for n, data in sets.items()}}
                for name, data in files.items():  # a set made here replaces the archive's of its name
                    z.writestr(name, data)
            os.replace(part, path)
        finally:
            Path(part).unlink(missing_ok=True)
        return path

    def simulate(self, options=None, **kwargs):
        """Run the system without writing it anywhere the user sees (a temporary archive).

        Parameters
        ----------
        options : RunOptions, optional
            As for :func:`dobsim.simulate`.
        **kwargs
            :func:`dobsim.simulate`'s keywords (``parameters``, ``out_dir``, ``step``, ``stop``
            ...); ``ssv`` may name the sets of :meth:`ssv`; ``layout=True`` with ``out_dir``
            also writes ``layout.foxglove.json`` there.

        Returns
        -------
        Result
            As :func:`dobsim.simulate` returns it.

        Raises
        ------
        SSPError, SimulationError
            As for :func:`dobsim.simulate`.
        """
        from dobsim.orchestrator.execution import simulate
        layout = kwargs.pop("layout", False)
        with tempfile.TemporaryDirectory(prefix="dobsim-system-") as tmp:
            ssp = self.write(Path(tmp) / f"{self.name}.ssp")
            ssv = []
            for s in kwargs.pop("ssv", ()) or ():
                if str(s) in self.parameter_sets:
                    target = Path(tmp) / f"{s}.ssv"
                    target.write_bytes(W.to_bytes(self._ssv_sets(self.version)[str(s)]))
                    s = target
                ssv.append(s)
            result = simulate(ssp, options, ssv=ssv, **kwargs)
        if layout and kwargs.get("out_dir") is not None:
            from dobsim.orchestrator.layout import write_layout
            write_layout(self, Path(kwargs["out_dir"]) / "layout.foxglove.json")
        return result


def _unit(name, definitions):
    u = definitions.get(name)
    base = u.baseUnit if u is not None else None
    if base is None:
        return W.Unit(name)
    return W.Unit(name, {k: int(getattr(base, k, 0) or 0) for k in W.BASE_UNITS},
                  float(getattr(base, "factor", 1.0) or 1.0), float(getattr(base, "offset", 0.0) or 0.0))
