"""Zip archives (.fmu, .ssp): layout rules and extraction that cannot escape, explode or fill a disk.

Before anything is written, the zip directory is checked: no entry outside the target (absolute,
``..``, drive letters, symlinks), only stored/deflated entries, at most ``Limits.entries`` entries,
each at most ``Limits.entry_bytes`` and all together at most ``Limits.total_bytes`` uncompressed.
Extraction then streams and stops at the same limits, since a directory can lie.
"""
from __future__ import annotations

import os
import stat
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from dobsim.orchestrator.problems import Problem, SSPError

GiB = 1 << 30


@dataclass(frozen=True)
class Limits:
    """Upper bounds for one archive (defaults generous for real FMUs); override with
    ``DOBSIM_MAX_ARCHIVE_BYTES`` / ``DOBSIM_MAX_ENTRY_BYTES`` / ``DOBSIM_MAX_ENTRIES``."""
    total_bytes: int = 2 * GiB
    entry_bytes: int = 2 * GiB
    entries: int = 20000

    @classmethod
    def from_env(cls):
        """The limits, with the defaults overridden by the ``DOBSIM_MAX_*`` environment variables.

        Returns
        -------
        Limits
            Total bytes, bytes per entry and number of entries allowed.

        Raises
        ------
        SSPError
            A ``DOBSIM_MAX_*`` variable is not an integer.
        """
        env = os.environ
        try:
            return cls(int(env.get("DOBSIM_MAX_ARCHIVE_BYTES", cls.total_bytes)),
                       int(env.get("DOBSIM_MAX_ENTRY_BYTES", cls.entry_bytes)),
                       int(env.get("DOBSIM_MAX_ENTRIES", cls.entries)))
        except ValueError as err:
            raise SSPError(f"DOBSIM_MAX_*: not an integer ({err})") from None


def open_zip(path, label=None):
    """An open ZipFile, or SSPError naming the file.

    Parameters
    ----------
    path : str or pathlib.Path
        The archive (.fmu, .ssp).
    label : str, optional
        Name of the archive in messages (default: path).

    Returns
    -------
    zipfile.ZipFile
        The opened archive (to be closed by the caller).

    Raises
    ------
    SSPError
        The file cannot be read or is not a zip archive.
    """
    try:
        return zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as err:
        raise SSPError(f"{label or path}: not a readable zip archive: {err}") from None


def layout_problems(zf, label, limits=None):
    """Problems of an archive's directory: paths, compression methods, duplicates, sizes.

    Parameters
    ----------
    zf : zipfile.ZipFile
        The opened archive.
    label : str
        Name of the archive in the problems.
    limits : Limits, optional
        Size limits (default: :meth:`Limits.from_env`).

    Returns
    -------
    list of Problem
        One per violation (rules ``archive`` and ``archive-limits``); empty when the layout is fine.
    """
    limits = limits or Limits.from_env()
    P, seen, total = [], set(), 0
    infos = zf.infolist()
    if len(infos) > limits.entries:
        P.append(Problem(label, "", "archive-limits",
                         f"{len(infos)} entries, more than the limit of {limits.entries}"))
    for info in infos:
        name, el = info.filename, f'entry "{info.filename}"'
        parts = PurePosixPath(name.replace("\\", "/")).parts
        if "\\" in name:
            P.append(Problem(label, el, "archive", "path contains a backslash"))
        if name.startswith(("/", "\\")) or (parts and parts[0].endswith(":")) or ".." in parts:
            P.append(Problem(label, el, "archive", "path escapes the archive (absolute or '..')"))
        if stat.S_ISLNK(info.external_attr >> 16):
            P.append(Problem(label, el, "archive", "is a symbolic link"))
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            P.append(Problem(label, el, "archive",
                             f"compression method {info.compress_type} (only stored or deflated are allowed)"))
        if name in seen:
            P.append(Problem(label, el, "archive", "duplicate entry"))
        seen.add(name)
        if info.file_size > limits.entry_bytes:
            P.append(Problem(label, el, "archive-limits", f"{info.file_size} bytes uncompressed, more than "
                             f"the per-entry limit of {limits.entry_bytes} (DOBSIM_MAX_ENTRY_BYTES)"))
        total += info.file_size
    if total > limits.total_bytes:
        P.append(Problem(label, "", "archive-limits", f"{total} bytes uncompressed, more than the limit of "
                         f"{limits.total_bytes} (DOBSIM_MAX_ARCHIVE_BYTES)"))
    return P


def read_entry(zf, name, label, limits=None):
    """Bytes of one entry, read no further than the per-entry limit.

    Parameters
    ----------
    zf : zipfile.ZipFile
        The opened archive.
    name : str
        Name of the entry.
    label : str
        Name of the archive in messages.
    limits : Limits, optional
        Size limits (default: :meth:`Limits.from_env`).

    Returns
    -------
    bytes
        The entry's content.

    Raises
    ------
    SSPError
        The entry is larger than the per-entry limit.
    """
    limits = limits or Limits.from_env()
    with zf.open(name) as f:
        data = f.read(limits.entry_bytes + 1)
    if len(data) > limits.entry_bytes:
        raise SSPError(f"{label}: entry {name!r} is larger than the per-entry limit of {limits.entry_bytes} bytes")
    return data


def safe_extract(archive, target, label=None, limits=None, keep=None):
    """Extract a zip archive into target (created), refusing anything :func:`layout_problems`
    reports, and stopping at the size limits while streaming. Returns the target path.

    Parameters
    ----------
    archive : str or pathlib.Path
        The zip archive.
    target : str or pathlib.Path
        Folder to extract into (created with its parents).
    label : str, optional
        Name of the archive in messages (default: archive).
    limits : Limits, optional
        Size limits (default: :meth:`Limits.from_env`).
    keep : callable, optional
        ``keep(name)`` false: the entry is not extracted (an FMU's binaries for other platforms);
        every entry is checked all the same. Default: extract everything.

    Returns
    -------
    pathlib.Path
        The target folder.

    Raises
    ------
    SSPError
        Unreadable archive, a layout problem, an entry pointing outside the target, an entry
        expanding beyond the limits, a corrupt entry, or a write error.
    """
    label = label or str(archive)
    limits = limits or Limits.from_env()
    target = Path(target)
    with open_zip(archive, label) as zf:
        bad = layout_problems(zf, label, limits)
        if bad:
            raise SSPError(str(bad[0]), bad)
        target.mkdir(parents=True, exist_ok=True)
        root, total, folders = os.path.realpath(target), 0, set()
        for info in zf.infolist():
            # the names are checked above (no '..', absolute path or link); what is left is a
            # link already in the target: each new folder's real path, and no link as a file
            dest = os.path.normpath(os.path.join(root, info.filename))
            folder = dest if info.is_dir() else os.path.dirname(dest)
            if folder not in folders:
                os.makedirs(folder, exist_ok=True)
                if os.path.commonpath([root, os.path.realpath(folder)]) != root:
                    raise SSPError(f"{label}: entry {info.filename!r} points outside the archive")
                folders.add(folder)
            if info.is_dir() or (keep is not None and not keep(info.filename)):
                continue
            if os.path.commonpath([root, dest]) != root or os.path.islink(dest):
                raise SSPError(f"{label}: entry {info.filename!r} points outside the archive")
            written = 0
            try:
                with zf.open(info) as src, open(dest, "wb") as out:
                    while chunk := src.read(1 << 20):
                        written += len(chunk)
                        total += len(chunk)
                        if written > limits.entry_bytes or total > limits.total_bytes:
                            raise SSPError(f"{label}: entry {info.filename!r} expands beyond the size limit "
                                           f"({limits.entry_bytes} per entry, {limits.total_bytes} in all)")
                        out.write(chunk)
            except OSError as err:
                raise SSPError(f"{label}: cannot extract {info.filename!r} into {target}: "
                               f"{err.strerror or err}") from None
            except (zipfile.BadZipFile, EOFError) as err:
                raise SSPError(f"{label}: entry {info.filename!r} is corrupt: {err}") from None
    return target

