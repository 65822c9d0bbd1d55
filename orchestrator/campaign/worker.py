"""What runs inside a Dask worker: one case, from a path or from an uploaded archive.

Nothing but plain data crosses the wire: the worker instantiates the FMUs itself through
:func:`orchestrator.simulate` (each run extracts its FMUs afresh: pythonfmu FMUs are not safe to
re-instantiate from one unpacked folder), evaluates the metrics on the Result and returns a dict.
Uploaded archives are written once per machine into a folder named by their sha256 (by
:class:`orchestrator.campaign.upload.Upload`, on every worker that joins).

An FMU's libraries stay loaded after its instance is freed (unloading a pythonfmu binary crashes
the host); they are loaded once per process per FMU content, so a case leaves no memory maps
behind unless an FMU maps memory per instance. As a safety net, each result reports the process's headroom
(:func:`map_headroom`) and what a case costs, for the driver to replace the worker in time.
"""
from __future__ import annotations

import os
import socket
import tempfile
import threading
import time
import warnings
from pathlib import Path

from dobsim.errors import SimulationError
from dobsim.orchestrator.campaign.metrics import evaluate, parse
from dobsim.orchestrator.execution import simulate


def _folder(sha256):
    return Path(tempfile.gettempdir()) / f"dobsim-campaign-{sha256[:20]}"


def materialize(payload):
    """Write an uploaded system into this machine's folder for it, unless it is there already.

    Parameters
    ----------
    payload : dict
        ``sha256`` (hex, of the archive), ``ssp`` (its bytes), ``ssv`` ({key: bytes}).
    """
    folder = _folder(payload["sha256"])
    for name, data in {"system.ssp": payload["ssp"], **payload["ssv"]}.items():
        path = folder / name
        if not path.is_file():  # several workers of one machine may race: write, then rename
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
            tmp.write_bytes(data)
            os.replace(tmp, path)


def _paths(ref):
    """(archive path, {ssv key: path}) on this machine for a path or an uploaded system."""
    if isinstance(ref, str):
        return ref, {}
    folder = _folder(ref["sha256"])
    return str(folder / "system.ssp"), {key: str(folder / key) for key in ref["ssv"]}


_MAPS = Path("/proc/self/maps")
_MAP_LIMIT = Path("/proc/sys/vm/max_map_count")
_case_maps = []  # memory maps each case of this process left behind


def map_limit():
    """The per-process limit of memory maps: ``DOBSIM_MAP_LIMIT`` (a test and diagnostic knob)
    or Linux's ``vm.max_map_count``; None where there is no /proc (macOS, Windows).

    Returns
    -------
    int or None
        Memory maps a process may hold.

    Raises
    ------
    ValueError
        ``DOBSIM_MAP_LIMIT`` is not a positive integer.
    """
    text = os.environ.get("DOBSIM_MAP_LIMIT")
    if text is not None:
        if not text.strip().isdigit() or int(text) < 1:
            raise ValueError(f"DOBSIM_MAP_LIMIT: expected a positive integer (memory maps), got {text!r}")
        return int(text)
    try:
        return int(_MAP_LIMIT.read_text())
    except OSError:
        return None


def maps_in_use():
    """Memory maps this process holds.

    Returns
    -------
    int or None
        Lines of /proc/self/maps; None where there is no /proc.
    """
    try:
        with open(_MAPS, "rb") as f:
            return sum(1 for _ in f)
    except OSError:
        return None


def map_headroom():
    """This process's memory maps: in use, the limit and what one case costs.

    Returns
    -------
    dict or None
        ``used``, ``limit`` and ``per_case`` (the most any case of this process left behind,
        the first case excepted once there are others: it also loads dobsim's own libraries;
        0 before any case) [memory maps]; None where there is no /proc.
    """
    used, limit = maps_in_use(), map_limit()
    if used is None or limit is None:
        return None
    return {"used": used, "limit": limit, "per_case": max(_case_maps[1:] or _case_maps or [0])}


def _worker_name():
    try:
        from distributed import get_worker
        return get_worker().address
    except ValueError:  # not inside a worker (a direct call)
        return f"{socket.gethostname()}:{os.getpid()}"


def run_case(ref, case_id, parameters, ssv, options, metric_texts, keep, timeout):
    """Run one case; never raises for a failing case.

    Parameters
    ----------
    ref : str or dict
        The system: its path, or the ``sha256`` and ``ssv`` keys of one uploaded to every worker
        (:class:`orchestrator.campaign.upload.Upload`).
    case_id : str
        Id of the case.
    parameters : dict
        ``{"component.variable": value}``.
    ssv : list of str
        The case's .ssv files (paths or keys of the payload), in applying order.
    options : dict
        Keyword options of :func:`orchestrator.simulate`.
    metric_texts : sequence of str
        Metric expressions.
    keep : bool or str
        Return the trajectory (True) or write it under this folder (str).
    timeout : float or None
        Wall-clock limit of the case [s].

    Returns
    -------
    dict
        ``status`` (ok, fault, error, timeout), ``message``, ``wall_time`` [s], ``worker``,
        ``maps`` (:func:`map_headroom` after the case; None after a timeout or without /proc),
        ``seeds``, ``metrics`` ({name: float}, ok cases only) and ``trajectory``
        ((names, time (K,), data (K, n)) when ``keep`` is True; a fault keeps its rows up to the
        fault). ``keep`` a folder path: the trajectory is written to <keep>/<case_id>.parquet.
    """
    t0 = time.perf_counter()
    before = maps_in_use()
    warnings.simplefilter("ignore")  # the driver's probe already showed the system's warnings
    path, ssv_paths = _paths(ref)
    ssv = [ssv_paths.get(s, s) for s in ssv]
    box = {}

    def work():
        box["out"] = _simulated(path, parameters, ssv, options)

    if timeout:
        # The case runs in its own thread so that a hanging FMU cannot hold the answer back;
        # the driver then replaces this worker process, which still runs the hung thread.
        thread = threading.Thread(target=work, daemon=True, name="dobsim-case")
        thread.start()
        thread.join(timeout)
        if thread.is_alive():
            return {"status": "timeout", "message": f"still running after --timeout {timeout:g} s",
                    "wall_time": time.perf_counter() - t0, "worker": _worker_name(), "maps": None,
                    "seeds": {}, "metrics": {}, "trajectory": None}
    else:
        work()
    out = _case_row(*box["out"], case_id, metric_texts, keep)
    if before is not None:
        _case_maps.append(maps_in_use() - before)
    out["maps"] = map_headroom()
    out["wall_time"] = time.perf_counter() - t0
    return out


def _simulated(path, parameters, ssv, options):
    """(status, message, Result or None) of one simulate() of a case; never raises for a failing case."""
    try:
        return "ok", None, simulate(path, parameters=parameters, ssv=ssv, **options)
    except SimulationError as err:
        return "fault", str(err), err.result
    except Exception as err:  # a case-level error (bad value, unreadable .ssv): recorded
        return "error", str(err) or type(err).__name__, None


def _case_row(status, message, res, case_id, metric_texts, keep):
    """run_case's answer before its maps and wall time: status, metrics, seeds, the trajectory
    (returned, or written under the folder ``keep``)."""
    out = {"status": status, "message": message, "worker": _worker_name(), "metrics": {},
           "seeds": dict(res.meta.get("seeds", {})) if res is not None else {}, "trajectory": None}
    if res is not None and status == "ok":
        try:
            out["metrics"] = evaluate([parse(m) for m in metric_texts], res)
        except (KeyError, ValueError) as err:
            out.update(status="error", message=f"metric: {err}")
    if res is not None and keep:
        traj = (list(res.numeric_names), res.time.copy(), res.data.copy(), list(res.units), list(res.types),
                {n: list(v) for n, v in res.strings.items()})
        if isinstance(keep, str):  # a folder of the shared file system: write it here
            from dobsim.orchestrator.campaign.store import write_trajectory
            write_trajectory(Path(keep).parent, case_id, *traj)
        else:
            out["trajectory"] = traj
    return out


async def stop_process():
    """End this worker process at once (it runs a hung case, or is short of memory maps); its nanny
    starts a fresh one."""
    os._exit(1)
