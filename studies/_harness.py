"""The study harness: one interface, one way to run cases, one report format for every paper.

    dobsim reproduce PAPER [--out DIR] [--quick] [--only SCENARIO,...] [--workers N | --scheduler ADDR]
                           [--build DIR]
    dobsim reproduce --list

A paper's study (``studies/PAPER/reproduce.py``) defines ``TITLE``, ``cases(quick)`` (the runs, as
:class:`Case`) and ``evaluate(results, report, quick)`` (checks, tables and figures from the runs).
The harness resolves the systems in the build folder (rebuilding it when the sources changed), runs
the cases as campaigns of ``orchestrator.campaign`` on Dask (:func:`run_cases`; stored and resumed
under OUT/campaigns), collects every check as a :class:`Check` record and writes
``OUT/report.json`` and ``OUT/report.md``. The exit status is 1 when any check has verdict ``fail``.
"""
from __future__ import annotations

import argparse
import hashlib
import importlib
import json
import math
import multiprocessing
import os
import shlex
import sys
import time
import traceback
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
PAPERS = ("liu2024", "flexjoint", "qcm", "oadp")
SOURCES = ("fmus", "controllers", "plants", "ssp")   # what the FMUs and the packed systems are made of
STAMP = "sources.sha256"
VERDICTS = ("pass", "fail", "not-reproduced")


# --- cases and running them ---------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One run of a packed system.

    Parameters
    ----------
    key : str
        Scenario name, unique in the paper (``--only`` selects by prefix).
    system : str
        Stem of the archive in BUILD/ssp/PAPER/.
    ssv : tuple of str
        Parameter sets packed in the archive, applied in order (names under resources/).
    parameters : dict
        Extra ``component.variable: value`` overrides.
    step, stop : float or None
        Communication step and stop time [s]; None: the SSD's.
    divergence_limit : float or None
        Passed to ``orchestrator.simulate``; None: the SSD's.
    reduce : callable
        ``reduce(result, error) -> dict`` turns the case's recorded trajectory, as an orchestrator
        Result (complete, or up to the fault when ``error`` holds its message), into the arrays and
        numbers the evaluation needs.
    """
    key: str
    system: str
    reduce: object
    ssv: tuple = ()
    parameters: dict = field(default_factory=dict)
    step: float | None = None
    stop: float | None = None
    divergence_limit: float | None = None


def _result(names, time, data, step, seeds):
    """An orchestrator Result from a campaign trajectory (what a Case's reduce reads)."""
    from dobsim.orchestrator.results import Result
    res = Result(names, [""] * len(names), {"step": step, "seeds": seeds})
    res.add(time, data)
    return res


def _run_group(client, path, options, group, store, ship):
    """One campaign: the cases of one archive that share step, stop and divergence limit."""
    from dobsim.orchestrator import campaign
    design = [{**c.parameters, "ssv": tuple(f"resources/{s}" for s in c.ssv)} for c in group]
    t0 = time.perf_counter()
    table = campaign.run(path, design, options, out=store, scheduler=client, keep_trajectories=True,
                         progress=False, ship=ship)
    seed_names = json.loads((Path(store) / "campaign.json").read_text()).get("seeds", [])
    out = []
    for c, row in zip(group, table.frame.to_dict("records")):
        error = None if row["status"] == "ok" else f"{Path(path).stem}: {row['message']}"
        data, t_end, step = {}, float("nan"), options.get("step")
        try:
            traj = campaign.load_trajectory(store, row["case_id"])
        except FileNotFoundError:   # an error before the first step: nothing recorded
            traj = None
        if traj is not None and len(traj):
            t = traj["time"].to_numpy()
            names = [n for n in traj.columns if n != "time"]
            step = step or (float(t[1] - t[0]) if len(t) > 1 else None)
            seeds = {n: row[n] for n in seed_names if n in row}
            data = c.reduce(_result(names, t, traj[names].to_numpy(), step, seeds), error)
            t_end = float(t[-1])
        out.append(dict(key=c.key, error=error, seconds=float(row["wall_time"]), step=step, t_end=t_end,
                        seeds={n: row[n] for n in seed_names if n in row}, data=data))
    return out, time.perf_counter() - t0


def _run_group_at(address, path, options, group, store, ship):
    """:func:`_run_group` in a process of its own, with its own client of the scheduler at ``address``
    (fmpy changes the process's working directory while it loads an FMU, so the campaigns' planning
    runs, which load FMUs in the driver, must not share a process)."""
    from distributed import Client
    with Client(address, timeout=30) as client:
        return _run_group(client, path, options, group, store, ship)


def _scheduler(workers, scheduler):
    """(address, local cluster or None): the given scheduler, or a LocalCluster of ``workers``
    single-threaded worker processes."""
    import logging
    import socket
    from urllib.parse import urlparse

    import dask
    from distributed import LocalCluster
    if scheduler:
        where = urlparse(scheduler if "://" in scheduler else f"tcp://{scheduler}")
        try:
            socket.create_connection((where.hostname, where.port or 8786), timeout=3).close()
        except OSError as err:
            raise SystemExit(f"dobsim reproduce: scheduler {scheduler}: {err}") from None
        return scheduler, None
    # allowed-failures 0: a case whose worker dies fails at once (the campaign engine's rule)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
    return cluster.scheduler_address, cluster


def run_cases(cases, workers=None, scheduler=None, store="campaigns", progress=print):
    """Run the cases as campaigns (``orchestrator.campaign``); the one place where the studies run
    simulations.

    The cases of one archive with the same step, stop and divergence limit form one campaign
    (stored, and resumed, under ``store``); on a local cluster up to four campaigns run side by side,
    each planned in a process of its own.
    Every case keeps its trajectory, which its ``reduce`` turns into what the evaluation needs.

    Parameters
    ----------
    cases : list of (Case, pathlib.Path)
        Each case with the archive it runs.
    workers : int, optional
        Worker processes of the local Dask cluster (default: one per core).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://HOST:8786``) instead of a local cluster.
    store : str or pathlib.Path, optional
        Folder of the campaign stores (one sub-folder per campaign); cases stored there from an
        earlier call with the same archive bytes, parameters and options are not run again.
    progress : callable, optional
        Called with one line per finished case.

    Returns
    -------
    dict
        key -> {"key", "error" (None or the fault's message), "seconds", "step", "t_end", "seeds",
        "data" (the case's reduce output)}, in the order of ``cases``.

    Raises
    ------
    SystemExit
        When the scheduler cannot be reached.
    """
    groups = {}
    for c, p in cases:
        options = {k: v for k, v in (("step", c.step), ("stop", c.stop), ("divergence_limit", c.divergence_limit))
                   if v is not None}
        groups.setdefault((str(p), tuple(sorted(options.items()))), []).append(c)
    done = {}
    if not groups:
        return done
    address, cluster = _scheduler(workers, scheduler)
    # Local workers read the archives from this file system and the campaigns run side by side. A
    # remote scheduler gets the archive bytes, one campaign at a time: the engine scatters them
    # under fixed keys, so two campaigns in flight on one scheduler would overwrite each other's.
    ship, side_by_side = ("path", min(len(groups), 4)) if cluster is not None else ("bytes", 1)
    try:
        # spawned, not forked: this process runs the local cluster's threads
        with ProcessPoolExecutor(side_by_side, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = [pool.submit(_run_group_at, address, path, dict(opts), group, Path(store) / (
                           Path(path).stem + "-" + hashlib.sha1(repr(opts).encode()).hexdigest()[:8]), ship)
                       for (path, opts), group in groups.items()]
            for fut in as_completed(futures):
                outs, _ = fut.result()
                for out in outs:
                    done[out["key"]] = out
                    status = f"  [{out['error'].split(': ', 1)[-1][:70]}]" if out["error"] else ""
                    progress(f"  ran {out['key']:<24} step {_fmt(out['step'])} s  {out['seconds']:6.1f} s{status}")
    finally:
        if cluster is not None:
            cluster.close()
    return {c.key: done[c.key] for c, _ in cases}


def signals(res, names, every=1, matrix=False):
    """The named signals of a Result as arrays, every ``every``-th sample (a Case's reduce helper).

    Parameters
    ----------
    res : orchestrator.Result
        A run's result.
    names : iterable of str
        ``component.variable`` names; a name without an index that the result holds as
        ``name[1]``, ``name[2]``, ... is returned as a (K, n) matrix. Names the result lacks are left out.
    every : int, optional
        Decimation.
    matrix : bool, optional
        Return every signal as a (K, n) matrix, a scalar one as (K, 1).

    Returns
    -------
    dict
        "time" and each name -> numpy.ndarray.
    """
    out = {"time": np.asarray(res.time)[::every].copy()}
    for name in names:
        if matrix and (name in res.names or f"{name}[1]" in res.names):
            out[name] = np.asarray(res.vector(name))[::every].copy()
        elif name in res.names:
            out[name] = np.asarray(res[name])[::every].copy()
        elif f"{name}[1]" in res.names:
            out[name] = np.asarray(res.vector(name))[::every].copy()
    return out


# --- the build ----------------------------------------------------------------------------------
def source_hash(root=ROOT):
    """SHA-256 over the files the FMUs and packed systems are made of (fmus/, controllers/, plants/,
    ssp/: relative path and content of every file, caches excluded).

    Parameters
    ----------
    root : pathlib.Path, optional
        Checkout root.

    Returns
    -------
    str
        Hex digest.
    """
    h = hashlib.sha256()
    for top in SOURCES:
        for p in sorted((Path(root) / top).rglob("*")):
            if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc":
                h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def ensure_build(build_dir, progress=print):
    """Make sure ``build_dir`` holds the FMUs and archives of the current sources.

    The folder records the :func:`source_hash` it was built from in ``sources.sha256``; when that is
    missing or differs, every FMU is rebuilt and every system repacked (``dobsim build``).

    Parameters
    ----------
    build_dir : str or pathlib.Path
        The build folder (fmus/, ssp/).
    progress : callable, optional
        Told when a rebuild happens.

    Returns
    -------
    pathlib.Path
        The build folder.
    """
    from dobsim.fmus.tooling import build
    build_dir = Path(build_dir)
    digest = source_hash()
    stamp = build_dir / STAMP
    if stamp.is_file() and stamp.read_text().strip() == digest:
        return build_dir
    progress(f"sources changed since {build_dir} was built (or it has no {STAMP}): rebuilding ...")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        build(build_dir, progress=lambda m: None)
    stamp.write_text(digest + "\n")
    return build_dir


# --- checks and the report ----------------------------------------------------------------------
@dataclass(frozen=True)
class Tol:
    """How close a measured value must be to its reference.

    Parameters
    ----------
    kind : str
        "rel" (|m / ref - 1| <= value), "abs" (|m - ref| <= value), "factor" (ref / value <= m <=
        ref * value), "range" (value[0] <= m <= value[1]; the reference is only shown), "max"
        (m <= value), "min" (m >= value).
    value : float or tuple of float
        The bound.
    """
    kind: str
    value: object

    def holds(self, measured, reference):
        """True when ``measured`` is within this tolerance of ``reference``.

        Parameters
        ----------
        measured, reference : float
            The values.

        Returns
        -------
        bool

        Raises
        ------
        ValueError
            For an unknown tolerance kind.
        """
        m = float(measured)
        if not math.isfinite(m):
            return False
        v = self.value
        if self.kind == "rel":
            return abs(m - reference) <= v * abs(reference)
        if self.kind == "abs":
            return abs(m - reference) <= v
        if self.kind == "factor":
            lo, hi = sorted((reference / v, reference * v))
            return lo <= m <= hi
        if self.kind == "range":
            return v[0] <= m <= v[1]
        if self.kind == "max":
            return m <= v
        if self.kind == "min":
            return m >= v
        raise ValueError(f"unknown tolerance kind {self.kind!r}")

    def __str__(self):
        v = self.value
        return {"rel": lambda: f"±{v * 100:g} %", "abs": lambda: f"±{v:g}", "factor": lambda: f"×÷{v:g}",
                "range": lambda: f"in [{v[0]:g}, {v[1]:g}]", "max": lambda: f"≤ {v:g}",
                "min": lambda: f"≥ {v:g}"}[self.kind]()


@dataclass
class Check:
    """One check of a reproduction: a record of report.json.

    Parameters
    ----------
    paper, scenario, quantity : str
        What was measured, where.
    measured : float, str or bool
        The value dobsim measured (a claim: its evidence as text).
    reference : float, str or None
        The value it is compared with.
    source : str
        "spec" (our numerically checked reading of the paper) or "paper" (the paper itself).
    tolerance : str
        The tolerance as text ("±10 %", "claim", ...).
    verdict : str
        "pass", "fail" or "not-reproduced" (a claim of the paper that dobsim, like the spec, finds not
        to hold; ``reason`` says why).
    reason : str
        Why a claim is not reproduced (empty otherwise).
    section : str
        The report section it is shown in.
    """
    paper: str
    scenario: str
    quantity: str
    measured: object
    reference: object
    source: str
    tolerance: str
    verdict: str
    reason: str = ""
    section: str = ""


class Report:
    """Collects a paper's checks, tables and figures, grouped in sections, and writes the report.

    Parameters
    ----------
    paper : str
        The paper's folder name.
    title : str
        The paper, as cited.
    """

    def __init__(self, paper, title):
        self.paper, self.title = paper, title
        self.checks, self.measurements, self.sensitivities, self.sections = [], [], [], []
        self._tols = {}   # (scenario, quantity, str(tol)) -> the Tol of a check, for stored_sensitivity
        self.section("Runs")

    def section(self, title, text=""):
        """Start a section: the checks, notes and figures that follow belong to it.

        Parameters
        ----------
        title : str
            Heading.
        text : str, optional
            What the section tests (markdown).
        """
        self.sections.append(dict(title=title, text=text, notes=[], figures=[]))

    @property
    def _current(self):
        return self.sections[-1]

    def _add(self, scenario, quantity, measured, reference, source, tolerance, ok, reason):
        if source not in ("spec", "paper"):
            raise ValueError(f"check source must be 'spec' or 'paper', got {source!r}")
        if reason and source != "paper":
            raise ValueError("only a paper claim can be 'not reproduced' (a spec value either holds or fails)")
        verdict = "pass" if ok else ("not-reproduced" if reason else "fail")
        c = Check(self.paper, scenario, quantity, measured, reference, source, tolerance, verdict,
                  reason if verdict == "not-reproduced" else "", self._current["title"])
        self.checks.append(c)
        print(f"  {verdict.upper():14s} {scenario:22s} {quantity:28s} {_fmt(measured):>12s}  "
              f"ref {_fmt(reference)} ({source}, {tolerance})")
        return ok

    def check(self, scenario, quantity, measured, reference, tol, source="spec", not_reproduced=""):
        """A measured number against a reference value.

        Parameters
        ----------
        scenario, quantity : str
            Where and what.
        measured : float
            dobsim's value.
        reference : float
            The spec's or the paper's value.
        tol : Tol
            The tolerance.
        source : {"spec", "paper"}, optional
            Where the reference comes from.
        not_reproduced : str, optional
            Only for a paper value: why it is expected not to be reproduced; a miss is then
            reported as "not-reproduced" instead of "fail".

        Returns
        -------
        bool
            Whether it is within tolerance.
        """
        self._tols[scenario, quantity, str(tol)] = tol
        return self._add(scenario, quantity, _num(measured), _num(reference), source, str(tol),
                         tol.holds(measured, reference), not_reproduced)

    def claim(self, scenario, quantity, holds, evidence, reference, source="paper", not_reproduced=""):
        """A qualitative statement (a paper's claim, or a spec finding) judged from measured evidence.

        Parameters
        ----------
        scenario, quantity : str
            Where and the statement.
        holds : bool
            Whether the measurements confirm it.
        evidence : str
            The measured numbers it rests on.
        reference : str
            The statement's source text (e.g. "paper, Fig. 4" or the spec's value).
        source : {"spec", "paper"}, optional
        not_reproduced : str, optional
            For a paper claim the spec finds not to hold: the reason.

        Returns
        -------
        bool
        """
        return self._add(scenario, quantity, evidence, reference, source, "claim", bool(holds), not_reproduced)

    def measure(self, scenario, quantity, measured, note=""):
        """A measured value shown without a reference (context for the reader, not a check).

        Parameters
        ----------
        scenario, quantity : str
        measured : float or str
        note : str, optional
        """
        self.measurements.append(dict(paper=self.paper, scenario=scenario, quantity=quantity,
                                      measured=_num(measured), note=note, section=self._current["title"]))

    def sensitivity(self, scenario, quantity, measured, ensembles, perturbations, where, reference=None, tol=None):
        """How far a quantity moves under perturbations that leave the run's meaning unchanged (a start
        value one ulp off, another libm or BLAS, a seed the spec leaves open), as measured elsewhere:
        shown next to this run's value, a record of report.json's "sensitivity".

        Parameters
        ----------
        scenario, quantity : str
            Where and what.
        measured : float
            This run's value.
        ensembles : dict
            Ensemble name -> {variant: value}: the measured values.
        perturbations : str
            What was varied.
        where : str
            Where (machine, versions, commit) and how it was measured.
        reference : float, optional
            A reference value; with ``tol``, each ensemble counts how many of its values ``tol`` holds
            for (the verdict on the ensemble).
        tol : Tol, optional
        """
        rows = []
        for name, values in ensembles.items():
            v = np.asarray(list(values.values()), dtype=float)
            rows.append(dict(name=name, n=len(v), mean=float(v.mean()),
                             std=float(v.std(ddof=1)) if len(v) > 1 else 0.0, min=float(v.min()), max=float(v.max()),
                             within=(f"{sum(tol.holds(x, reference) for x in v)}/{len(v)}" if tol is not None else None),
                             values={k: float(x) for k, x in values.items()}))
        self.sensitivities.append(dict(paper=self.paper, scenario=scenario, quantity=quantity, measured=_num(measured),
                                       reference=_num(reference), tolerance=str(tol) if tol is not None else None,
                                       perturbations=perturbations, where=where, ensembles=rows,
                                       section=self._current["title"]))

    def stored_sensitivity(self, table, perturbations, where):
        """A :meth:`sensitivity` record for every numeric check made so far whose scenario and quantity
        ``table`` holds (a paper's measured ensembles, studies/PAPER/sensitivity.py), with the check's
        reference and tolerance (so each ensemble counts how many of its values the check holds for).

        Parameters
        ----------
        table : dict
            (scenario, quantity, tolerance as text) -> {ensemble name -> {variant: value}}.
        perturbations : str
            What was varied.
        where : str
            Where and how it was measured.

        Returns
        -------
        int
            How many checks got a record.
        """
        n = 0
        for c in list(self.checks):
            key = (c.scenario, c.quantity, c.tolerance)
            if key in table and key in self._tols:
                self.sensitivity(c.scenario, c.quantity, c.measured, table[key], perturbations, where,
                                 c.reference, self._tols[key])
                n += 1
        return n

    def note(self, text):
        """A paragraph in the current section (markdown).

        Parameters
        ----------
        text : str
        """
        self._current["notes"].append(text)

    def figure(self, path, caption):
        """Embed a figure in the current section.

        Parameters
        ----------
        path : pathlib.Path
            PNG inside the output folder.
        caption : str
        """
        self._current["figures"].append((Path(path).name, caption))

    def summary(self):
        """Counts per verdict.

        Returns
        -------
        dict
            "checks" and one count per verdict.
        """
        out = {v: sum(c.verdict == v for c in self.checks) for v in VERDICTS}
        out["checks"] = len(self.checks)
        return out

    def write(self, out, meta, runs):
        """Write OUT/report.json and OUT/report.md.

        Parameters
        ----------
        out : pathlib.Path
            Output folder (the figures are already in it).
        meta : dict
            Command, options, build, sources hash, wall time.
        runs : list of dict
            One row per case: key, system, ssv, parameters, step, stop, seconds, error, seeds.

        Returns
        -------
        (pathlib.Path, pathlib.Path)
            report.json, report.md.
        """
        out = Path(out)
        doc = dict(paper=self.paper, title=self.title, summary=self.summary(), **meta, runs=runs,
                   checks=[asdict(c) for c in self.checks], measurements=self.measurements,
                   sensitivity=self.sensitivities,
                   sections=[dict(title=s["title"], text=s["text"], notes=s["notes"],
                                  figures=[dict(file=f, caption=c) for f, c in s["figures"]])
                             for s in self.sections])
        js = out / "report.json"
        js.write_text(json.dumps(doc, indent=1, default=_json_default) + "\n")
        md = out / "report.md"
        md.write_text(self._markdown(meta, runs))
        return js, md

    def _markdown(self, meta, runs):
        s = self.summary()
        lines = [f"# {self.title}", "",
                 f"`{meta['command']}` — {'quick subset' if meta['quick'] else 'full study'}, "
                 f"{len(runs)} runs, {meta['wall_seconds']:.0f} s wall. Build: `{meta['build']}` "
                 f"(sources {meta['sources'][:12]}).", "",
                 f"**{s['checks']} checks: {s['pass']} pass, {s['fail']} fail, {s['not-reproduced']} paper "
                 "claims not reproduced.**", "",
                 "Verdicts: *pass* — within the stated tolerance of the reference; *fail* — not; "
                 "*not reproduced* — a claim of the paper that our reading of it (the spec) already finds "
                 "not to hold, with the reason. References: *spec* — our numerically checked reading of "
                 "the paper (docs/papers); *paper* — the paper's own figure or statement.", ""]
        for sec in self.sections:
            lines += [f"## {sec['title']}", ""]
            if sec["title"] == "Runs":
                lines += ["| case | system | parameter sets / overrides | step [s] | stop [s] | wall [s] | outcome |",
                          "|---|---|---|---|---|---|---|"]
                for r in runs:
                    sets = ", ".join(list(r["ssv"]) + [f"{k}={v:g}" for k, v in r["parameters"].items()]) or "—"
                    outcome = f"stopped: {r['error']}" if r["error"] else f"ran to {r['t_end']:g} s"
                    lines.append(_row([r["key"], r["system"], sets, _fmt(r["step"]), _fmt(r["stop"]),
                                       f"{r['seconds']:.1f}", outcome]))
                lines.append("")
            if sec["text"]:
                lines += [sec["text"], ""]
            checks = [c for c in self.checks if c.section == sec["title"]]
            if checks:
                lines += ["| scenario | quantity | measured | reference | source | tolerance | verdict |",
                          "|---|---|---|---|---|---|---|"]
                for c in checks:
                    verdict = {"pass": "pass", "fail": "**FAIL**",
                               "not-reproduced": f"not reproduced: {c.reason}"}[c.verdict]
                    lines.append(_row([c.scenario, c.quantity, _fmt(c.measured), _fmt(c.reference), c.source,
                                       c.tolerance, verdict]))
                lines.append("")
            ms = [m for m in self.measurements if m["section"] == sec["title"]]
            if ms:
                lines += ["| scenario | measured (no reference) | value | note |", "|---|---|---|---|"]
                lines += [_row([m["scenario"], m["quantity"], _fmt(m["measured"]), m["note"]]) for m in ms]
                lines.append("")
            ss = [x for x in self.sensitivities if x["section"] == sec["title"]]
            if ss:
                lines += ["| scenario | quantity (sensitivity) | this run | ensemble | n | mean | std | min | max | "
                          "within the tolerance |", "|---|---|---|---|---|---|---|---|---|---|"]
                for x in ss:
                    for e in x["ensembles"]:
                        ref = f"{_fmt(x['reference'])} " if x["reference"] is not None else ""
                        within = f"{e['within']} ({ref}{x['tolerance']})" if e["within"] else "—"
                        lines.append(_row([x["scenario"], x["quantity"], _fmt(x["measured"]), e["name"], e["n"],
                                           _fmt(e["mean"]), _fmt(e["std"]), _fmt(e["min"]), _fmt(e["max"]), within]))
                lines.append("")
                told = dict.fromkeys((x["perturbations"], x["where"]) for x in ss)
                lines += [f"*Sensitivity measured:* {p} — {w}\n" for p, w in told]
            lines += [n + "\n" for n in sec["notes"]]
            for f, cap in sec["figures"]:
                lines += [f"![{cap}]({f})", "", f"*{cap}*", ""]
        return "\n".join(lines) + "\n"


def measured_ensembles(values, variants, seeds=None, seed_variants=()):
    """A paper's stored measurements (studies/PAPER/sensitivity.py) as :meth:`Report.stored_sensitivity`'s
    table.

    Parameters
    ----------
    values : dict
        (scenario, quantity, tolerance) -> {"reference": the check's reference, "values": one value per
        name of ``variants`` (None: not run)}.
    variants : sequence of str
        The runs: this release's first, then one perturbation each.
    seeds : dict, optional
        (scenario, quantity, tolerance) -> one value per name of ``seed_variants`` (None: not run).
    seed_variants : sequence of str, optional
        The seeds run: the release's own first.

    Returns
    -------
    dict
        (scenario, quantity, tolerance) -> {"one ulp / libm / BLAS / SIMD": {variant: value}} and,
        where seeds were run, "seeds": {seed: value}.
    """
    out = {}
    for key, rec in values.items():
        out[key] = {"one ulp / libm / BLAS / SIMD": {v: x for v, x in zip(variants, rec["values"]) if x is not None}}
    for key, row in (seeds or {}).items():
        out.setdefault(key, {})["seeds"] = {v: x for v, x in zip(seed_variants, row) if x is not None}
    return out


def _row(cells):
    """One markdown table row; a '|' inside a cell (|y|, |u|) is escaped."""
    return "| " + " | ".join(str(c).replace("|", "\\|").replace("\n", " ") for c in cells) + " |"


def _num(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return v


def _fmt(v):
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float, np.floating)):
        return f"{v:.4g}"
    return str(v)


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


# --- the command --------------------------------------------------------------------------------
def study(paper):
    """The study module of a paper.

    Parameters
    ----------
    paper : str
        Folder name under studies/.

    Returns
    -------
    module
        ``studies.PAPER.reproduce``.

    Raises
    ------
    SystemExit
        For an unknown paper.
    """
    if paper not in PAPERS:
        raise SystemExit(f"dobsim reproduce: no reproduce for {paper!r} (papers: {', '.join(PAPERS)})")
    return importlib.import_module(f"dobsim.studies.{paper}.reproduce")


def select(cases, only):
    """The cases whose key starts with one of the comma-separated prefixes in ``only``.

    Parameters
    ----------
    cases : list of Case
    only : str or None
        "S1,S4" style prefixes; None keeps every case.

    Returns
    -------
    list of Case

    Raises
    ------
    SystemExit
        When a prefix matches no case.
    """
    if not only:
        return list(cases)
    prefixes = [p.strip() for p in only.split(",") if p.strip()]
    for p in prefixes:
        if not any(c.key.startswith(p) for c in cases):
            raise SystemExit(f"dobsim reproduce: --only {p!r} matches no scenario "
                             f"(known: {', '.join(c.key for c in cases)})")
    return [c for c in cases if any(c.key.startswith(p) for p in prefixes)]


def _parser():
    ap = argparse.ArgumentParser(prog="dobsim reproduce", description=__doc__.split("\n")[0])
    ap.add_argument("paper", nargs="?", help=f"one of {', '.join(PAPERS)}")
    ap.add_argument("--list", action="store_true", help="name the papers and their scenarios")
    ap.add_argument("--out", help="output folder (default results/PAPER)")
    ap.add_argument("--quick", action="store_true", help="the paper's documented quick subset and tolerances")
    ap.add_argument("--only", metavar="SCENARIO,...", help="scenario key prefixes to run")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of a local Dask cluster (default: one per core, as dobsim sweep)")
    g.add_argument("--scheduler", metavar="ADDR", help="address of a running Dask scheduler (tcp://HOST:8786)")
    ap.add_argument("--build", default=str(ROOT / "build"),
                    help="build folder, rebuilt when the sources changed (default: the checkout's build/)")
    return ap


def main(argv=None):
    """``dobsim reproduce``: run a paper's study, write OUT/report.json and OUT/report.md.

    Parameters
    ----------
    argv : list of str, optional
        Arguments after ``reproduce``.

    Returns
    -------
    int
        0 when no check failed, 1 otherwise.

    Raises
    ------
    SystemExit
        For bad usage (unknown paper or scenario, bad option), with one line naming it.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    args = _parser().parse_args(argv)
    if args.list:
        for p in PAPERS:
            mod = study(p)
            full, quick = mod.cases(False), {c.key for c in mod.cases(True)}
            print(f"{p}: {mod.TITLE}")
            print("  " + ", ".join(c.key + ("*" if c.key in quick else "") for c in full))
        print("(* in the --quick subset)")
        return 0
    if not args.paper:
        raise SystemExit("usage: dobsim reproduce PAPER [options] | dobsim reproduce --list")
    if args.workers is not None and args.workers < 1:
        raise SystemExit("dobsim reproduce: --workers must be >= 1")
    mod = study(args.paper)
    cases = select(mod.cases(args.quick), args.only)
    # absolute paths: fmpy changes the working directory while it loads an FMU's library, and the
    # campaigns load FMUs in several threads of this process
    out = Path(args.out or Path("results") / args.paper).resolve()
    out.mkdir(parents=True, exist_ok=True)
    build = ensure_build(Path(args.build).resolve())
    sources = source_hash()   # of the code that runs (taken before, in case the checkout changes meanwhile)
    paths = []
    for c in cases:
        p = build / "ssp" / args.paper / f"{c.system}.ssp"
        if not p.is_file():
            raise SystemExit(f"dobsim reproduce: {p} not found after the build")
        paths.append((c, p))
    t0 = time.perf_counter()
    print(f"{mod.TITLE}: {len(cases)} runs{' (quick)' if args.quick else ''} from {build / 'ssp' / args.paper}")
    results = run_cases(paths, workers=args.workers, scheduler=args.scheduler, store=out / "campaigns")
    rep = Report(args.paper, mod.TITLE)
    try:
        mod.evaluate(results, rep, args.quick, out)
    except Exception as err:   # a broken evaluation is a failed reproduction, reported like one
        rep.section("Evaluation error")
        rep._add("—", "evaluation", f"{type(err).__name__}: {err}", None, "spec", "—", False, "")
        rep.note("```\n" + traceback.format_exc() + "```")
    runs = [dict(key=c.key, system=c.system, ssv=list(c.ssv), parameters=dict(c.parameters),
                 step=results[c.key]["step"], stop=c.stop, seconds=results[c.key]["seconds"],
                 error=results[c.key]["error"], t_end=results[c.key]["t_end"], seeds=results[c.key]["seeds"])
            for c in cases]
    meta = dict(command=" ".join(["dobsim reproduce"] + [shlex.quote(a) for a in argv]), quick=args.quick,
                only=args.only, build=str(build), sources=sources, wall_seconds=time.perf_counter() - t0)
    js, md = rep.write(out, meta, runs)
    s = rep.summary()
    print(f"{s['checks']} checks: {s['pass']} pass, {s['fail']} fail, {s['not-reproduced']} not reproduced "
          f"-> {md}, {js}")
    return 1 if s["fail"] else 0
