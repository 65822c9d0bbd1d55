"""The build tooling: dobsim's components into FMI 2.0 and FMI 3.0 FMUs, the paper systems into
SSP archives.

Modules: :mod:`.deps` (what an FMU carries and needs), :mod:`.pipeline` (one component into one
FMU: stage, build, complete modelDescription.xml, entry library), :mod:`.fmi2` and :mod:`.fmi3`
(the per-version strategies), :mod:`.native` and :mod:`.loader` (the linux64 entry library that finds a Python),
:mod:`.ssp3` (the systems' sources rewritten for the FMI 3.0 FMUs, and their packer).
"""
from __future__ import annotations

import importlib
from pathlib import Path

from dobsim.fmus.tooling.fmi2 import build_all
from dobsim.fmus.tooling.fmi3 import build_all3
from dobsim.fmus.tooling.ssp3 import pack3
from dobsim.orchestrator.pack import pack, pack_all

SSP_SOURCES = Path(importlib.import_module("dobsim.ssp").__file__).parent  # the paper systems


def build(out="build", names=(), progress=print, fmi=("2", "3")):
    """Build the FMI 2.0 FMUs into OUT/fmus and the FMI 3.0 FMUs into OUT/fmus3 and, when no names
    are given, pack every system with each into OUT/ssp and OUT/ssp3.

    Parameters
    ----------
    out : str or pathlib.Path, optional
        The build folder.
    names : sequence of str, optional
        FMU model names to build (default: all, and pack every system).
    progress : callable, optional
        Called with one message per built file.
    fmi : sequence of str, optional
        The FMI versions to build, ``"2"`` and/or ``"3"`` (default: both).

    Returns
    -------
    (list, list)
        Paths of the built FMUs and of the packed SSP archives.

    Raises
    ------
    ValueError
        ``fmi`` names no FMI version, or one other than "2" and "3".
    """
    if not fmi or set(fmi) - {"2", "3"}:
        raise ValueError(f"fmi={fmi!r}: expected FMI versions among '2' and '3'")
    out = Path(out)
    fmus, ssps = [], []
    for version, builder, packer, suffix in (("2", build_all, pack, ""), ("3", build_all3, pack3, "3")):
        if version in fmi:
            fmus += builder(out / f"fmus{suffix}", names, progress=progress)
            ssps += [] if names else pack_all(SSP_SOURCES, out / f"fmus{suffix}", out / f"ssp{suffix}",
                                              progress=progress, packer=packer)
    return fmus, ssps
