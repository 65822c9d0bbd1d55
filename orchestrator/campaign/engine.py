"""Run a campaign's cases on Dask distributed and store each as it finishes.

Before any case runs, the driver validates the whole campaign: the design is non-empty, every
parameter and .ssv set is accepted by the system (a probe run of zero steps per distinct .ssv set,
in the driver), every metric names a recorded signal, the scheduler answers. Then it submits at
most as many cases as the cluster has worker threads (so that a dying worker takes only its own
case with it) and writes each result to the store (:mod:`orchestrator.campaign.store`).

Failure statuses: ``fault`` (SimulationError: an FMU failed, a signal diverged), ``error`` (the case
could not start: a bad value, an unreadable .ssv), ``timeout`` (still running after ``timeout``
seconds; its worker process is then replaced), ``crashed`` (the worker process died running it,
e.g. a segfault or abort() in an FMU, twice: once more on a fresh worker).

Memory maps: a worker loads each FMU once (per file content) and runs every case on that library,
so cases leave no maps behind. As a safety net (an FMU that maps memory per instance), a worker
whose headroom (reported with each result) would not hold two more cases and a margin is
replaced by its nanny once it runs no case; the driver submits no case meanwhile, so the case
that would not have fitted runs on a fresh process and nothing is retried or lost.
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
import socket
import sys
import time
import warnings
from collections import deque
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from urllib.parse import urlparse

from dobsim.orchestrator.campaign import store
from dobsim.orchestrator.campaign.design import SEEDS, SSV, DesignError, resolve_seeds
from dobsim.orchestrator.campaign.metrics import check_signals, parse
from dobsim.orchestrator.campaign.worker import map_limit, run_case
from dobsim.errors import CampaignError  # noqa: F401 (raised here)

STATUSES = ("ok", "fault", "error", "timeout", "crashed")
_MANAGED = ("out_dir", "progress", "save_state_at", "resume_from")  # the campaign decides these
_ATTEMPTS = 2  # a case that kills its worker runs once more on another, then counts as crashed
MAP_MARGIN = 256  # memory maps kept free beyond two cases' worth: threads, malloc arenas, imports


@dataclass
class Case:
    """One case: its content-hash id, its parameters and its .ssv files (in applying order)."""

    id: str
    parameters: dict
    ssv: tuple


@dataclass
class CaseTable:
    """The outcome of :func:`run`.

    ``frame``: one row per case of the design, in design order (columns: see
    :mod:`orchestrator.campaign.store`); ``out``: the campaign folder; ``ran``: cases computed by
    this call; ``reused``: cases taken from the store; ``metrics``: the metric columns.
    """

    frame: object
    out: Path
    ran: int
    reused: int
    metrics: tuple = ()

    def __len__(self):
        return len(self.frame)

    def best(self, metric, minimize=True):
        """The ok case (a row, pandas Series) with the smallest (or largest) ``metric``.

        Parameters
        ----------
        metric : str
            A metric column of the table.
        minimize : bool, optional
            Smallest (default) or largest value.

        Returns
        -------
        pandas.Series or None
            The row; None when no ok case has a value of ``metric``.

        Raises
        ------
        KeyError
            The table has no column ``metric``.
        """
        ok = self.frame[self.frame.status == "ok"]
        if metric not in self.frame.columns:
            raise KeyError(f"no metric {metric!r}; columns: {', '.join(self.frame.columns)}")
        if ok.empty or ok[metric].isna().all():
            return None
        return ok.loc[ok[metric].idxmin() if minimize else ok[metric].idxmax()]

    def failures(self):
        """The rows whose status is not ok.

        Returns
        -------
        pandas.DataFrame
            The rows with status fault, error, timeout or crashed.
        """
        return self.frame[self.frame.status != "ok"]

    def trajectory(self, case_id):
        """The kept trajectory of one case (DataFrame: time, component.variable ...).

        Parameters
        ----------
        case_id : str
            Id of the case (16 hex digits).

        Returns
        -------
        pandas.DataFrame
            Its stored trajectory: column ``time`` [s], then one float64 column per signal.
        """
        return store.load_trajectory(self.out, case_id)

    def summary(self, best=None):
        """A few lines: counts per status, the best case by ``best`` ("metric" or "metric:max"),
        and the first failures.

        Parameters
        ----------
        best : str, optional
            ``"metric"`` (smallest) or ``"metric:max"`` (largest) to name the best case by.

        Returns
        -------
        str
            The summary, lines joined by newlines (at most ten failures listed).
        """
        counts = self.frame.status.value_counts()
        lines = [f"{len(self.frame)} cases ({self.ran} run now, {self.reused} from the store): "
                 + ", ".join(f"{counts.get(s, 0)} {s}" for s in STATUSES if counts.get(s, 0))]
        if best:
            metric, _, how = best.partition(":")
            row = self.best(metric, minimize=how != "max")
            if row is not None:
                varied = {k: row[k] for k in self.frame.columns if "." in k and k not in self.metrics}
                lines.append(f"best {metric} = {row[metric]:.6g}: case {row.case_id} "
                             + " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                                        for k, v in varied.items()))
        for _, row in self.failures().head(10).iterrows():
            lines.append(f"  {row.status:8s} {row.case_id}: {row.message}")
        if len(self.failures()) > 10:
            lines.append(f"  ... {len(self.failures()) - 10} more failures in {self.out / store.TABLE}")
        return "\n".join(lines)


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@lru_cache(maxsize=None)
def _ssv_id(name):
    return _sha256(name) if Path(name).is_file() else name


def case_id(system_sha, parameters, ssv, options):
    """Content hash (16 hex digits) of the system's bytes, the case's parameters and .ssv files
    (by content where they are files here, else by name) and the run options.

    Parameters
    ----------
    system_sha : str
        sha256 (hex) of the system file.
    parameters : dict
        ``{"component.variable": value}`` of the case.
    ssv : sequence of str
        The case's .ssv files, in applying order.
    options : dict
        The run options.

    Returns
    -------
    str
        The case id, 16 hex digits.
    """
    ssv_ids = [_ssv_id(str(s)) for s in ssv]
    doc = json.dumps({"system": system_sha, "parameters": parameters, "ssv": ssv_ids,
                      "options": options}, sort_keys=True, default=str)
    return hashlib.sha256(doc.encode()).hexdigest()[:16]


def _probe(system, options, parameters, ssv, labels=None):
    """Names of the recorded signals and the seeds of the system loaded with these parameters
    (read, resolved and checked; no FMU binary loaded: the workers load them). Any load error is
    raised as CampaignError."""
    from dobsim.orchestrator.execution import Execution, RunOptions
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ex = Execution(system, RunOptions(**options), parameters, ssv, where=labels, load_binaries=False)
    except TypeError as err:  # an option RunOptions does not have
        raise CampaignError(f"run options: {err}") from None
    except (ValueError, KeyError, OSError) as err:
        raise CampaignError(str(err).strip("'\"")) from None
    try:
        return list(ex.names) + list(ex.string_names), dict(ex.metadata()["seeds"])
    finally:
        ex.close()


def plan(system, cases, options, metrics, sources=None):
    """Validate a campaign and give its cases ids; raises CampaignError before anything runs.

    Parameters
    ----------
    system : str or pathlib.Path
        The .ssp archive (or .ssd file).
    cases : list of dict
        The design (see :mod:`orchestrator.campaign.design`).
    options : dict or None
        Run options for every case (``parameters`` and ``ssv`` apply under each case's own).
    metrics : sequence of str
        Metric expressions (:mod:`orchestrator.campaign.metrics`).
    sources : dict, optional
        ``{parameter: the option that gave it}`` (``"--grid"``), named in messages (default: "design").

    Returns
    -------
    (list of Case, dict)
        The cases, and what campaign.json records (system sha256, options, metrics, design).

    Raises
    ------
    CampaignError
        No such system file, managed options given, an empty design, a bad parameter name or
        wildcard, duplicate or reserved metric names, or a system that does not load.
    MetricError
        A metric does not parse or names a signal that is not recorded.
    """
    system = Path(system)
    if not system.is_file():
        raise CampaignError(f"{system}: no such system file")
    options = {k: v for k, v in dict(options or {}).items() if v is not None}
    managed = sorted(set(options) & set(_MANAGED))
    if managed:
        raise CampaignError(f"run options: {', '.join(managed)} cannot be given to a campaign")
    base_params, base_ssv = dict(options.pop("parameters", {}) or {}), tuple(options.pop("ssv", ()) or ())
    cases = list(cases)
    parsed = _checked_design(cases, metrics)

    recorded, seed_names = _probe_design(system, options, cases, base_params, base_ssv, sources)
    try:
        cases = resolve_seeds(cases, list(seed_names))
    except DesignError as err:
        raise CampaignError(str(err)) from None
    check_signals(parsed, recorded)

    sha = _sha256(system)
    out = []
    for c in cases:
        params = {**base_params, **{k: v for k, v in c.items() if k != SSV}}
        ssv = base_ssv + tuple(str(s) for s in c.get(SSV, ()))
        out.append(Case(case_id(sha, params, ssv, options), params, ssv))
    info = {"system": str(system.resolve()), "system_sha256": sha, "options": options,
            "base_parameters": base_params, "base_ssv": list(base_ssv), "metrics": list(metrics),
            "signals": recorded, "seeds": seed_names,
            "design": [{k: list(v) if k == SSV else v for k, v in c.items()} for c in cases]}
    return out, info


def _probe_design(system, options, cases, base_params, base_ssv, sources):
    """(recorded signals, seed names) of the system probed with every parameter of the design
    (its first value) under each distinct list of .ssv files."""
    ssv_sets = {base_ssv + tuple(str(s) for s in c.get(SSV, ())) for c in cases}
    union = {}
    for c in cases:
        for k, v in c.items():
            if k not in (SEEDS, SSV):
                union.setdefault(k, v)
    first, *others = sorted(ssv_sets)
    labels = {k: (sources or {}).get(k, "design") for k in union}
    recorded, seed_names = _probe(system, options, {**base_params, **union}, list(first), labels)
    for s in others:  # every parameter set must load too
        _probe(system, options, {**base_params, **union}, list(s), labels)
    return recorded, seed_names


def _checked_design(cases, metrics):
    """The parsed metrics; CampaignError for an empty design, a parameter name that is not
    component.variable, a wildcard other than '*.seed', or a metric column name used twice or reserved."""
    if not cases:
        raise CampaignError("design: empty (no cases)")
    for c in cases:
        for key in c:
            if key not in (SEEDS, SSV) and "." not in key:
                raise CampaignError(f"design: {key!r} is not a component.variable parameter name")
    parsed = [parse(m) for m in metrics]
    names = [m.name for m in parsed]
    dup = {n for n in names if names.count(n) > 1} | (set(names) & set(store.COLUMNS + (SSV,)))
    if dup:
        raise CampaignError(f"metrics: column name(s) {', '.join(sorted(dup))} used twice or reserved")
    if any("*" in k for c in cases for k in c if k != SEEDS):
        raise CampaignError("design: only '*.seed' may use a wildcard")
    return parsed


def _needs_run(case, stored, metric_names, keep, out, retry_failed):
    row = stored.get(case.id)
    if row is None:
        return True
    if row["status"] != "ok":
        return retry_failed
    if any(row.get(m) is None or row.get(m) != row.get(m) for m in metric_names):  # missing or NaN
        return True
    return keep and not store.has_trajectory(out, case.id)


def _reachable(address):
    url = urlparse(address if "://" in address else f"tcp://{address}")
    if url.scheme != "tcp":
        return
    try:
        socket.create_connection((url.hostname, url.port or 8786), timeout=5).close()
    except OSError as err:
        raise CampaignError(f"scheduler {address}: cannot connect ({err.strerror or err})") from None


@contextmanager
def _client(workers, scheduler):
    """A Dask client: on ``scheduler`` (address or Client) or on a LocalCluster of ``workers``."""
    import dask
    from distributed import Client, LocalCluster
    if isinstance(scheduler, Client):
        yield scheduler, f"scheduler {scheduler.scheduler.address}"
        return
    if scheduler:
        _reachable(scheduler)
        try:
            client = Client(scheduler, timeout=10)
        except OSError as err:
            raise CampaignError(f"scheduler {scheduler}: {err}") from None
        try:
            yield client, f"scheduler {scheduler}"
        finally:
            client.close()
        return
    n = (os.cpu_count() or 1) if workers is None else int(workers)
    if n < 1:
        raise CampaignError(f"workers: need at least 1, got {workers}")
    # allowed-failures 0: a task whose worker dies fails at once; the driver decides on a retry.
    # worker-saturation 1: a worker holds one case per thread, none queued behind it (Dask's 1.1
    # lets a single-threaded worker take a second case that a replacement would then wait for)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        yield client, f"LocalCluster of {n} single-threaded worker process(es)"
    finally:
        client.close()
        cluster.close()


def _payload(system, cases, ship):
    """What the workers get: the absolute path, or the archive's (and local .ssv files') bytes."""
    ssv_local = sorted({s for c in cases for s in c.ssv if Path(s).is_file()})
    if ship == "path":
        return str(Path(system).resolve()), {s: str(Path(s).resolve()) for s in ssv_local}
    keys = {s: f"ssv/{_sha256(s)[:16]}-{Path(s).name}" for s in ssv_local}
    payload = {"sha256": _sha256(system), "ssp": Path(system).read_bytes(),
               "ssv": {keys[s]: Path(s).read_bytes() for s in ssv_local}}
    return payload, keys


def _row(case, r, attempts):
    row = {"case_id": case.id, "status": r["status"], "message": r["message"],
           "wall_time": float(r["wall_time"]), "worker": r["worker"], "attempts": attempts}
    row.update(case.parameters)
    row.update({k: v for k, v in r["seeds"].items() if k not in row})
    row[SSV] = "+".join(case.ssv) if case.ssv else None
    row.update(r["metrics"])
    return row


def _replace_workers(client, addresses, count=0, timeout=30):
    """End worker processes (their nannies start fresh ones); wait (up to ``timeout`` seconds)
    until the scheduler lists none of them and at least ``count`` running workers (a case is
    only given to a running one)."""
    from dobsim.orchestrator.campaign.worker import stop_process
    client.run(stop_process, workers=sorted(addresses), wait=False)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        workers = client.scheduler_info()["workers"]
        if not addresses & set(workers) and sum(w["status"] == "running" for w in workers.values()) >= count:
            return
        time.sleep(0.05)


def short_of_maps(maps):
    """Whether a worker's memory maps would not hold two more cases and :data:`MAP_MARGIN`.

    Parameters
    ----------
    maps : dict or None
        ``used``, ``limit``, ``per_case`` [memory maps] (see
        :func:`orchestrator.campaign.worker.map_headroom`); None: not known (no /proc).

    Returns
    -------
    bool
        ``limit - used < 2 per_case + MAP_MARGIN``.
    """
    return maps is not None and maps["limit"] - maps["used"] < 2 * maps["per_case"] + MAP_MARGIN


def _recycle(client, tired):
    """Replace the workers of ``tired`` that have a nanny and run no task by fresh processes.

    Returns
    -------
    (set, set)
        The workers still busy (to restart later) and those without a nanny (never restarted).
    """
    info = client.scheduler_info()["workers"]
    tired = {w for w in tired if w in info}  # gone meanwhile (died, replaced): nothing to do
    no_nanny = {w for w in tired if not info[w].get("nanny")}
    busy = {w for w, keys in client.processing(sorted(tired - no_nanny)).items() if keys}
    idle = tired - no_nanny - busy
    if idle:
        # not client.restart_workers: now and then its nanny does not start a new process and
        # the call waits 2 minutes (distributed 2026.11); and the driver must wait for the new
        # worker, else the next case is queued behind a busy one
        _replace_workers(client, idle, len(info))
    return busy, no_nanny


def run(system, cases, options=None, out="campaign", workers=None, scheduler=None, metrics=(),
        keep_trajectories=False, progress=True, timeout=None, retry_failed=False, ship=None, sources=None):
    """Run every case of a design on Dask, resumably, and return the case table.

    Parameters
    ----------
    system : path
        The .ssp archive (or .ssd file) every case runs.
    cases : list of dict
        ``{"component.variable": value, "ssv": (files...)}`` per case (see
        :mod:`orchestrator.campaign.design`); ``"*.seed"`` stands for every seed parameter.
    options : dict
        Keyword options of :func:`orchestrator.simulate` applied to every case (master, step,
        stop, rates, record_every, divergence_limit, convention, kernel, ...); ``parameters`` and
        ``ssv`` there apply to every case, under the case's own.
    out : path
        Campaign folder (store layout in :mod:`orchestrator.campaign.store`). Cases already
        stored there with status ok (same id) are not run again.
    workers : int
        Worker processes of the LocalCluster (default: one per core); ignored with ``scheduler``.
    scheduler : str or distributed.Client
        Address of a running Dask scheduler (``tcp://HOST:8786``) or a client to use instead.
    metrics : sequence of str
        Metric expressions (:mod:`orchestrator.campaign.metrics`), evaluated in the worker.
    keep_trajectories : bool
        Also store every case's trajectory in OUT/runs/<case-id>.parquet.
    progress : bool
        Print the cluster, the dashboard and a progress bar over cases (stderr).
    timeout : float
        Wall-clock limit per case [s]; a case over it is recorded as ``timeout``.
    retry_failed : bool
        Also rerun the stored cases whose status is not ok.
    ship : {"path", "bytes"}
        How workers get the system: its absolute path (shared file system; the LocalCluster
        default) or its bytes, uploaded once per worker (the default with ``scheduler``).
    sources : dict, optional
        ``{parameter: the option that gave it}``, named in messages about it (see :func:`plan`).

    Returns
    -------
    CaseTable

    Raises
    ------
    CampaignError
        A bad ``timeout`` or ``ship``, a campaign that fails :func:`plan`, or an unreachable scheduler.
    """
    _check_engine_options(timeout, ship)
    todo_cases, info = plan(system, cases, options, metrics, sources)
    metric_names = [parse(m).name for m in metrics]
    out = Path(out)
    todo = _to_run(todo_cases, out, metric_names, keep_trajectories, retry_failed)
    _write_campaign(out, info, todo_cases, cases, keep_trajectories, timeout)
    rows = []
    if todo:
        with _client(workers, scheduler) as (client, where):
            _announce(client, where, len(todo_cases), len(todo), progress)
            rows = _execute(client, system, todo, info["options"], list(metrics), keep_trajectories,
                            timeout, ship or ("bytes" if scheduler else "path"), out, progress)
    return _case_table(out, [c.id for c in todo_cases], rows, metric_names)


def _check_engine_options(timeout, ship):
    """CampaignError for a bad ``timeout`` or ``ship`` or a bad ``DOBSIM_MAP_LIMIT``."""
    if timeout is not None and not timeout > 0:
        raise CampaignError(f"timeout must be > 0 s, got {timeout}")
    if ship not in (None, "path", "bytes"):
        raise CampaignError(f"ship must be 'path' or 'bytes', got {ship!r}")
    try:
        map_limit()
    except ValueError as err:
        raise CampaignError(str(err)) from None


def _to_run(cases, out, metric_names, keep, retry_failed):
    """The cases to run (each id once, in design order): those the store in ``out`` does not
    hold complete (see :func:`_needs_run`)."""
    stored = {r["case_id"]: r for r in store.compact(out).to_dict("records")}  # a killed run's files
    return [c for c in dict((c.id, c) for c in cases).values()
            if _needs_run(c, stored, metric_names, keep, out, retry_failed)]


def _write_campaign(out, info, cases, design, keep, timeout):
    """campaign.json: what :func:`plan` answered (``info``, completed here) and how the cases run."""
    info.update(keep_trajectories=keep, timeout=timeout, case_ids=[c.id for c in cases],
                spec=getattr(design, "spec", None), dobsim_version=_version())
    store.write_campaign(out, info)


def _announce(client, where, n_cases, n_todo, progress):
    """With ``progress``: one line on stderr, the cases, where they run and the dashboard."""
    dashboard = _dashboard(client)
    if progress:
        print(f"campaign: {n_cases} cases, {n_cases - n_todo} in the store, {n_todo} to run on a {where}; "
              + (f"dashboard {dashboard}" if dashboard else "no dashboard"), file=sys.stderr, flush=True)


def _case_table(out, order, rows, metric_names):
    """The CaseTable of the store in ``out``: one row per case id of ``order``, in that order."""
    frame = store.compact(out, order, rows)
    frame = frame.set_index("case_id").loc[list(dict.fromkeys(order))].reset_index()
    return CaseTable(frame, out, len(rows), len(dict.fromkeys(order)) - len(rows), tuple(metric_names))


def _dashboard(client):
    """The Dask dashboard's address when the scheduler serves one, else None (its status pages
    need bokeh installed where the scheduler runs)."""
    return client.dashboard_link if "dashboard" in client.scheduler_info().get("services", {}) else None


def _version():
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("dobsim")
    except PackageNotFoundError:
        return "unknown"


def _execute(client, system, todo, options, metrics, keep, timeout, ship, out, progress):
    """Run the cases, at most one per worker thread at a time; returns their rows, stored."""
    ref, ssv_map = _payload(system, todo, ship)
    upload = None
    if ship == "bytes":  # every worker writes the files before it runs a case, replacements too
        from dobsim.orchestrator.campaign.upload import Upload
        upload = Upload(ref)
        client.register_plugin(upload)
        ref = {"sha256": ref["sha256"], "ssv": sorted(ref["ssv"])}
    # on a shared file system the workers write the trajectories themselves, in parallel
    keep = str((out / store.RUNS).resolve()) if keep and ship == "path" else keep
    flight = _Flight(client, todo, out, (ref, ssv_map, options, metrics, keep, timeout))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), unit="case", desc="cases", mininterval=0.5)
    try:
        return flight.run(bar)
    finally:
        if bar is not None:
            bar.close()
        if upload is not None:
            client.unregister_worker_plugin(upload.name)


class _Flight:
    """The cases of :func:`_execute`: queued, running (futures), finished and stored; the
    workers short of memory maps (``tired``) and those that cannot be replaced (``no_nanny``).

    Parameters
    ----------
    client : distributed.Client
    todo : list of Case
    out : Path
        The campaign folder.
    case_args : tuple
        ``(ref, ssv_map, options, metrics, keep, timeout)``: what every case is run with.
    """

    def __init__(self, client, todo, out, case_args):
        from distributed import as_completed
        self.client, self.out, self.case_args = client, out, case_args
        self.queue, self.running, self.ac = deque((c, 1) for c in todo), {}, as_completed()
        self.tired, self.no_nanny = set(), set()
        self.counts = dict.fromkeys(STATUSES, 0)

    def run(self, bar):
        """Submit, collect and store until every case has a row; the rows, in finishing order."""
        rows = []
        slots = self.slots()
        while self.queue or self.running:
            while self.queue and len(self.running) < slots and not self.tired:  # a tired worker gets no case
                self.submit(*self.queue.popleft())
            finished = [self.finished(f) for f in self.ac.next_batch(block=True)]
            finished = [row for row in finished if row is not None]
            if self.tired:
                self.recycle()
            if finished:
                store.write_cases(self.out, finished)  # before waiting again: a kill loses only cases in flight
                rows += finished
                slots = self.slots()  # workers may come and go
                if bar is not None:
                    bar.set_postfix({k: v for k, v in self.counts.items() if v}, refresh=False)
                    bar.update(len(finished))
        return rows

    def slots(self):
        """Cases run at once: the cluster's worker threads."""
        return max(1, sum(self.client.nthreads().values()))

    def submit(self, case, attempt):
        """Submit one case (its ``attempt``-th run)."""
        ref, ssv_map, options, metrics, keep, timeout = self.case_args
        f = self.client.submit(run_case, ref, case.id, case.parameters, [ssv_map.get(s, s) for s in case.ssv],
                               options, metrics, keep, timeout, key=f"dobsim-case-{case.id}-{attempt}",
                               pure=False, retries=0)
        self.running[f.key] = (case, attempt)
        self.ac.add(f)

    def finished(self, f):
        """The row of a finished future (its trajectory stored); None when it runs once more."""
        case, attempt = self.running.pop(f.key)
        r = _outcome(f, attempt)
        f.release()
        if r is None:  # its worker died: once more, on another worker
            self.queue.appendleft((case, attempt + 1))
            return None
        if r["status"] == "timeout":
            _replace_workers(self.client, {r["worker"]})
        elif short_of_maps(r.get("maps")) and r["worker"] not in self.no_nanny:
            self.tired.add(r["worker"])
        if r["trajectory"] is not None:
            store.write_trajectory(self.out, case.id, *r["trajectory"])
        row = _row(case, r, attempt)
        self.counts[r["status"]] += 1
        return row

    def recycle(self):
        """Replace the idle tired workers (:func:`_recycle`); say once which cannot be."""
        self.tired, stuck = _recycle(self.client, self.tired)
        if stuck - self.no_nanny:
            self.no_nanny |= stuck
            print(f"campaign: worker(s) {', '.join(sorted(stuck))} have no nanny and cannot be "
                  "replaced; they fail cases once out of memory maps (vm.max_map_count)",
                  file=sys.stderr, flush=True)


def _outcome(future, attempt):
    """The worker's dict for a finished future; None when its worker died and a retry is due."""
    from distributed.scheduler import KilledWorker
    if future.status != "error":
        return future.result()
    exc = future.exception()
    if isinstance(exc, KilledWorker):
        if attempt < _ATTEMPTS:
            return None
        status, message = "crashed", f"the worker process died running this case ({attempt} times)"
    else:
        status, message = "error", f"{type(exc).__name__}: {exc}"
    return {"status": status, "message": message, "wall_time": float("nan"), "worker": None,
            "seeds": {}, "metrics": {}, "trajectory": None}
