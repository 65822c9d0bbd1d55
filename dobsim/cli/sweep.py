"""``dobsim sweep SYSTEM.ssp``: the campaign's command line (arguments and the command itself).

Design: ``--grid``, ``--range``, ``--lhs``/``--sobol``, ``--seeds``, ``--ssv``, ``--zip`` or
``--design FILE.toml`` (forms in :mod:`dobsim.orchestrator.campaign.design`). Every ``dobsim run``
option applies to all cases. Exit 0 when every case is ok, 1 when some failed, 2 on bad input.
"""
from __future__ import annotations

from pathlib import Path

from dobsim.cli.args import parameter, rate
from dobsim.extras import require


def add_arguments(p):
    """The arguments of ``dobsim sweep`` on parser ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The ``sweep`` subparser; design, run-option and engine arguments are added to it.
    """
    p.add_argument("system", help=".ssp archive (or .ssd file, or one .fmu) every case runs")
    d = p.add_argument_group("design")
    d.add_argument("--design", metavar="FILE.toml", help="the design in a TOML file (same keys)")
    d.add_argument("--grid", action="append", default=[], metavar="COMP.VAR=V1,V2,...")
    d.add_argument("--range", action="append", default=[], metavar="COMP.VAR=LO:HI:N[:log]")
    d.add_argument("--lhs", type=int, metavar="N", help="N Latin-hypercube samples over the ranges")
    d.add_argument("--sobol", type=int, metavar="N", help="N Sobol' samples over the ranges")
    d.add_argument("--design-seed", type=int, default=0, help="seed of --lhs/--sobol (default 0)")
    d.add_argument("--seeds", action="append", default=[], metavar="[COMP.VAR=]A-B",
                   help="seed values for every *.seed parameter, or a named one")
    d.add_argument("--ssv", action="append", default=[], metavar="A.ssv,B.ssv",
                   help="parameter sets as a dimension (A.ssv+B.ssv: both in one case)")
    d.add_argument("--zip", action="store_true", help="zip the dimensions instead of their product")
    r = p.add_argument_group("run options (as dobsim run, for every case)")
    r.add_argument("--master", choices=["jacobi", "gauss-seidel"])
    r.add_argument("--step", type=float, help="communication step [s]")
    r.add_argument("--stop", type=float, help="stop time [s]")
    r.add_argument("--param", type=parameter, action="append", default=[], metavar="COMP.VAR=VALUE")
    r.add_argument("--rate", type=rate, action="append", default=[], metavar="COMP=N")
    r.add_argument("--order", help="Gauss-Seidel order, comma-separated component names")
    r.add_argument("--record-every", type=int, help="keep every N-th step")
    r.add_argument("--input", metavar="FILE.csv", help="drive unconnected inputs from a table (as dobsim run)")
    r.add_argument("--record", nargs="+", action="extend", default=[], metavar="PATTERN",
                   help="record these (globs on component.variable; default: every output)")
    r.add_argument("--divergence-limit", type=float)
    r.add_argument("--convention", choices=["dobsim", "fmpy", "libcosim"])
    r.add_argument("--kernel", choices=["python", "compiled"])
    e = p.add_argument_group("engine and results")
    e.add_argument("--out", help="campaign folder (default: campaigns/<system>)")
    e.add_argument("--metric", action="append", default=[], metavar="[NAME=]FUNC(SIGNAL, ...)",
                   help="per-case KPI: maxabs, rms, max, min, mean, final, tv, settle(s, band[, t0])")
    e.add_argument("--keep-trajectories", action="store_true", help="also OUT/runs/<case-id>.parquet")
    e.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    e.add_argument("--scheduler", metavar="tcp://HOST:8786", help="use a running Dask scheduler")
    e.add_argument("--ship", choices=["path", "bytes"],
                   help="workers read the archive's path (shared disk) or get its bytes "
                        "(default: path locally, bytes with --scheduler)")
    e.add_argument("--timeout", type=float, metavar="S", help="per-case wall-clock limit [s]")
    e.add_argument("--retry-failed", action="store_true", help="rerun stored cases that failed")
    e.add_argument("--best", metavar="METRIC[:max]", help="name the best case by this metric")
    e.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def options(args):
    """The simulate() keyword options of the parsed arguments (only those given).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed ``dobsim sweep`` arguments.

    Returns
    -------
    dict
        Keyword options for :func:`dobsim.simulate` (``master``, ``step`` in s, ``rates``, ...).
    """
    opts = {"master": args.master, "step": args.step, "stop": args.stop, "rates": dict(args.rate) or None,
            "order": args.order.split(",") if args.order else None, "record_every": args.record_every,
            "divergence_limit": args.divergence_limit, "convention": args.convention,
            "kernel": args.kernel, "parameters": dict(args.param) or None, "input": args.input,
            "record": tuple(args.record) or None}
    return {k: v for k, v in opts.items() if v is not None}


def main(args):
    """Run ``dobsim sweep`` from parsed arguments; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed ``dobsim sweep`` arguments.

    Returns
    -------
    int
        0 when every case is ok, 1 when some case failed.

    Raises
    ------
    DesignError
        Both ``--lhs`` and ``--sobol`` are given (other bad designs raise from the design builders).
    """
    require("sweep", "dobsim sweep")
    from dobsim.orchestrator.campaign import design, engine
    if args.lhs and args.sobol:
        raise design.DesignError("design: give --lhs or --sobol, not both")
    if args.design:
        cases = design.load(args.design)
    else:
        cases = design.build(args.grid, args.range, args.seeds, args.ssv,
                             "lhs" if args.lhs else "sobol" if args.sobol else None,
                             args.lhs or args.sobol, args.design_seed, args.zip)
    out = Path(args.out) if args.out else Path("campaigns") / Path(args.system).stem
    # which option gave each design parameter, for messages ("--grid: parameter ...")
    sources = {text.partition("=")[0].strip(): f"--{flag}" for flag in ("grid", "range", "seeds")
               for text in getattr(args, flag) if "=" in text}
    if args.design:
        sources = {}
    table = engine.run(args.system, cases, options(args), out, workers=args.workers, sources=sources,
                       scheduler=args.scheduler, metrics=args.metric,
                       keep_trajectories=args.keep_trajectories, progress=not args.quiet,
                       timeout=args.timeout, retry_failed=args.retry_failed, ship=args.ship)
    print(table.summary(best=args.best))
    runs = f", trajectories: {out / 'runs'}/" if args.keep_trajectories else ""
    print(f"cases: {out / 'cases.parquet'}{runs}")
    return 0 if table.failures().empty else 1
