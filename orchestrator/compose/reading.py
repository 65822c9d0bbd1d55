"""A System read back from an .ssp, .ssd or .fmu, and described as plain data (``dobsim info``)."""
from __future__ import annotations

import shutil
import tempfile
import weakref
from pathlib import Path, PurePosixPath

import numpy as np

from dobsim.errors import CompositionError
from dobsim.orchestrator import sspwriter as W


def read_system(cls, path):
    """``cls.read(path)``: see :meth:`System.read <dobsim.orchestrator.compose.System.read>`."""
    path = Path(path)
    label = str(path)
    if path.suffix.lower() == ".fmu":
        return cls(path.stem).add(path.stem, path)
    ssd_path, ssd_label, root, tmp = _ssd_of(path, label)
    if not ssd_path.is_file():
        raise CompositionError(f"{label}: no SystemStructure.ssd at the archive root")
    model = W.parse(ssd_path.read_bytes(), ssd_label)
    if not isinstance(model, W.SystemStructure):
        raise CompositionError(f"{label}: an .ssv file, not a system")
    s = cls(model.name, model.description)
    if tmp is not None:  # the extracted FMUs live as long as the System
        s._tmp = weakref.finalize(s, shutil.rmtree, tmp, ignore_errors=True)
    for comp in model.components:
        fmu = root / PurePosixPath(comp.source)
        if not fmu.is_file():
            raise CompositionError(f'{ssd_label}: component "{comp.name}": source "{comp.source}" not found')
        s.add(comp.name, fmu)
        if comp.parameters is not None:
            s.parameters({f"{comp.name}.{p.name}": _plain(p.value) for p in comp.parameters.parameters})
    for con in model.connections:
        s.connect(_end_text(con.start_element, con.start_connector, con.start_indices),
                  _end_text(con.end_element, con.end_connector, con.end_indices),
                  factor=con.factor, offset=con.offset)
    s._experiment = model.experiment
    # an archive's .ssv files may name other systems' components (a paper folder's variants):
    # kept as they are, written back unchanged (``dobsim run --ssv`` checks them when used)
    for ssv in sorted(root.rglob("*.ssv")) if tmp is not None else ():
        s.ssv_files[ssv.relative_to(root).as_posix()] = ssv.read_bytes()
    return s


def _ssd_of(path, label):
    """(SSD path, its label in messages, the folder sources resolve in, the extraction folder or None)."""
    from dobsim.orchestrator import archive
    if path.suffix.lower() != ".ssp":
        return path, label, path.parent, None
    tmp = tempfile.mkdtemp(prefix="dobsim-read-")
    root = archive.safe_extract(path, Path(tmp), label)
    return root / "SystemStructure.ssd", f"{label}:SystemStructure.ssd", root, tmp


def _end_text(element, connector, indices):
    """'comp.var' or 'comp.var[i,j]', as :meth:`System.connect` takes it."""
    return f"{element}.{connector}" + (f"[{','.join(map(str, indices))}]" if indices else "")


def describe_system(system):
    """``system.describe()``: see :meth:`System.describe <dobsim.orchestrator.compose.System.describe>`."""
    exp = system._experiment
    return {
        "name": system.name, "description": system.description, "ssp_version": system.version,
        "components": [{"name": n, "fmu": p.path.name, "fmi_version": p.fmu.fmi_version,
                        "model": p.fmu.md.modelName,
                        "inputs": [k for k, vs in p.ports().items() if vs[0].causality == "input"],
                        "outputs": [k for k, vs in p.ports().items() if vs[0].causality == "output"],
                        "parameters": {k: _jsonable(v) for k, v in p.parameters.items()}}
                       for n, p in system.components.items()],
        "connections": [{"start": f"{c.start_element}.{c.start_connector}",
                         "end": f"{c.end_element}.{c.end_connector}",
                         "start_indices": list(c.start_indices), "end_indices": list(c.end_indices),
                         "factor": c.factor, "offset": c.offset, "text": str(c)} for c in system.connections],
        "parameter_sets": {**{n: {k: _jsonable(v) for k, v in vals.items()}
                              for n, vals in system.parameter_sets.items()},
                           **{n: _set_values(data, n) for n, data in system.ssv_files.items()}},
        "experiment": None if exp is None else {
            "start": exp.start, "stop": exp.stop, "step": exp.step, "master": exp.algorithm,
            "divergence_limit": exp.divergence_limit, "rates": dict(exp.rates), "order": list(exp.order)},
    }


def _set_values(data, label):
    """{name: value} of an .ssv file (values as JSON takes them)."""
    return {p.name: _jsonable(p.value) for p in W.parse(data, label).parameters}


def _plain(value):
    return value.tolist() if isinstance(value, np.ndarray) else value


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value
