"""The FMI 2.0 strategy of the build (:mod:`dobsim.fmus.tooling.pipeline`): every wrapper in fmus/
into an FMI 2.0 co-simulation FMU.

pythonfmu writes the archive; this module then rewrites its modelDescription.xml so
that it is complete: units (with SI base-unit exponents), descriptions, and a
ModelStructure whose Outputs list their true input dependencies and whose
InitialUnknowns are present (pythonfmu writes neither). Every FMU bundles only the project
modules its wrapper imports (directly or through others), and resources/requirements.txt
lists exactly the third-party distributions those modules import, pinned to the versions
the build used (see :mod:`dobsim.fmus.tooling.deps`; ``pythonfmu deploy`` installs it). A missing package
makes fmi2Instantiate fail with a message naming it and that file (see PREAMBLE). The
linux64 binary gets the native-host loader and shim (see :mod:`dobsim.fmus.tooling.native`).
"""
from __future__ import annotations

import re
import sys

from lxml import etree
from pythonfmu import Fmi2Slave as Slave
from pythonfmu.builder import FmuBuilder

from dobsim.fmus.tooling import deps, pipeline

# SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) of the units the wrappers use
BASE_UNITS = {
    "m": dict(m=1), "s": dict(s=1), "kg": dict(kg=1), "rad": dict(rad=1), "1/m": dict(m=-1),
    "N": dict(kg=1, m=1, s=-2), "N.m": dict(kg=1, m=2, s=-2), "N/m": dict(kg=1, s=-2),
    "N.s/m": dict(kg=1, s=-1), "m/s": dict(m=1, s=-1), "m/s2": dict(m=1, s=-2),
    "rad/s": dict(rad=1, s=-1), "rad/s2": dict(rad=1, s=-2), "1/s": dict(s=-1),
    "1/(m.s)": dict(m=-1, s=-1), "1/(m.s2)": dict(m=-1, s=-2), "kg.m2": dict(kg=1, m=2),
    "N.m.s/rad": dict(kg=1, m=2, s=-1, rad=-1), "N.m/rad": dict(kg=1, m=2, s=-2, rad=-1),
    "1/s2": dict(s=-2), "1/s3": dict(s=-3), "V": dict(kg=1, m=2, s=-3, A=-1),
}


PREAMBLE = '''"""{model} FMU: the wrapper {source}, as written by dobsim build."""
{future}import importlib as _importlib
import sys as _sys

# The third-party packages this FMU's code imports (resources/requirements.txt). A missing
# one fails fmi2Instantiate with this message (pythonfmu logs it through the FMI logger).
for _module, _requirement in {requirements!r}:
    try:
        _importlib.import_module(_module)
    except ImportError as _err:
        raise ImportError(
            f"{model}.fmu needs the Python package {{_requirement}} (import {{_module}}: {{_err}}) "
            f"in the Python at {{_sys.prefix}}: install the FMU's resources/requirements.txt "
            f"(pythonfmu deploy -f {model}.fmu, or pip install -r resources/requirements.txt)"
        ) from None

'''


_FUTURE = re.compile(r"^from[ \t]+__future__[ \t]+import[ \t]+[\w \t,]+$", re.M)


def _entry_script(model, source_path, cls, args, stage, private, needed):
    """The module pythonfmu loads: the wrapper's source (imports turned to the private package
    ``private``) behind a preamble, plus the variant class. pythonfmu finds the class in this
    file's own source, so it must be defined here.

    The wrapper's lines keep their text and order; ``__dobsim_source__`` (the source's name and
    the preamble's length in lines) lets the FMU's error messages name the wrapper's own file and
    line (:func:`dobsim.fmus._component._describe`). Its ``from __future__`` imports move to the
    top (an empty line stays in their place). pythonfmu takes the module's deepest class
    deriving from its slave: the file's other Component classes at least as deep as ``cls`` are
    taken out of the module's names."""
    text = deps.rewrite_imports(source_path.read_text(), private, label=str(source_path))
    future = "".join(m.group(0) + "\n" for m in _FUTURE.finditer(text))
    text = _FUTURE.sub("", text)
    source = PREAMBLE.format(model=model, source=source_path.name, requirements=needed.pins, future=future)
    source += f"__dobsim_source__ = ({source_path.name!r}, {source.count(chr(10)) + 1})\n"
    source += text
    if args is not None:
        base = cls.__mro__[1].__name__
        source += f"\n\nclass {model}({base}):\n    locals().update(ports({args!r}))\n"
    else:
        module = sys.modules.get(cls.__module__)
        rivals = [name for name, obj in vars(module).items() if name != cls.__name__
                  and isinstance(obj, type) and issubclass(obj, Slave) and obj.__module__ == cls.__module__
                  and len(obj.__mro__) >= len(cls.__mro__)] if module is not None else []
        if rivals:
            source += (f"\n\n# {model}.fmu is the class {cls.__name__}: pythonfmu takes the deepest one\n"
                       f"_dobsim_other_components = dict({', '.join(f'{n}={n}' for n in rivals)})\n"
                       f"del {', '.join(rivals)}\n")
    script = stage / f"{model}.py"
    script.write_text(source)
    return script


def complete_model_description(xml: bytes, cls) -> bytes:
    """Add units, descriptions and a full ModelStructure to pythonfmu's XML."""
    root = etree.fromstring(xml, etree.XMLParser(resolve_entities=False, no_network=True))
    root.set("description", cls.description or cls.__name__)
    meta = {}
    for group in ("parameters", "inputs", "outputs"):
        for item in getattr(cls, group):
            meta[item.name] = item
    svs = root.find("ModelVariables").findall("ScalarVariable")
    index = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}
    used_units = set()
    inputs_of = {}
    for sv in svs:
        base = sv.get("name").split("[")[0]
        item = meta[base]
        if not sv.get("description"):
            sv.set("description", item.description or base)
        real = sv.find("Real")
        if real is not None and item.unit:
            real.set("unit", item.unit)
            used_units.add(item.unit)
        if sv.get("causality") == "input":
            inputs_of.setdefault(base, []).append(index[sv.get("name")])

    if used_units:
        units = etree.Element("UnitDefinitions")
        for name in sorted(used_units):
            unit = etree.SubElement(units, "Unit", name=name)
            exps = BASE_UNITS.get(name)
            if exps:
                etree.SubElement(unit, "BaseUnit", **{k: str(v) for k, v in exps.items()})
        root.find("CoSimulation").addnext(units)

    old = root.find("ModelStructure")
    structure = etree.Element("ModelStructure")
    outputs = [sv for sv in svs if sv.get("causality") == "output"]
    parameters = [index[sv.get("name")] for sv in svs if sv.get("causality") == "parameter"]
    if outputs:
        outs = etree.SubElement(structure, "Outputs")
        inits = etree.Element("InitialUnknowns")
        for sv in outputs:
            item = meta[sv.get("name").split("[")[0]]
            deps = sorted(i for name in item.depends for i in inputs_of[name])
            etree.SubElement(outs, "Unknown", index=str(index[sv.get("name")]),
                             dependencies=" ".join(map(str, deps)),
                             dependenciesKind=" ".join(["dependent"] * len(deps)))
            init_deps = sorted(deps + parameters)
            etree.SubElement(inits, "Unknown", index=str(index[sv.get("name")]),
                             dependencies=" ".join(map(str, init_deps)),
                             dependenciesKind=" ".join(["dependent"] * len(init_deps)))
        structure.append(inits)
    old.getparent().replace(old, structure)
    etree.indent(root, space="  ")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def entry_files(model, source_path, cls, args, stage, private, needed):
    """FMI 2.0: the entry script pythonfmu loads and no further project files."""
    return _entry_script(model, source_path, cls, args, stage, private, needed), []


FMI2 = pipeline.Standard(
    version="2.0", build_fmu=FmuBuilder.build_FMU, entry=entry_files, complete=complete_model_description,
    capabilities=dict(canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                      canHandleVariableCommunicationStepSize=True))


def build_fmu(model, out_dir, classes=None):
    """Build the FMI 2.0 FMU of the component ``model`` into out_dir; returns its path."""
    return pipeline.build(model, out_dir, FMI2, classes)


def build_all(out_dir, names=None, progress=print):
    """Build the FMI 2.0 FMUs of the named components (all when names is empty) into out_dir."""
    return pipeline.build_all(out_dir, FMI2, names, progress)
