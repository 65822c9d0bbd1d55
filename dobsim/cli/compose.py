"""``dobsim compose`` and ``dobsim info``: a system from FMUs, and what an FMU or system declares."""
from __future__ import annotations

import argparse
import json
import sys



def assignment(text):
    """``COMP.VAR=VALUE`` -> (name, value text); the text is typed from the FMU's variable."""
    name, sep, value = text.partition("=")
    if not sep or "." not in name:
        raise argparse.ArgumentTypeError(f"expected component.variable=value, got {text!r}")
    return name, value


def typed(system, name, text):
    """The value of ``--param name=text`` for the variable's type (Real, Integer, Boolean
    true/false/1/0, String as given, Enumeration by item name or value); a ValueError names
    what was expected."""
    comp, _, var = name.partition(".")
    part = system.components.get(comp)
    v = None if part is None else next((x for x in part.fmu.variables if var in (x.name, x.array)), None)
    if v is None:
        return text  # System.parameters names what is missing, with the reader's message
    try:
        if v.type == "Real":
            return float(text)
        if v.type == "Integer":
            return int(text)
        if v.type == "Boolean":
            return {"true": True, "false": False, "1": True, "0": False}[text.strip().lower()]
        if v.type == "Enumeration":
            return int(text) if text.strip().lstrip("+-").isdigit() else text
    except (KeyError, ValueError):
        expected = {"Real": "a number", "Integer": "a whole number", "Boolean": "true, false, 1 or 0"}[v.type]
        raise ValueError(f"--param {name}={text}: expected {expected} for {v.type} variable {name}") from None
    return text


def component(text):
    """``NAME=PATH.fmu`` -> (name, path)."""
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"expected NAME=PATH.fmu, got {text!r}")
    return name, path


def connection(text):
    """``SRC:DST`` (``comp.output:comp.input``) -> (src, dst)."""
    src, sep, dst = text.partition(":")
    if not sep or not src or not dst:
        raise argparse.ArgumentTypeError(f"expected SOURCE:DESTINATION (comp.output:comp.input), got {text!r}")
    return src, dst


def add_compose_arguments(p):
    """The ``dobsim compose`` options.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument("out", metavar="OUT.ssp", help="the archive to write (.ssp; .ssd writes the SSD beside the FMUs)")
    p.add_argument("components", nargs="+", type=component, metavar="NAME=PATH.fmu", help="a component and its FMU")
    p.add_argument("--connect", type=connection, action="append", default=[], metavar="SRC:DST",
                   help="connect comp.output to comp.input (comp.array[i] for one element)")
    p.add_argument("--auto-connect", action="store_true",
                   help="connect every output to the inputs of other components with its name (listed)")
    p.add_argument("--param", type=assignment, action="append", default=[], metavar="COMP.VAR=VALUE",
                   help="a value bound in the SSD (any type: Boolean true/false/1/0, an Enumeration's item name)")
    p.add_argument("--step", type=float, help="communication step [s] (dobsim's annotation)")
    p.add_argument("--stop", type=float, help="stop time [s] (DefaultExperiment stopTime)")
    p.add_argument("--master", choices=["gauss-seidel", "jacobi"], help="master algorithm (dobsim's annotation)")
    p.add_argument("--ssp-version", choices=["1.0", "2.0"],
                   help="SSP version (default: 1.0 when every port is a scalar, else 2.0)")


def compose(args):
    """Run ``dobsim compose``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    int
        0.
    """
    from dobsim.orchestrator.compose import System
    from pathlib import Path
    out = Path(args.out)
    s = System(out.stem)
    for name, path in args.components:
        s.add(name, path)
    for src, dst in args.connect:
        s.connect(src, dst)
    if args.auto_connect:
        made = s.auto_connect()
        print(f"auto-connect: {len(made)} connection(s)" + "".join(f"\n  {c}" for c in made))
    s.parameters({name: typed(s, name, text) for name, text in args.param})
    if args.step is not None or args.stop is not None or args.master is not None:
        s.experiment(step=args.step, stop=args.stop, master=args.master)
    version = args.ssp_version or s.version
    s.write(out, version)
    open_inputs = [f"{n}.{k}" for n, p in s.components.items() for k, vs in p.ports().items()
                   if vs[0].causality == "input" and not any((c.end_element, c.end_connector) == (n, k)
                                                             for c in s.connections)]
    print(f"{out}: SSP {version}, {len(s.components)} component(s), {len(s.connections)} connection(s)"
          + (f"; open inputs (keep their start values): {', '.join(open_inputs)}" if open_inputs else ""))
    return 0


def add_info_arguments(p):
    """The ``dobsim info`` options.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument("path", metavar="FMU_OR_SSP", help="an .fmu, or a system (.ssp / .ssd)")
    p.add_argument("--json", action="store_true", help="every attribute as JSON (as written in the files)")


def info(args):
    """Run ``dobsim info``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    int
        0.
    """
    from dobsim.orchestrator.info import info as read, text
    data = read(args.path)
    sys.stdout.write((json.dumps(data, indent=2) if args.json else text(data)) + "\n")
    return 0


def add_layout_arguments(p):
    """The ``dobsim layout`` options.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument("system", metavar="SYSTEM", help="an .ssp / .ssd system or one .fmu")
    p.add_argument("-o", "--output", default="layout.foxglove.json",
                   help="the layout file (default: layout.foxglove.json)")


def layout(args):
    """Run ``dobsim layout``: one Foxglove plot panel per component (its recorded outputs).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    int
        0.
    """
    from dobsim.orchestrator.compose import System
    from dobsim.orchestrator.layout import write_layout
    out = write_layout(System.read(args.system), args.output)
    print(f"layout: {out} (Foxglove: Layouts > Import from file)")
    return 0
