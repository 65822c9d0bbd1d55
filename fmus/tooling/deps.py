"""What one FMU must carry and what it needs installed: follow the imports from its wrapper.

Starting at the wrapper's source, every ``import`` statement (module level or inside a
function) is read with :mod:`ast`. A module of the followed package (``dobsim``: its
``fmus``, ``controllers``, ``plants``, ... subpackages) is bundled and followed in turn; a
module of the standard library needs nothing; any other top-level name is a third-party
requirement, pinned to the version of the distribution that provides it in the building
environment (pythonfmu is embedded by pythonfmu itself and is not a requirement).

The bundled modules travel under a private top-level name of their own (:func:`private_name`,
e.g. ``_dobsim_PdController_3f2a9c1b``), with their import statements rewritten to it
(:func:`rewrite_imports`): an FMU's code never clashes with an installed dobsim, nor with
another FMU's copy of other versions of the same modules, in one process.
"""
from __future__ import annotations

import ast
import hashlib
import importlib.util
import re
import sys
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

EMBEDDED = {"pythonfmu", "pythonfmu3"}  # copied into every FMU by their builders


@dataclass(frozen=True)
class Needs:
    """modules: bundled files, as paths inside the followed package (``dobsim/plants/qcm.py``,
    with the packages' ``__init__.py`` on the way; the package's own ``__init__.py`` is not
    bundled, the private package gets an empty one); sources: {module path: source file};
    pins: (third-party top-level module, 'dist==version') pairs, by module name;
    requirements: the distinct 'dist==version' lines (requirements.txt); exports: (name,
    (dotted module, attribute or None for the module)) pairs of the package's public names the code imports from the package itself
    (``from dobsim import Component``: the private package's ``__init__.py`` provides them)."""
    modules: tuple
    pins: tuple
    sources: dict = field(default_factory=dict, compare=False)
    exports: tuple = ()

    @property
    def requirements(self):
        return tuple(sorted({req for _, req in self.pins}, key=str.lower))


def _imported_names(source_path):
    """Absolute dotted names imported anywhere in the file ('from a.b import c' gives 'a.b'
    and 'a.b.c', the latter may be a module or an attribute)."""
    tree = ast.parse(Path(source_path).read_text(), str(source_path))
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                raise ValueError(f"{source_path}:{node.lineno}: relative import; use absolute imports")
            names.append(node.module)
            names += [f"{node.module}.{a.name}" for a in node.names if a.name != "*"]
    return names


def _module_file(dotted):
    """Source file of a module or package (its __init__.py), or None (an attribute, not a module)."""
    try:
        spec = importlib.util.find_spec(dotted)
    except (ImportError, AttributeError, ValueError):
        return None
    if spec is None or not spec.origin or not spec.origin.endswith(".py"):
        return None
    return Path(spec.origin).resolve()


def distribution_of(top_name):
    """Name of the installed distribution that provides the top-level module ``top_name``."""
    dists = metadata.packages_distributions().get(top_name)
    if not dists:
        raise LookupError(f"no installed distribution provides the module {top_name!r} (an FMU "
                          f"carries dobsim's modules and names installed packages in its requirements; "
                          f"put helper code of your own in the component's file)")
    return sorted(dists)[0]


def needs(wrapper_source, *also, package="dobsim"):
    """The :class:`Needs` of the FMU whose entry is the wrapper file ``wrapper_source``; also:
    dotted names of further modules of ``package`` its entry imports (bundled and followed as well).

    package: the top-level package whose modules are bundled (found where Python imports them)."""
    stdlib = set(sys.stdlib_module_names) | {"__future__"}
    entry = Path(wrapper_source).resolve()
    todo = [(entry, None)]
    for dotted in also:
        found = _module_file(dotted)
        if found is None:
            raise ValueError(f"{dotted}: not a module Python finds")
        todo.append((found, dotted))
    seen, bundled, third, exports = set(), {}, set(), {}
    public = getattr(importlib.import_module(package), "_LAZY", {})  # dobsim's lazy public names
    while todo:
        path, dotted_name = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        if dotted_name is not None:
            bundled[dotted_name] = path
        for dotted in _imported_names(path):
            top = dotted.split(".")[0]
            if top == package:
                parts = dotted.split(".")
                if len(parts) == 2 and _module_file(dotted) is None and parts[1] in public:
                    module, attr = public[parts[1]]  # from dobsim import Component
                    exports[parts[1]] = (module, attr)
                    parts = module.split(".")
                for i in range(2, len(parts) + 1):  # the packages on the way and the module
                    found = _module_file(".".join(parts[:i]))
                    if found is not None:
                        todo.append((found, ".".join(parts[:i])))
            elif top not in stdlib and top not in EMBEDDED:
                third.add(top)
    sources = {}
    for dotted, path in bundled.items():
        rel = "/".join(dotted.split(".")) + ("/__init__.py" if path.name == "__init__.py" else ".py")
        sources[rel] = path
    pins = [(t, f"{distribution_of(t)}=={metadata.version(distribution_of(t))}") for t in sorted(third)]
    return Needs(tuple(sorted(sources)), tuple(pins), sources, tuple(sorted(exports.items())))


def private_name(model, needed, package="dobsim"):
    """The top-level name the FMU of ``model`` bundles ``package``'s modules under:
    ``_<package>_<model>_<hash>``, the hash over the bundled files' paths and contents (two FMUs
    carrying the same code may share the modules in one process; different code never does)."""
    digest = hashlib.sha256()
    for rel in needed.modules:
        digest.update(rel.encode() + b"\0" + Path(needed.sources[rel]).read_bytes() + b"\0")
    return f"_{package}_{model}_{digest.hexdigest()[:8]}"


_IMPORT = r"^(\s*)(from|import)(\s+){old}(?=[.\s])"


def rewrite_imports(source, private, package="dobsim", label="<source>"):
    """``source`` with its import statements of ``package`` turned to ``private``.

    Only ``from package.x import y``, ``from package import x`` and ``import package.x as y``
    are allowed: a bare ``import package.x`` would leave the name ``package`` in the code."""
    bare = re.search(rf"^\s*import\s+{package}(\.[\w.]+)?\s*$", source, re.M)
    if bare:
        line = source.count("\n", 0, bare.start()) + 1
        raise ValueError(f"{label}:{line}: 'import {package}...' without 'as'; "
                         f"use 'from {package}... import name' (the FMU renames the package)")
    return re.sub(_IMPORT.format(old=re.escape(package)), rf"\g<1>\g<2>\g<3>{private}", source, flags=re.M)
