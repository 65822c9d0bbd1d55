"""Components of the user's own: ``dobsim build FILE.py`` (any file, any folder).

Each file is imported as a module of its own (not under the file's name: it may shadow
another module); every :class:`dobsim.Component` subclass it defines (or the one named) becomes
one FMU per standard through the same pipeline as dobsim's bundled components
(:mod:`dobsim.fmus.tooling.pipeline`): the FMU carries only the dobsim modules the file imports,
``resources/requirements.txt`` lists exactly the third-party distributions it imports, pinned.
"""
from __future__ import annotations

import hashlib
import importlib.util
import sys
import time
import traceback
from pathlib import Path

from dobsim.errors import ComponentSourceError
from dobsim.fmus.tooling import pipeline

STANDARDS = {"2": "fmus", "3": "fmus3"}  # FMI version -> the output folder's subfolder


def load(path):
    """Import the component file ``path`` as a module of its own.

    Parameters
    ----------
    path : str or pathlib.Path
        A Python source file.

    Returns
    -------
    module
        The imported module (in ``sys.modules`` under a private name).

    Raises
    ------
    ComponentSourceError
        No such file, not a .py file, a syntax error, or an exception while importing it.
    """
    path = Path(path)
    if not path.is_file():
        raise ComponentSourceError(f"{path}: no such file")
    if path.suffix != ".py":
        raise ComponentSourceError(f"{path}: expected a Python file (.py) defining Component classes")
    source = path.read_bytes()
    try:
        compile(source, str(path), "exec")
    except SyntaxError as err:
        raise ComponentSourceError(f"{path}:{err.lineno}: syntax error: {err.msg}") from None
    digest = hashlib.sha256(str(path.resolve()).encode() + b"\0" + source).hexdigest()[:8]
    name = f"_dobsim_user_{path.stem}_{digest}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and pickle look classes up there
    try:
        spec.loader.exec_module(module)
    except Exception as err:
        del sys.modules[name]
        frames = [f for f in traceback.extract_tb(err.__traceback__) if Path(f.filename) == path.resolve()
                  or f.filename == str(path)]
        where = f"{path}:{frames[-1].lineno}" if frames else str(path)
        raise ComponentSourceError(f"{where}: importing it raised {type(err).__name__}: {err}") from None
    return module


def classes_of(paths, name=None):
    """The components the files define, as :func:`pipeline.component_classes` gives them.

    Parameters
    ----------
    paths : sequence of str or pathlib.Path
        Component files.
    name : str, optional
        Only the component of this class name (it must be in one of the files).

    Returns
    -------
    dict
        {model name: (source path, class, variant args or None)}, in file order.

    Raises
    ------
    ComponentSourceError
        A file cannot be loaded, defines no Component subclass, two define the same name, or
        ``name`` is in none of them.
    """
    found = {}
    for path in paths:
        classes = pipeline.component_classes([load(path)])
        if not classes:
            raise ComponentSourceError(f"{path}: defines no Component subclass "
                                       f"(class Name(Component) with from dobsim import Component)")
        for model, entry in classes.items():
            if model in found:
                raise ComponentSourceError(f"{path}: component {model} is also defined in {found[model][0]}")
            found[model] = entry
    if name is not None:
        if name not in found:
            raise ComponentSourceError(f"--name {name}: no such Component class in "
                                       f"{', '.join(map(str, paths))}; found: {', '.join(found)}")
        found = {name: found[name]}
    return found


def build_files(paths, out="build", fmi=("2", "3"), name=None, progress=print):
    """Build every component the files define (or the one named) into FMUs of each standard.

    Parameters
    ----------
    paths : sequence of str or pathlib.Path
        Component files (anywhere; not inside dobsim).
    out : str or pathlib.Path, optional
        The output folder: FMI 2.0 FMUs go to OUT/fmus, FMI 3.0 FMUs to OUT/fmus3.
    fmi : sequence of str, optional
        The FMI versions, ``"2"`` and/or ``"3"`` (default: both).
    name : str, optional
        Build only this component class.
    progress : callable, optional
        Told ``built PATH (S s, N kB)`` per FMU.

    Returns
    -------
    list of pathlib.Path
        The FMUs built.

    Raises
    ------
    ComponentSourceError
        A file that cannot be built (the message names it).
    ValueError
        ``fmi`` names no FMI version, or one other than "2" and "3".
    """
    from dobsim.fmus.tooling.fmi2 import FMI2
    from dobsim.fmus.tooling.fmi3 import FMI3
    if not fmi or set(fmi) - set(STANDARDS):
        raise ValueError(f"fmi={fmi!r}: expected FMI versions among '2' and '3'")
    classes = classes_of(paths, name)
    built = []
    for model, (source, *_) in classes.items():
        for version, standard in (("2", FMI2), ("3", FMI3)):
            if version not in fmi:
                continue
            start = time.perf_counter()
            try:
                path = pipeline.build(model, Path(out) / STANDARDS[version], standard, classes)
            except (LookupError, ValueError) as err:  # an import the FMU cannot carry, say
                text = str(err)
                raise ComponentSourceError(text if text.startswith(str(source)) else f"{source}: {text}") from None
            except Exception as err:  # the class itself fails (pythonfmu instantiates it to describe it)
                raise ComponentSourceError(f"{source}: building {model} for FMI {standard.version} failed: "
                                           f"{type(err).__name__}: {err}") from None
            progress(f"built {path} ({time.perf_counter() - start:.1f} s, {path.stat().st_size / 1e3:.0f} kB)")
            built.append(path)
    return built
