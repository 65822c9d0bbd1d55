"""The ``dobsim`` command line: a thin shell over the Python API.

    dobsim build [--out DIR] [--fmi 2|3] [NAME ...]
                                              FMI 2.0 FMUs into DIR/fmus, SSP archives into DIR/ssp,
                                              FMI 3.0 into DIR/fmus3, DIR/ssp3 (--fmi: only one)
    dobsim build FILE.py ... [--name CLASS] [--fmi 2|3|both] [--out DIR] [--check]
                                              your own components: an FMU per class and standard
    dobsim new component NAME [--kind K]      a component template and its test (docs/components.md)
    dobsim run SYSTEM.ssp [options]           co-simulate, write CSV + MCAP, print a summary
    dobsim sweep SYSTEM.ssp [design] [options] parameter sweep / Monte-Carlo campaign on Dask
    dobsim plot RESULT [SIGNAL ...]           PNG of recorded signals (.csv, .mcap, runs/<id>.parquet;
                                              --same-axes: one axis; cases.parquet: --x, --y)
    dobsim check PATH ... [--format F]        FMU / SSP compliance checks (exit 0/1/2)
    dobsim compose OUT.ssp NAME=X.fmu ... [--connect SRC:DST] [--auto-connect] [--param C.V=X]
                                              write a system of your FMUs (SSP 1.0, 2.0 for arrays)
    dobsim info FMU_OR_SSP [--json]           variables, capabilities, experiment; a system's parts
    dobsim layout SYSTEM.ssp [-o FILE]        Foxglove layout: one plot panel per component
    dobsim reproduce PAPER [args] | --list    run a paper's study (studies/PAPER/reproduce.py)
    dobsim synth PAPER [args]                 controller synthesis (studies/PAPER/synth.py)
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from pathlib import Path

from dobsim.cli.args import parameter, rate
from dobsim.errors import MissingExtra
from dobsim.extras import require


def _cmd_build(args):
    fmi = ("2", "3") if args.fmi in (None, "both") else (args.fmi,)
    files = [n for n in args.names if n.endswith(".py")]
    if files:
        return _build_files(args, files, fmi)
    if args.name:
        print("error: --name CLASS selects a class of the FILE.py arguments; none given", file=sys.stderr)
        return 2
    require("papers", "dobsim build (the bundled paper components import scipy)")
    from dobsim.fmus.tooling import build
    fmus, ssps = build(args.out, args.names, fmi=fmi)
    print(f"{len(fmus)} FMUs, {len(ssps)} SSP archives in {args.out}")
    return _check_built(fmus) if args.check else 0


def _build_files(args, files, fmi):
    """dobsim build FILE.py ...: the user's own components (fmus/tooling/user.py)."""
    from dobsim.errors import ComponentSourceError
    from dobsim.fmus.tooling.user import build_files
    if len(files) != len(args.names):
        others = [n for n in args.names if not n.endswith(".py")]
        print(f"error: {others[0]}: give component files (.py) or bundled component names, not both",
              file=sys.stderr)
        return 2
    try:
        fmus = build_files(files, args.out, fmi=fmi, name=args.name)
    except ComponentSourceError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"{len(fmus)} FMUs in {args.out}")
    return _check_built(fmus) if args.check else 0


def _cmd_new(args):
    """dobsim new component NAME: a component template and its test (fmus/tooling/templates.py)."""
    from dobsim.errors import ComponentSourceError
    from dobsim.fmus.tooling.templates import new_component
    try:
        files = new_component(args.name, args.kind, args.out)
    except ComponentSourceError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {files[0]} and {files[1]}: dobsim build {files[0]} && pytest {files[1]}")
    return 0


def _check_built(fmus):
    """--check: dobsim check --strict (with the smoke run) of the FMUs just built."""
    from dobsim.orchestrator import check
    status = check.main([*map(str, fmus), "--strict"]) if fmus else 0
    if status == 0:
        print(f"dobsim check --strict: {len(fmus)} FMUs, no problems")
    return status


def _rows(res):
    return res.meta.get("rows", res.rows) if res is not None else 0


def _cmd_run(args):
    import signal

    from dobsim.orchestrator import Interrupted, SimulationError, simulate
    from dobsim.orchestrator.execution import stop_on_signals
    out = Path(args.out) if args.out else Path("results") / Path(args.system).stem
    stop_on_signals()  # finish the step, keep every row, finalise the files; also while an FMU hangs
    if args.quiet:  # -q: no progress bar, no warnings
        warnings.simplefilter("ignore")
    try:
        res = simulate(args.system, parameters=dict(args.param), ssv=args.ssv, out_dir=out,
                       progress=not args.quiet, keep=False, replace=True, master=args.master,
                       step=args.step, stop=args.stop, rates=dict(args.rate),
                       order=args.order.split(",") if args.order else None,
                       record_every=args.record_every, divergence_limit=args.divergence_limit,
                       convention=args.convention, kernel=args.kernel, event_mode=args.event_mode,
                       early_return=args.early_return, input=args.input, record=tuple(args.record),
                       interface=args.interface, solver=args.solver, rtol=args.rtol, atol=args.atol,
                       solver_step=args.solver_step, step_timeout=args.step_timeout,
                       couple=tuple(g.split(",") for g in args.couple))
    except Interrupted as err:
        name = signal.Signals(err.signum).name
        print(f"{name}: {err}; {_rows(err.result)} rows kept in {out}/results.csv and results.mcap",
              file=sys.stderr)
        return 128 + err.signum
    except SimulationError as err:
        print(f"error: {err}", file=sys.stderr)
        print(f"{_rows(err.result)} rows up to the fault kept in {out}/results.csv and results.mcap",
              file=sys.stderr)
        return 1
    m = res.meta
    for note in m.get("notes", ()):
        print(f"note: {note}", file=sys.stderr)
    if "ended_by" in m:
        print(f"component {m['ended_by'][0]} ended the simulation at t={m['ended_by'][1]:.9g}")
    print(f"{m['system']}: {m['master']}, step {m['step']:g} s, t = {m['start']:g} .. {m['last_time']:g} s, "
          f"{m['rows']} rows")
    if m["seeds"]:
        print("seeds: " + ", ".join(f"{k}={v}" for k, v in m["seeds"].items()))
    print(f"results: {out}/results.csv, {out}/results.mcap")
    if args.plot:
        from dobsim.orchestrator.plot import plot
        print(f"plot: {plot(out / 'results.csv', out=out / 'results.png', title=m['system'])}")
    if args.layout:
        from dobsim.orchestrator.compose import System
        from dobsim.orchestrator.layout import write_layout
        print(f"layout: {write_layout(System.read(args.system), out / 'layout.foxglove.json')}")
    return 0


def _cmd_plot(args):
    from dobsim.orchestrator.plot import plot, plot_cases
    if args.x or args.y:
        print(plot_cases(args.result, args.x, args.y, args.output))
        return
    print(plot(args.result, args.signals, args.output, same_axes=args.same_axes))


def _papers(kind):
    """The papers with a studies/<paper>/<kind>.py (found without importing them)."""
    import importlib.util
    spec = importlib.util.find_spec("dobsim.studies")
    folders = [Path(p) for p in (spec.submodule_search_locations or ())] if spec else []
    return sorted(d.name for f in folders for d in f.iterdir() if (d / f"{kind}.py").is_file())


def _plugin(kind, name, argv):
    module = {"synth": f"dobsim.studies.{name}.synth"}[kind]
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as err:
        if err.name and module.startswith(err.name):
            raise SystemExit(f"dobsim {kind}: no {kind} for {name!r} ({module} not found)")
        raise
    return mod.main(argv)


def main(argv=None):
    """The ``dobsim`` command: ``build``, ``run``, ``sweep``, ``plot``, ``check``, ``reproduce``, ``synth``.

    Parameters
    ----------
    argv : list of str, optional
        The command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 done, 2 bad input (one ``error:`` line on stderr); otherwise the
        subcommand's own status.

    Raises
    ------
    SystemExit
        ``dobsim synth`` without a paper name.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        return _dispatch(argv)
    except MissingExtra as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


def _cmd_check(argv):
    """dobsim check: its own argument parser (dobsim check --help)."""
    from dobsim.orchestrator import check
    return check.main(argv)


def _cmd_reproduce(argv):
    """dobsim reproduce PAPER | --list: the studies' harness (studies/_harness.py)."""
    require("papers", "dobsim reproduce")
    from dobsim.studies._harness import main as reproduce
    return reproduce(argv)


def _cmd_synth(argv):
    """dobsim synth PAPER [args]: a paper's controller synthesis (studies/PAPER/synth.py)."""
    papers = _papers("synth")
    usage = f"usage: dobsim synth PAPER [args]  (PAPER: {', '.join(papers)}; dobsim synth PAPER --help for its args)"
    if argv and argv[0] in ("-h", "--help"):
        print(usage)
        return 0
    if not argv or argv[0].startswith("-"):
        raise SystemExit(usage)
    require("papers", "dobsim synth")
    return _plugin("synth", argv[0], argv[1:]) or 0


# the commands that parse their own arguments: each gets the arguments after its name
_OWN_PARSER = {"check": _cmd_check, "reproduce": _cmd_reproduce, "synth": _cmd_synth}


def _dispatch(argv):
    """Run the command ``argv`` names: through :data:`_OWN_PARSER`, else parsed by :func:`_parser`."""
    if argv and argv[0] in _OWN_PARSER:
        return _OWN_PARSER[argv[0]](argv[1:])
    args = _parser(argv[0] if argv else None).parse_args(argv)
    try:
        return args.fn(args) or 0
    except (ValueError, KeyError, OSError) as err:  # SSPError is a ValueError
        # str() of a KeyError is its repr, in quotes
        print(f"error: {err.args[0] if isinstance(err, KeyError) and err.args else err}", file=sys.stderr)
        return 2


def _parser(command=None):
    """The argument parser of ``dobsim``: a subparser per command, its handler as ``fn``
    (none for those of :data:`_OWN_PARSER`: listed for --help only). Given the ``command`` a
    command line names, only that subparser is made (making them all took a short run's time);
    without one, or with a name that is not a command, all are (for --help and the error)."""
    first, _, usage = __doc__.partition("\n")
    p = argparse.ArgumentParser(prog="dobsim", description=first.replace("``", ""),
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=usage.strip("\n"))
    from dobsim import __version__
    p.add_argument("--version", action="version", version=f"dobsim {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True)
    commands = _commands()
    if command not in {c[0] for c in commands}:
        command = None
    for name, about, arguments, fn in commands:
        if command in (None, name):
            command_parser = sub.add_parser(name, help=about)
            if arguments is not None:
                arguments(command_parser)
                command_parser.set_defaults(fn=fn)
    return p


def _commands():
    """(name, help, the function adding its arguments, its handler) of every command, in
    ``dobsim --help``'s order."""
    from dobsim.cli import compose, sweep
    return (
        ("build", "build FMUs and pack SSP archives", _build_arguments, _cmd_build),
        ("new", "write a component template and its test", _new_arguments, _cmd_new),
        ("run", "co-simulate an SSP system", _run_arguments, _cmd_run),
        ("sweep", "parameter sweep / Monte-Carlo campaign of a system on Dask", sweep.add_arguments, sweep.main),
        ("plot", "plot a run's results (results.csv, results.mcap, runs/<id>.parquet), "
                 "or a metric of a campaign's cases.parquet", _plot_arguments, _cmd_plot),
        ("check", "FMU and SSP compliance checks: dobsim check PATH ... (--help for more)", None, None),
        ("compose", "write an SSP archive of your FMUs: components, connections, parameters",
         compose.add_compose_arguments, compose.compose),
        ("info", "what an FMU (variables, capabilities) or a system declares", compose.add_info_arguments,
         compose.info),
        ("layout", "a Foxglove layout for a system: one plot panel per component", compose.add_layout_arguments,
         compose.layout),
        ("reproduce", "run a paper's scenarios: dobsim reproduce PAPER", None, None),
        ("synth", "controller synthesis: dobsim synth PAPER", None, None),
    )


def _build_arguments(b):
    """The arguments of ``dobsim build``."""
    b.add_argument("--out", default="build", help="output folder (default: build)")
    b.add_argument("names", nargs="*", metavar="NAME|FILE.py",
                   help="FMU model names (default: all, and pack every system), or component files of "
                        "your own: every Component class in them becomes an FMU")
    b.add_argument("--fmi", choices=["2", "3", "both"],
                   help="build only FMI 2.0 (DIR/fmus, DIR/ssp) or only FMI 3.0 (DIR/fmus3, DIR/ssp3); default: both")
    b.add_argument("--name", metavar="CLASS", help="with FILE.py: build only this Component class")
    b.add_argument("--check", action="store_true",
                   help="run dobsim check --strict (with the smoke run) on every FMU built; exit 1 if one fails")


def _new_arguments(n):
    """The arguments of ``dobsim new``."""
    n.add_argument("what", choices=["component"])
    n.add_argument("name", help="class name, e.g. MyPi (writes my_pi.py and test_my_pi.py)")
    n.add_argument("--kind", choices=["controller", "plant", "source"], default="controller",
                   help="a discrete PI controller (default), a first-order plant, a seeded noise source")
    n.add_argument("--out", default=".", help="folder of the two files (default: the current one)")


def _run_arguments(r):
    """The arguments of ``dobsim run``."""
    r.add_argument("system", help=".ssp archive, .ssd file, or one .fmu run on its own")
    r.add_argument("--master", choices=["jacobi", "gauss-seidel"], help="default: the SSD's, else gauss-seidel")
    r.add_argument("--step", type=float,
                   help="communication step [s] (default: the SSD's annotation, else the FMUs' DefaultExperiment)")
    r.add_argument("--stop", type=float, help="stop time [s] (default: DefaultExperiment)")
    r.add_argument("--param", type=parameter, action="append", default=[], metavar="COMP.VAR=VALUE")
    r.add_argument("--ssv", action="append", default=[], help="extra parameter set (.ssv)")
    r.add_argument("--rate", type=rate, action="append", default=[], metavar="COMP=N",
                   help="component steps every N macro steps")
    r.add_argument("--order", help="Gauss-Seidel order, comma-separated component names")
    r.add_argument("--out", help="results folder (default: results/<system>)")
    r.add_argument("--record-every", type=int, default=1, help="keep every N-th step")
    r.add_argument("--input", metavar="FILE.csv",
                   help="drive unconnected inputs from a table: time, then component.variable columns "
                        "(linear for continuous Reals, previous value otherwise, as FMPy)")
    r.add_argument("--record", nargs="+", action="extend", default=[], metavar="PATTERN",
                   help="record these (globs on component.variable; locals and parameters too; "
                        "default: every output)")
    r.add_argument("--divergence-limit", type=float,
                   help="stop when a Real |output| exceeds it (default: the SSD's annotation, else no limit; "
                        "non-finite outputs always stop the run)")
    r.add_argument("--step-timeout", type=float, metavar="SECONDS",
                   help="a doStep taking longer is a fault: exit 1, the rows kept (default: the SSD's, else none)")
    r.add_argument("--convention", choices=["dobsim", "fmpy", "libcosim"], default="dobsim",
                   help="option group reproducing that tool's run (README: Use dobsim's FMUs elsewhere)")
    r.add_argument("--kernel", choices=["compiled", "python"], default="compiled",
                   help="stepping loop: compiled (default) or the Python reference (identical results)")
    r.add_argument("--no-event-mode", dest="event_mode", action="store_false", default=None,
                   help="FMI 3.0: do not use Event Mode with FMUs that have it")
    r.add_argument("--no-early-return", dest="early_return", action="store_false", default=None,
                   help="FMI 3.0: do not let FMUs return early from fmi3DoStep")
    r.add_argument("--interface", choices=["me", "cs"],
                   help="FMI interface of FMUs that offer both (default: cs; ME-only FMUs run as ME)")
    r.add_argument("--solver", choices=["cvode", "euler", "rk4"], help="Model Exchange integrator (default cvode)")
    r.add_argument("--rtol", type=float, help="CVODE relative tolerance (default 1e-5, as FMPy)")
    r.add_argument("--atol", type=float, help="CVODE absolute tolerance (default rtol x each state's nominal)")
    r.add_argument("--solver-step", type=float, help="Euler / RK4 step [s] (default: the communication step)")
    r.add_argument("--couple", action="append", default=[], metavar="A,B",
                   help="integrate these Model Exchange components together as one ODE system (repeatable)")
    r.add_argument("--plot", action="store_true", help="also write results.png")
    r.add_argument("--layout", action="store_true", help="also write layout.foxglove.json (a panel per component)")
    r.add_argument("--force", action="store_true",
                   help="accepted for older scripts: an earlier run's results in --out are always replaced "
                        "(a folder holding other files is refused)")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no warnings")


def _plot_arguments(pl):
    """The arguments of ``dobsim plot``."""
    pl.add_argument("result", help="results.csv, results.mcap, a campaign's runs/<id>.parquet or cases.parquet")
    pl.add_argument("signals", nargs="*", help="component.variable names (default: every numeric signal)")
    pl.add_argument("-o", "--output")
    pl.add_argument("--same-axes", action="store_true", help="every signal on one axis")
    pl.add_argument("--x", action="append", default=[], metavar="PARAM",
                    help="cases.parquet: the parameter(s) on the axes (two: a heat map)")
    pl.add_argument("--y", metavar="METRIC", help="cases.parquet: the metric plotted")


def entry():
    """Console entry point: run :func:`main` and leave with its exit status through ``os._exit``.

    Warnings print as one ``warning:`` line each; the exit skips the FMU libraries' destructors.
    """
    warnings.simplefilter("default")
    warnings.formatwarning = lambda message, category, *a, **k: f"warning: {message}\n"
    code = main()
    # Leave without running the exit-time destructors of the FMU libraries still loaded:
    # pythonfmu 0.7 libraries share one interpreter state (STB_GNU_UNIQUE) and, with two or
    # more loaded, free it twice at exit ("free(): corrupted unsorted chunks").
    fmu = sys.modules.get("dobsim.orchestrator.fmu")
    if fmu is not None:
        fmu.remove_unpacked()  # what atexit would do: the FMUs unpacked once for this process
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code or 0)


if __name__ == "__main__":  # pragma: no cover
    entry()
