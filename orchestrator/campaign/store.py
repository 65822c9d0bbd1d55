"""The campaign's result store under OUT, written by the driver as cases finish.

Layout::

    OUT/campaign.json          the design, the system's sha256, options, metrics, dobsim version
    OUT/cases/<ns>-<case-id>.parquet  the cases that finished together (usually one), written
                               atomically (tmp + rename) before the driver waits for more
    OUT/cases.parquet          every case, one row each: the compacted table
    OUT/runs/<case-id>.parquet   the trajectory (time + the columns of results.csv), when kept

A killed driver leaves only complete files (a half-written one never has its final name), so at
most the cases in flight are lost. :func:`compact` folds the small files into OUT/cases.parquet
(written whole, then renamed, then the folded files removed); a later file wins over an earlier
one and over cases.parquet for the same case id, so a kill between the rename and the removal
loses nothing either. Columns: ``case_id``, ``status`` (ok, fault, error, timeout, crashed),
``message``, ``wall_time`` [s], ``worker``, ``attempts``, each varied parameter and each seed
(named ``component.variable``), ``ssv``, and each metric.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

CASES, TABLE, RUNS, CAMPAIGN = "cases", "cases.parquet", "runs", "campaign.json"
COLUMNS = ("case_id", "status", "message", "wall_time", "worker", "attempts")


def _atomic(path, write):
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    write(tmp)
    os.replace(tmp, path)


def write_cases(out, rows):
    """Write the rows of cases that just finished to one new file under OUT/cases/.

    Parameters
    ----------
    out : str or pathlib.Path
        The campaign folder.
    rows : list of dict
        One row per case (columns as in the module docstring); at least one.
    """
    import pandas as pd
    folder = Path(out) / CASES
    folder.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pandas(pd.DataFrame(rows), preserve_index=False)
    name = f"{time.time_ns():020d}-{rows[0]['case_id']}.parquet"  # names sort in writing order
    _atomic(folder / name, lambda p: pq.write_table(table, p))


def write_trajectory(out, case_id, names, t, data, units=(), types=(), strings=None):
    """OUT/runs/<case_id>.parquet: columns ``time`` [s] and one per signal, float64 (String
    signals as text); the units and types are in the file's ``dobsim`` metadata.

    Parameters
    ----------
    out : str or pathlib.Path
        The campaign folder.
    case_id : str
        Id of the case.
    names : sequence of str
        The signal names, ``component.variable``.
    t : array_like of float, shape (K,)
        Sample times [s].
    data : numpy.ndarray of float64, shape (K, len(names))
        The samples, one column per signal.
    units, types : sequence of str, optional
        Unit and type of every signal, the numeric ones then the String ones.
    strings : dict, optional
        ``{String signal: list of K str}``.
    """
    folder = Path(out) / RUNS
    folder.mkdir(parents=True, exist_ok=True)
    strings = strings or {}
    cols = {"time": pa.array(t, pa.float64())}
    cols.update({n: pa.array(data[:, i], pa.float64()) for i, n in enumerate(names)})
    cols.update({n: pa.array(v, pa.string()) for n, v in strings.items()})
    every = list(names) + list(strings)
    info = {"units": dict(zip(every, units)), "types": dict(zip(every, types))}
    table = pa.table(cols).replace_schema_metadata({"dobsim": json.dumps(info)})
    _atomic(folder / f"{case_id}.parquet", lambda p: pq.write_table(table, p))


def has_trajectory(out, case_id):
    """Whether a trajectory of the case is stored.

    Parameters
    ----------
    out : str or pathlib.Path
        The campaign folder.
    case_id : str
        Id of the case.

    Returns
    -------
    bool
        True when OUT/runs/<case_id>.parquet exists.
    """
    return (Path(out) / RUNS / f"{case_id}.parquet").is_file()


def _files(out):
    folder = Path(out) / CASES
    return sorted(folder.glob("*.parquet")) if folder.is_dir() else []


def read(out, rows=()):
    """Every stored case of OUT as a pandas DataFrame, one row per case id (the latest wins).

    ``rows``: rows already in memory that the last files of OUT/cases/ hold (read no file twice).

    Parameters
    ----------
    out : str or pathlib.Path
        The campaign folder.
    rows : sequence of dict, optional
        Rows already in memory.

    Returns
    -------
    pandas.DataFrame
        The cases; an empty frame with the fixed columns when nothing is stored.
    """
    import pandas as pd
    out = Path(out)
    known = {r["case_id"] for r in rows}
    tables = [pq.read_table(out / TABLE)] if (out / TABLE).is_file() else []
    for f in _files(out):
        if f.stem.partition("-")[2] not in known:
            tables.append(pq.read_table(f))
    frames = [pa.concat_tables(tables, promote_options="permissive").to_pandas()] if tables else []
    if rows:
        frames.append(pd.DataFrame(list(rows)))
    if not frames:
        return pd.DataFrame(columns=list(COLUMNS))
    frame = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    return frame.drop_duplicates("case_id", keep="last").reset_index(drop=True)


def compact(out, order=(), rows=()):
    """Fold OUT/cases/ into OUT/cases.parquet, rows of case ids in ``order`` first.

    ``rows``: this session's rows, in the order they were written (spares reading their files).

    Parameters
    ----------
    out : str or pathlib.Path
        The campaign folder.
    order : sequence of str, optional
        Case ids to put first, in this order.
    rows : sequence of dict, optional
        This session's rows.

    Returns
    -------
    pandas.DataFrame
        The whole case table (unchanged on disk when OUT/cases/ is empty).
    """
    out = Path(out)
    files = _files(out)
    frame = read(out, rows)
    if not files:
        return frame
    rank = {cid: i for i, cid in enumerate(order)}
    frame = frame.iloc[sorted(range(len(frame)), key=lambda i: rank.get(frame.case_id[i], len(rank) + i))]
    frame = frame.reset_index(drop=True)
    table = pa.Table.from_pandas(frame, preserve_index=False)
    _atomic(out / TABLE, lambda p: pq.write_table(table, p))
    for f in files:
        f.unlink(missing_ok=True)
    return frame


def write_campaign(out, info):
    """Write OUT/campaign.json atomically (the folder is created).

    Parameters
    ----------
    out : str or pathlib.Path
        The campaign folder.
    info : dict
        What the campaign records (design, system sha256, options, metrics, version); values
        JSON cannot hold are written as strings.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _atomic(out / CAMPAIGN, lambda p: p.write_text(json.dumps(info, indent=1, default=str) + "\n"))


def load_cases(out):
    """The case table of a campaign folder (or of its cases.parquet) as a pandas DataFrame.

    Includes cases finished by a campaign that was killed before it compacted its store.

    Parameters
    ----------
    out : str or pathlib.Path
        The campaign folder, or its cases.parquet.

    Returns
    -------
    pandas.DataFrame
        One row per case.

    Raises
    ------
    FileNotFoundError
        The folder holds no campaign store.
    """
    out = Path(out)
    if out.suffix == ".parquet":
        out = out.parent
    if not (out / TABLE).is_file() and not (out / CASES).is_dir():
        raise FileNotFoundError(f"{out}: no campaign store ({TABLE} or {CASES}/)")
    return read(out)


def load_trajectory(out, case_id):
    """The kept trajectory of one case as a DataFrame (``time`` and ``component.variable``).

    Parameters
    ----------
    out : str or pathlib.Path
        The campaign folder.
    case_id : str
        Id of the case.

    Returns
    -------
    pandas.DataFrame
        Column ``time`` [s], then one float64 column per signal.

    Raises
    ------
    FileNotFoundError
        No trajectory of the case was kept.
    """
    path = Path(out) / RUNS / f"{case_id}.parquet"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no trajectory kept for case {case_id} (--keep-trajectories)")
    return pq.read_table(path).to_pandas()
