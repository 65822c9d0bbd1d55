"""The FMI 3.0 strategy of the build (:mod:`dobsim.fmus.tooling.pipeline`): every wrapper in fmus/
also into an FMI 3.0 co-simulation FMU (pythonfmu3).

The FMU's class is :func:`fmus._fmi3.fmi3_class` of the wrapper (same ports, same code).
pythonfmu3 0.3.4 writes the archive; its modelDescription.xml is then completed, as
:mod:`dobsim.fmus.tooling.fmi2` does for FMI 2.0: the independent variable's unit, units with SI
base-unit exponents, descriptions, start values written as the FMI 2.0 FMUs write them
(``%.16g``; pythonfmu3 would cut an array start longer than 1,000 characters to its first
character), ``canHandleVariableCommunicationStepSize`` (pythonfmu3 copies another flag's
value into it), and a ModelStructure whose ``Output`` and ``InitialUnknown`` elements list
their true dependencies (pythonfmu3 writes none). Every FMU bundles what the FMI 2.0 FMU
bundles, plus ``fmus/_fmi3.py`` and pythonfmu's Python sources (the wrappers' base class
imports pythonfmu); the native-host entry library and shim are added as for FMI 2.0. The entry
module pythonfmu3 loads only imports the implementation module and defers any exception of that
import (a missing requirement, say) to the slave's creation, where pythonfmu3 logs it and
fmi3Instantiate* returns NULL: pythonfmu3 0.3.4 crashes the host on an exception at import.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from lxml import etree
from pythonfmu3.builder import FmuBuilder

from dobsim.fmus.tooling import deps, pipeline
from dobsim.fmus.tooling import fmi2 as build
from dobsim.fmus.tooling.fmi2 import BASE_UNITS

IMPL_TAIL = '''

# --- FMI 3.0: the wrapper above as an FMI 3.0 co-simulation slave (fmus/_fmi3.py) ---
from dobsim.fmus._fmi3 import fmi3_class

_Slave = fmi3_class({model})
'''

ENTRY = '''"""{model} FMU (FMI 3.0): the wrapper {source}, as written by dobsim build."""
from pythonfmu3 import Fmi3Slave

try:
    from {model}_fmi3_impl import _Slave
except Exception as _err:
    # e.g. a missing requirement (the message names it and resources/requirements.txt): raised
    # when the slave is made, where pythonfmu3 logs it and fmi3Instantiate* returns NULL; an
    # exception while pythonfmu3 imports this module would crash the host (pythonfmu3 0.3.4)
    _message = str(_err) if isinstance(_err, ImportError) else f"{{type(_err).__name__}}: {{_err}}"

    class _Slave:
        def __init__(self, *args, **kwargs):
            raise ImportError(_message)


# pythonfmu3 finds the FMU class by a regex on this file that wants Fmi3Slave among its bases
class {model}(_Slave, Fmi3Slave):
    """The wrapper {source} as an FMI 3.0 co-simulation slave."""
'''


def _entry_script(model, source_path, cls, args, stage, private, needed):
    """The module pythonfmu3 loads, ``<model>_fmi3.py``, and the module it imports,
    ``<model>_fmi3_impl.py``: the FMI 2.0 entry module (the wrapper's source behind the
    requirement check) plus the FMI 3.0 class made from its wrapper class.

    Both are named after the model with a suffix (the FMU keeps the model identifier): a
    process that loads both FMUs of a model must not find one's module cached in sys.modules
    under the other's name. Returns (entry script, implementation module)."""
    script = build._entry_script(model, source_path, cls, args, stage, private, needed)
    impl = script.with_name(f"{model}_fmi3_impl.py")
    impl.write_text(script.read_text().replace("(pythonfmu deploy -f", "(pythonfmu3 deploy -f")
                    + deps.rewrite_imports(IMPL_TAIL.format(model=model), private))
    script.unlink()
    entry = stage / f"{model}_fmi3.py"
    entry.write_text(ENTRY.format(model=model, source=source_path.name))
    return entry, impl


def _start(values, integer):
    return " ".join(str(int(v)) if integer else f"{v:.16g}" for v in np.ravel(values))


def complete_model_description3(xml: bytes, cls) -> bytes:
    """Add units, descriptions, start values and a full ModelStructure to pythonfmu3's XML."""
    root = etree.fromstring(xml, etree.XMLParser(resolve_entities=False, no_network=True,
                                                 remove_blank_text=True))
    root.set("description", cls.description or cls.__name__)
    root.find("CoSimulation").set("canHandleVariableCommunicationStepSize", "true")
    meta = {item.name: (group, item) for group in ("parameters", "inputs", "outputs")
            for item in getattr(cls, group)}
    variables = list(root.find("ModelVariables"))
    used_units = {"s"}  # time
    vr_of = {v.get("name"): v.get("valueReference") for v in variables}
    for var in variables:
        if var.get("causality") == "independent":
            continue
        group, item = meta[var.get("name")]
        var.set("description", item.description or item.name)
        if item.unit and var.tag == "Float64":
            var.set("unit", item.unit)
            used_units.add(item.unit)
        if group != "outputs":
            shape = tuple(np.shape(item.start)) if group == "parameters" else tuple(item.shape)
            start = np.broadcast_to(np.asarray(item.start, dtype=float), shape)
            var.set("start", _start(start, var.tag == "Int32"))

    units = etree.Element("UnitDefinitions")
    for name in sorted(used_units):
        unit = etree.SubElement(units, "Unit", name=name)
        exps = BASE_UNITS.get(name)
        if exps:
            etree.SubElement(unit, "BaseUnit", **{k: str(v) for k, v in exps.items()})
    old_units = root.find("UnitDefinitions")
    if old_units is not None:
        root.remove(old_units)
    root.find("CoSimulation").addnext(units)

    old = root.find("ModelStructure")
    structure = etree.Element("ModelStructure")
    parameters = [vr_of[p.name] for p in cls.parameters]
    for tag, extra in (("Output", []), ("InitialUnknown", parameters)):
        for out in cls.outputs:
            deps = sorted({*(vr_of[name] for name in out.depends), *extra}, key=int)
            etree.SubElement(structure, tag, valueReference=vr_of[out.name],
                             dependencies=" ".join(deps), dependenciesKind=" ".join(["dependent"] * len(deps)))
    old.getparent().replace(old, structure)
    etree.indent(root, space="  ")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def entry_files(model, source_path, cls, args, stage, private, needed):
    """FMI 3.0: the entry script pythonfmu3 loads, and as further project files the module it
    imports and pythonfmu's Python sources (the wrappers' base class imports pythonfmu)."""
    import pythonfmu
    (stage / "pkg" / "pythonfmu").mkdir(parents=True)
    for src in Path(pythonfmu.__file__).parent.glob("*.py"):
        shutil.copy2(src, stage / "pkg" / "pythonfmu" / src.name)
    script, impl = _entry_script(model, source_path, cls, args, stage, private, needed)
    return script, [stage / "pkg" / "pythonfmu", impl]


FMI3 = pipeline.Standard(
    version="3.0", build_fmu=FmuBuilder.build_FMU, entry=entry_files, complete=complete_model_description3,
    capabilities=dict(canGetAndSetFMUState=True, canSerializeFMUState=True,
                      canHandleVariableCommunicationStepSize=True),
    extra_modules=("dobsim.fmus._fmi3",))


def build_fmu3(model, out_dir, classes=None):
    """Build the FMI 3.0 FMU of the component ``model`` into out_dir; returns its path."""
    return pipeline.build(model, out_dir, FMI3, classes)


def build_all3(out_dir, names=None, progress=print):
    """Build the FMI 3.0 FMUs of the named components (all when names is empty) into out_dir."""
    return pipeline.build_all(out_dir, FMI3, names, progress)
