"""``dobsim check --cache DIR``: results of unchanged files are not checked again.

One JSON file per result in DIR, named by the sha256 of (the checked file's bytes, the
versions of dobsim and fmpy, the platform, the options that change results). So an edited FMU,
a new dobsim or fmpy, another platform or e.g. ``--static`` all miss; a file that is only
renamed or moved hits. Entries are written atomically (concurrent checkers, e.g. pre-commit's
parallel runs, may share DIR) and an unreadable entry counts as a miss. A result is kept as
found, a smoke run that timed out (``dynamic-crash``) too. Nothing is ever deleted: clear DIR to
check everything again or to bound its size.
"""
from __future__ import annotations

import hashlib
import json
import os
import platform
import tempfile
from dataclasses import asdict, replace
from importlib.metadata import version
from pathlib import Path

from dobsim.orchestrator.check.report import by_file

PLACEHOLDER = "{file}"  # where the checked file's path goes in a cached problem


def cache_key(data, options):
    """sha256 hex of a file's bytes together with everything else its check result depends on.

    Parameters
    ----------
    data : bytes
        The .fmu or .ssp file's content.
    options : dict
        The options that change results (JSON-serialisable), e.g. ``{"dynamic": True}``.

    Returns
    -------
    str
        The key, 64 hex digits (also over the dobsim and fmpy versions and the platform).
    """
    key = dict(sha256=hashlib.sha256(data).hexdigest(), dobsim=version("dobsim"), fmpy=version("fmpy"),
               platform=f"{platform.system()}-{platform.machine()}", options=options)
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()


def _relabel(problems, old, new):
    return [replace(p, file=new + p.file[len(old):]) for p in problems]


def _load(path, problem_type):
    try:
        return [problem_type(**d) for d in json.loads(path.read_text())]
    except (OSError, ValueError, TypeError):
        return None


def _store(path, problems):
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
    with os.fdopen(fd, "w") as f:
        json.dump([asdict(p) for p in problems], f)
    os.replace(tmp, path)


def check_cached(files, check, cache_dir, options, problem_type):
    """The problems of ``files``, from the cache where it holds them, from ``check`` otherwise.

    Parameters
    ----------
    files : list of pathlib.Path
        Files to check (folders already expanded); ones that are not readable .fmu/.ssp files
        are handed to ``check`` uncached, so that it names them.
    check : callable
        ``check(files) -> [Problem]``, run once on every file the cache does not hold.
    cache_dir : path-like
    options : dict
        The options that change results (part of the key).
    problem_type : type
        The Problem dataclass (to read entries back).

    Returns
    -------
    list of Problem, grouped per file in the order of ``files``.
    """
    cache_dir = Path(cache_dir)
    keys, hits, todo = {}, {}, []
    for f in files:
        if f.suffix in (".fmu", ".ssp") and f.is_file():
            keys[f] = cache_dir / f"{cache_key(f.read_bytes(), options)}.json"
            got = _load(keys[f], problem_type)
            if got is not None:
                hits[str(f)] = _relabel(got, PLACEHOLDER, str(f))
                continue
        todo.append(f)
    fresh = by_file(check(todo), todo) if todo else {}
    for f in todo:
        if f in keys:
            _store(keys[f], _relabel(fresh.get(str(f), []), str(f), PLACEHOLDER))
    grouped = {str(f): hits[str(f)] if str(f) in hits else fresh.get(str(f), []) for f in files}
    grouped.update({k: v for k, v in fresh.items() if k not in grouped})
    return [p for probs in grouped.values() for p in probs]
