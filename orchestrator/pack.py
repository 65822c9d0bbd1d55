"""Pack an SSD source folder into a .ssp archive that other SSP tools open unmodified.

Layout: SystemStructure.ssd at the root; every FMU a component names and every .ssv of the
source folder under resources/.
"""
from __future__ import annotations

import zipfile
from pathlib import Path

from dobsim.orchestrator.problems import SSPError, raise_errors
from dobsim.orchestrator.system import read_ssd


def pack(ssd_path, fmu_dir, out_path):
    """Write out_path (.ssp) from ssd_path, taking the FMUs from fmu_dir.

    Parameters
    ----------
    ssd_path : str or pathlib.Path
        The SSD source (its folder holds the .ssv files).
    fmu_dir : str or pathlib.Path
        Folder of the built FMUs (found by file name).
    out_path : str or pathlib.Path
        The .ssp to write (folders made as needed).

    Returns
    -------
    pathlib.Path
        out_path.

    Raises
    ------
    SSPError
        The SSD has errors, a component's source is not under resources/, or its FMU is not built.
    """
    ssd_path, fmu_dir, out_path = Path(ssd_path), Path(fmu_dir), Path(out_path)
    system, problems = read_ssd(ssd_path)  # validates against the SSP 1.0 schema
    raise_errors(problems)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out_path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.write(ssd_path, "SystemStructure.ssd")
        for name, comp in system.components.items():
            rel = comp.source.relative_to(ssd_path.parent)
            if rel.parts[0] != "resources":
                raise SSPError(f"{ssd_path}: component {name!r}: source {rel} must be under resources/")
            fmu = fmu_dir / rel.name
            if not fmu.is_file():
                raise SSPError(f"{ssd_path}: component {name!r}: {fmu} not built")
            if rel.as_posix() not in zf.namelist():
                zf.write(fmu, rel.as_posix())
        for ssv in sorted(ssd_path.parent.glob("*.ssv")):
            zf.write(ssv, f"resources/{ssv.name}")
    return out_path


def pack_all(ssp_root, fmu_dir, out_root, progress=print, packer=pack):
    """Pack every ssp_root/<folder>/<system>.ssd into out_root/<folder>/<system>.ssp
    (packer: another packer with pack's signature, e.g.
    :func:`dobsim.fmus.tooling.ssp3.pack3`).

    Parameters
    ----------
    ssp_root : str or pathlib.Path
        Folder of the system sources (one folder per system).
    fmu_dir : str or pathlib.Path
        Folder of the built FMUs.
    out_root : str or pathlib.Path
        Folder of the archives.
    progress : callable, optional
        Called with one message per archive.
    packer : callable, optional
        :func:`pack` (default) or another with its signature.

    Returns
    -------
    list of pathlib.Path
        The archives written.
    """
    paths = []
    for ssd in sorted(Path(ssp_root).glob("*/*.ssd")):
        out = Path(out_root) / ssd.parent.name / (ssd.stem + ".ssp")
        paths.append(packer(ssd, fmu_dir, out))
        progress(f"packed {out}")
    return paths
