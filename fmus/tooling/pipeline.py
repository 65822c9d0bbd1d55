"""One component into one FMU: stage -> build -> complete modelDescription.xml -> entry library.

The steps are the same for both standards; a :class:`Standard` holds what differs (the
pythonfmu/pythonfmu3 builder and its capability flags, the entry files, the completion of the
model description, the further modules the entry imports). The strategies are
:data:`dobsim.fmus.tooling.fmi2.FMI2` and :data:`dobsim.fmus.tooling.fmi3.FMI3`.
"""
from __future__ import annotations

import importlib
import importlib.util
import marshal
import re
import sys
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from dobsim.fmus.tooling import deps, native

FMU_DIR = Path(__file__).resolve().parent.parent  # the wrappers' folder (dobsim.fmus)


@dataclass(frozen=True)
class Standard:
    """What the build of one FMI version does its own way.

    version: "2.0" or "3.0"; build_fmu: the builder's ``build_FMU(script, dest, project_files,
    **capabilities)``; entry: ``(model, source_path, cls, args, stage, private, needed) ->
    (script, further project files)``; complete: ``(xml bytes, cls) -> xml bytes``;
    extra_modules: dotted names of dobsim modules the entry imports besides the wrapper's."""
    version: str
    build_fmu: Callable
    entry: Callable
    complete: Callable
    capabilities: dict = field(default_factory=dict)
    extra_modules: tuple = ()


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


EXPORTS = '''

def __getattr__(name):
    import importlib
    modules = {modules!r}
    if name not in modules:
        raise AttributeError(f"module {{__name__!r}} has no attribute {{name!r}}")
    module, attr = modules[name]
    module = importlib.import_module(module)
    return module if attr is None else getattr(module, attr)
'''


def stage_project(pkg, model, source_path, extra_modules=()):
    """Copy into the folder pkg (the entry script's: pythonfmu imports the script to read its
    class, with that folder on sys.path) what the FMU of the wrapper source_path bundles: the modules of
    dobsim it imports, those of extra_modules (dotted names of further modules its entry script
    imports) and theirs, under the FMU's private package name (imports rewritten), and
    requirements.txt. Returns (project files, private package name, deps.Needs)."""
    needed = deps.needs(source_path, *extra_modules)
    private = deps.private_name(model, needed)
    (pkg / private).mkdir(parents=True, exist_ok=True)
    init = f'"""The dobsim modules {model}.fmu carries."""\n'
    if needed.exports:  # from dobsim import Component: dobsim's lazy public names, as dobsim has them
        modules = {name: (private + module[len("dobsim"):], attr) for name, (module, attr) in needed.exports}
        init += EXPORTS.format(modules=modules)
    (pkg / private / "__init__.py").write_text(init)
    for rel in needed.modules:
        target = pkg / private / Path(rel).relative_to("dobsim")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(deps.rewrite_imports(Path(needed.sources[rel]).read_text(), private, label=rel))
    (pkg / "requirements.txt").write_text("".join(f"{r}\n" for r in needed.requirements))
    return [pkg / private, pkg / "requirements.txt"], private, needed


def _forget(modules):
    for name in modules:
        sys.modules.pop(name, None)


def build(model, out_dir, standard, classes=None):
    """Build the FMU of the component ``model`` for ``standard`` into out_dir.

    Parameters
    ----------
    model : str
        The component (a key of :func:`component_classes`).
    out_dir : str or pathlib.Path
        Folder of the FMU (made as needed).
    standard : Standard
        The FMI version's strategy.
    classes : dict, optional
        :func:`component_classes` (default: every wrapper in fmus/).

    Returns
    -------
    pathlib.Path
        ``out_dir/<model>.fmu``.

    Raises
    ------
    KeyError
        No component of that name.
    """
    classes = classes or component_classes()
    if model not in classes:
        raise KeyError(f"no component named {model!r}; known: {', '.join(sorted(classes))}")
    source_path, cls, args = classes[model]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="dobsim_stage_") as tmp:
        stage = Path(tmp)
        files, private, needed = stage_project(stage, model, source_path, standard.extra_modules)
        script, more = standard.entry(model, source_path, cls, args, stage, private, needed)
        entries = (model, f"{model}_fmi3", f"{model}_fmi3_impl")  # the builder imports the entry by name
        _forget(entries)  # ... and must not find one of an earlier build of the same model
        try:
            built = standard.build_fmu(script, dest=stage / "out", project_files=[*files, *more],
                                       **standard.capabilities)
        finally:
            _forget(entries)  # an FMU of this model run in this process imports its own files
        target = out_dir / f"{model}.fmu"
        with zipfile.ZipFile(built) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = standard.complete(data, cls)
                for name, content in runtime_files(item.filename, data):
                    zout.writestr(name, content)
    native.add_shim(target)
    return target


# The pythonfmu package bundled in resources/ imports its builder (argparse, tempfile, zipfile, ...)
# when it is imported; an FMU never builds one, so the bundled copy imports it on first use.
_BUILDER_IMPORT = re.compile(rb"^from \.builder import FmuBuilder\n", re.M)
_LAZY_BUILDER = b"""

def __getattr__(name):  # dobsim: the builder on first use (an FMU never builds one)
    if name == "FmuBuilder":
        from .builder import FmuBuilder
        return FmuBuilder
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
"""


def runtime_files(name, data):
    """The archive entries for the entry ``name`` of pythonfmu's archive: itself (the bundled
    pythonfmu's ``__init__`` importing its builder lazily) and, for a Python file in resources/,
    its bytecode for the building interpreter (``__pycache__``, checked against the source's hash,
    PEP 552): a host unpacks the FMU into a new folder for every run, where Python would compile
    every module again. Other Python versions ignore it.

    Parameters
    ----------
    name : str
        The entry's path in the archive.
    data : bytes
        Its content.

    Returns
    -------
    list of (str, bytes)
    """
    if re.fullmatch(r"resources/pythonfmu3?/__init__\.py", name) and _BUILDER_IMPORT.search(data):
        data = _BUILDER_IMPORT.sub(b"", data) + _LAZY_BUILDER
    files = [(name, data)]
    if name.startswith("resources/") and name.endswith(".py"):
        folder, _, file = name.rpartition("/")
        code = compile(data, name, "exec", dont_inherit=True)
        header = importlib.util.MAGIC_NUMBER + (0b11).to_bytes(4, "little") + importlib.util.source_hash(data)
        files.append((f"{folder}/__pycache__/{file[:-3]}.{sys.implementation.cache_tag}.pyc",
                      header + marshal.dumps(code)))
    return files


def build_all(out_dir, standard, names=None, progress=print):
    """Build the named components' FMUs (all when names is empty) for ``standard`` into out_dir.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Folder of the FMUs.
    standard : Standard
        The FMI version's strategy.
    names : sequence of str, optional
        Component names (default: all).
    progress : callable, optional
        Told ``built PATH`` per FMU.

    Returns
    -------
    list of pathlib.Path
        The FMUs built.
    """
    classes = component_classes()
    paths = []
    for name in list(names) if names else sorted(classes):
        path = build(name, out_dir, standard, classes)
        progress(f"built {path}")
        paths.append(path)
    return paths
