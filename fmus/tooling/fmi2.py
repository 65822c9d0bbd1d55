"""Build every wrapper in fmus/ into an FMI 2.0 co-simulation FMU.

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

import importlib
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

from lxml import etree
from pythonfmu.builder import FmuBuilder

from dobsim.fmus.tooling import deps

FMU_DIR = Path(__file__).resolve().parent.parent  # the wrappers' folder (dobsim.fmus)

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


def wrapper_modules():
    """Names of the wrapper modules in fmus/ (every module not starting with '_')."""
    return sorted(p.stem for p in FMU_DIR.glob("*.py") if not p.stem.startswith("_"))


def component_classes(modules=None):
    """{model name: (wrapper source path, class, variant args or None)} for every buildable FMU.

    modules: imported wrapper modules (default: every wrapper in fmus/)."""
    from dobsim.fmus._component import Component
    if modules is None:
        modules = [importlib.import_module(f"dobsim.fmus.{name}") for name in wrapper_modules()]
    found = {}
    for mod in modules:
        source = Path(mod.__file__)
        for obj in vars(mod).values():
            if isinstance(obj, type) and issubclass(obj, Component) and obj.__module__ == mod.__name__:
                found[obj.__name__] = (source, obj, None)
        for variant, args in getattr(mod, "VARIANTS", {}).items():
            (base,) = [c for _, c, a in found.values() if c.__module__ == mod.__name__ and a is None]
            found[variant] = (source, type(variant, (base,), mod.ports(args)), args)
    return found


PREAMBLE = '''"""{model} FMU: the wrapper {source}, as written by dobsim build."""
import importlib as _importlib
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


def _entry_script(model, source_path, cls, args, stage, private, needed):
    """The module pythonfmu loads: the wrapper's source (imports turned to the private package
    ``private``) behind a preamble, plus the variant class. pythonfmu finds the class in this
    file's own source, so it must be defined here."""
    source = PREAMBLE.format(model=model, source=source_path.name, requirements=needed.pins)
    source += deps.rewrite_imports(source_path.read_text(), private, label=str(source_path))
    if args is not None:
        base = cls.__mro__[1].__name__
        source += f"\n\nclass {model}({base}):\n    locals().update(ports({args!r}))\n"
    script = stage / f"{model}.py"
    script.write_text(source)
    return script


def stage_project(pkg, model, source_path, extra_modules=()):
    """Copy into the folder pkg (the entry script's: pythonfmu imports the script to read its
    class, with that folder on sys.path) what the FMU of the wrapper source_path bundles: the modules of
    dobsim it imports, those of extra_modules (dotted names of further modules its entry script
    imports) and theirs, under the FMU's private package name (imports rewritten), and
    requirements.txt. Returns (project files, private package name, deps.Needs)."""
    needed = deps.needs(source_path, *extra_modules)
    private = deps.private_name(model, needed)
    (pkg / private).mkdir(parents=True, exist_ok=True)
    (pkg / private / "__init__.py").write_text(f'"""The dobsim modules {model}.fmu carries."""\n')
    for rel in needed.modules:
        target = pkg / private / Path(rel).relative_to("dobsim")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(deps.rewrite_imports(Path(needed.sources[rel]).read_text(), private, label=rel))
    (pkg / "requirements.txt").write_text("".join(f"{r}\n" for r in needed.requirements))
    return [pkg / private, pkg / "requirements.txt"], private, needed


def build_fmu(model, out_dir, classes=None):
    """Build one FMU named ``model`` into out_dir; returns its path."""
    classes = classes or component_classes()
    if model not in classes:
        raise KeyError(f"no component named {model!r}; known: {', '.join(sorted(classes))}")
    source_path, cls, args = classes[model]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="dobsim_stage_") as tmp:
        stage = Path(tmp)
        files, private, needed = stage_project(stage, model, source_path)
        script = _entry_script(model, source_path, cls, args, stage, private, needed)
        built = FmuBuilder.build_FMU(script, dest=stage / "out", project_files=files,
                                     canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                                     canHandleVariableCommunicationStepSize=True)
        target = out_dir / f"{model}.fmu"
        _rewrite(Path(built), target, cls)
    from dobsim.fmus.tooling import native
    native.add_shim(target)
    return target


def _rewrite(src, dst, cls):
    """Copy the archive, replacing modelDescription.xml by the completed one."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = complete_model_description(data, cls)
            zout.writestr(item.filename, data)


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


def build_all(out_dir, names=None, progress=print, builder=None):
    """Build the named FMUs (all when names is empty) into out_dir.

    builder(name, out_dir, classes) builds one (default :func:`build_fmu`, FMI 2.0)."""
    builder = builder or build_fmu
    classes = component_classes()
    names = list(names) if names else sorted(classes)
    paths = []
    for name in names:
        path = builder(name, out_dir, classes)
        progress(f"built {path}")
        paths.append(path)
    return paths


