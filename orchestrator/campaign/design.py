"""Campaign designs: lists of cases, each a ``{"component.variable": value}`` dict.

Builders return such lists and combine with :func:`product` (every combination) and
:func:`zipped` (case by case). Two keys are special: ``"ssv"`` (a tuple of .ssv files applied to
that case, after the SSD's bindings) and ``"*.seed"`` (resolved by the engine to every seed
parameter of the system, see :func:`resolve_seeds`). The command-line forms parsed here are

=====================  ================================================================
``--grid P=v1,v2,..``  one dimension of listed values
``--range P=lo:hi:n``  n values from lo to hi, linear; ``P=lo:hi:n:log`` geometric
``--lhs N``/``--sobol N``  N seeded space-filling samples over the ``--range`` bounds
``--seeds 1-100``      values (``a-b`` inclusive, ``a,b,c``) for every ``*.seed`` parameter,
                       or ``--seeds noise.seed=1-100`` for a named one
``--ssv A.ssv,B.ssv``  one dimension of parameter sets (``A.ssv+B.ssv``: both in one case)
``--zip``              zip the dimensions instead of taking their product
=====================  ================================================================
"""
from __future__ import annotations

import itertools
import tomllib
from pathlib import Path

import numpy as np
from dobsim.errors import DesignError  # noqa: F401 (raised here)

SEEDS = "*.seed"
SSV = "ssv"


class Design(list):
    """A list of cases that remembers how it was specified (``spec``, recorded in campaign.json)."""

    def __init__(self, cases, spec):
        super().__init__(cases)
        self.spec = spec


def _check_name(name):
    if name not in (SEEDS, SSV) and ("." not in name or name.startswith(".") or name.endswith(".")):
        raise DesignError(f"design: {name!r} is not a component.variable parameter name")
    return name


def grid(values):
    """Full factorial design.

    Parameters
    ----------
    values : dict
        ``{parameter: sequence of values}``; each sequence is one dimension.

    Returns
    -------
    list of dict
        ``prod(len(v))`` cases, the last parameter varying fastest.

    Raises
    ------
    DesignError
        A dimension has no values or a name is not ``component.variable``.
    """
    dims = []
    for name, vals in values.items():
        vals = list(vals)
        if not vals:
            raise DesignError(f"design: dimension {_check_name(name)!r} has no values")
        dims.append([{_check_name(name): v} for v in vals])
    return product(*dims)


def span(name, lo, hi, n, log=False):
    """``n`` values of one parameter from ``lo`` to ``hi`` (both included).

    ``log=True`` spaces them geometrically (``numpy.geomspace``; lo and hi of one sign, non-zero).

    Parameters
    ----------
    name : str
        The ``component.variable`` parameter.
    lo, hi : float
        First and last value.
    n : int
        Number of values (>= 1).
    log : bool, optional
        Geometric instead of linear spacing.

    Returns
    -------
    list of dict
        ``n`` cases ``{name: value}`` (values as float).

    Raises
    ------
    DesignError
        ``n`` is not an integer >= 1, or a log range has a zero bound or bounds of both signs.
    """
    _check_name(name)
    if int(n) != n or n < 1:
        raise DesignError(f"design: range of {name!r} needs n >= 1 values, got {n}")
    if log and (lo == 0 or hi == 0 or (lo < 0) != (hi < 0)):
        raise DesignError(f"design: log range of {name!r} needs lo and hi non-zero with one sign, "
                          f"got {lo}:{hi}")
    vals = np.geomspace(lo, hi, int(n)) if log else np.linspace(lo, hi, int(n))
    return [{name: float(v)} for v in vals]


def _qmc(engine, bounds, n, log):
    if int(n) != n or n < 1:
        raise DesignError(f"design: a sample needs n >= 1 cases, got {n}")
    if not bounds:
        raise DesignError("design: a sample needs at least one range (lo:hi) to sample over")
    names = [_check_name(k) for k in bounds]
    logs = np.array([log is True or (not isinstance(log, bool) and k in log) for k in names])
    lo = np.array([float(b[0]) for b in bounds.values()])
    hi = np.array([float(b[1]) for b in bounds.values()])
    if np.any(logs & ((lo <= 0) | (hi <= 0))):
        raise DesignError("design: a log-spaced sample needs lo, hi > 0")
    lo, hi = (np.where(logs, np.log(np.where(logs, b, 1.0)), b) for b in (lo, hi))
    pts = lo + engine.random(int(n)) * (hi - lo)
    pts = np.where(logs, np.exp(pts), pts)
    return [{k: float(v) for k, v in zip(names, row)} for row in pts]


def lhs(bounds, n, seed=0, log=False):
    """Latin hypercube sample (``scipy.stats.qmc.LatinHypercube``, seeded).

    Parameters
    ----------
    bounds : dict
        ``{parameter: (lo, hi)}``.
    n : int
        Number of cases.
    seed : int
        Seed of the sampler (recorded in campaign.json with the design).
    log : bool or collection of str
        Sample uniformly in log(value) instead of value (every parameter, or the named ones).

    Returns
    -------
    list of dict
        ``n`` cases ``{parameter: value}``.
    """
    from scipy.stats import qmc
    return _qmc(qmc.LatinHypercube(d=max(1, len(bounds)), seed=seed), bounds, n, log)


def sobol(bounds, n, seed=0, log=False):
    """Scrambled Sobol' sample (``scipy.stats.qmc.Sobol``, seeded); n a power of 2 keeps its balance.

    Parameters
    ----------
    bounds : dict
        ``{parameter: (lo, hi)}``.
    n : int
        Number of cases.
    seed : int
        Seed of the sampler (recorded in campaign.json with the design).
    log : bool or collection of str
        Sample uniformly in log(value) instead of value (every parameter, or the named ones).

    Returns
    -------
    list of dict
        ``n`` cases ``{parameter: value}``.
    """
    from scipy.stats import qmc
    return _qmc(qmc.Sobol(d=max(1, len(bounds)), scramble=True, seed=seed), bounds, n, log)


def seeds(values, name=SEEDS):
    """One case per seed value; ``name`` defaults to every seed parameter of the system.

    Parameters
    ----------
    values : iterable of int
        The seed values.
    name : str, optional
        The seed parameter, ``component.variable``; default ``"*.seed"`` (every seed parameter).

    Returns
    -------
    list of dict
        One case ``{name: seed}`` per value.

    Raises
    ------
    DesignError
        No values are given.
    """
    vals = [int(v) for v in values]
    if not vals:
        raise DesignError(f"design: no seed values for {name!r}")
    return [{_check_name(name): v} for v in vals]


def ssv_sets(*sets):
    """One case per parameter set; a set is a path or a tuple of paths applied together.

    Parameters
    ----------
    *sets : str, pathlib.Path or tuple of them
        The parameter sets (.ssv files).

    Returns
    -------
    list of dict
        One case ``{"ssv": (path, ...)}`` per set.

    Raises
    ------
    DesignError
        No set is given.
    """
    if not sets:
        raise DesignError("design: no .ssv sets given")
    return [{SSV: tuple(str(f) for f in ((s,) if isinstance(s, (str, Path)) else s))} for s in sets]


def product(*designs):
    """Every combination of the given designs (merged dicts), the last varying fastest.

    Parameters
    ----------
    *designs : list of dict
        The designs (dimensions).

    Returns
    -------
    list of dict
        ``prod(len(d))`` cases; empty when no design is given.
    """
    out = [{}]
    for d in designs:
        out = [{**a, **b} for a, b in itertools.product(out, d)]
    return out if designs else []


def zipped(*designs):
    """Case i of every design merged into case i; all designs must have the same length.

    Parameters
    ----------
    *designs : list of dict
        The designs, all of one length.

    Returns
    -------
    list of dict
        As many cases as each design has.

    Raises
    ------
    DesignError
        The designs differ in length.
    """
    lengths = [len(d) for d in designs]
    if len(set(lengths)) > 1:
        raise DesignError(f"design: zipped dimensions differ in length ({', '.join(map(str, lengths))})")
    return [dict(itertools.chain.from_iterable(c.items() for c in cases)) for cases in zip(*designs)]


def resolve_seeds(cases, seed_names):
    """Replace the ``"*.seed"`` key by every seed parameter of the system (each gets that value).

    Parameters
    ----------
    cases : list of dict
        The cases of a design.
    seed_names : list of str
        The system's seed parameters (``component.variable``).

    Returns
    -------
    list of dict
        The cases, with ``"*.seed"`` expanded (explicitly given seed parameters are kept);
        ``cases`` itself when none has the key.

    Raises
    ------
    DesignError
        A case has ``"*.seed"`` but the system has no seed parameter.
    """
    if not any(SEEDS in c for c in cases):
        return cases
    if not seed_names:
        raise DesignError("design: --seeds given but the system has no seed parameter (*.seed)")
    out = []
    for c in cases:
        c = dict(c)
        if SEEDS in c:
            v = c.pop(SEEDS)
            c.update({n: v for n in seed_names if n not in c})
        out.append(c)
    return out


# --- command-line and TOML forms ---------------------------------------------------------
def _number(text, where):
    t = text.strip()
    try:
        return int(t) if t.lstrip("+-").isdigit() else float(t)
    except ValueError:
        raise DesignError(f"design: {where}: {t!r} is not a number") from None


def _split(text, what):
    name, sep, value = text.partition("=")
    if not sep or not value.strip():
        raise DesignError(f"design: {what} {text!r}: expected component.variable={what.split()[-1]}")
    return _check_name(name.strip()), value


def parse_grid(text):
    """``P=v1,v2,...`` -> (P, [values]).

    Parameters
    ----------
    text : str
        The ``--grid`` argument.

    Returns
    -------
    (str, list of int or float)
        The parameter name and its values.
    """
    name, value = _split(text, "--grid values")
    return name, [_number(v, f"--grid {name}") for v in value.split(",")]


def parse_range(text):
    """``P=lo:hi:n[:log]`` or, for samples, ``P=lo:hi[:log]`` -> (P, lo, hi, n or None, log).

    Parameters
    ----------
    text : str
        The ``--range`` argument.

    Returns
    -------
    (str, float, float, int or None, bool)
        Parameter name, lo, hi, number of values (None when not given) and whether log-spaced.

    Raises
    ------
    DesignError
        Not of the form ``P=lo:hi[:n][:log]``, or ``n`` is not an integer >= 1.
    """
    name, value = _split(text, "--range lo:hi:n")
    parts = value.split(":")
    log = parts[-1].strip() == "log"
    parts = parts[:-1] if log else parts
    if len(parts) not in (2, 3):
        raise DesignError(f"design: --range {text!r}: expected {name}=lo:hi:n or {name}=lo:hi:n:log")
    lo, hi = (_number(p, f"--range {name}") for p in parts[:2])
    n = _number(parts[2], f"--range {name}") if len(parts) == 3 else None
    if n is not None and (not isinstance(n, int) or n < 1):
        raise DesignError(f"design: --range {text!r}: n must be an integer >= 1, got {parts[2]}")
    return name, float(lo), float(hi), n, log


def parse_seeds(text):
    """``1-100``, ``1,5,9`` or ``noise.seed=1-10`` -> (name, [ints]).

    Parameters
    ----------
    text : str
        The ``--seeds`` argument.

    Returns
    -------
    (str, list of int)
        The seed parameter (``"*.seed"`` when unnamed) and the seed values.

    Raises
    ------
    DesignError
        A range is not of integers ``a-b`` with ``a <= b``, or a value is not an integer.
    """
    name, sep, value = str(text).rpartition("=")
    name = _check_name(name.strip()) if sep else SEEDS
    vals = []
    for part in value.split(","):
        a, dash, b = part.strip().partition("-")
        if dash and a:
            lo, hi = _number(a, "--seeds"), _number(b, "--seeds")
            if not (isinstance(lo, int) and isinstance(hi, int)) or hi < lo:
                raise DesignError(f"design: --seeds {text!r}: expected integers a-b with a <= b")
            vals += range(lo, hi + 1)
        else:
            v = _number(part, "--seeds")
            if not isinstance(v, int):
                raise DesignError(f"design: --seeds {text!r}: {part!r} is not an integer")
            vals.append(v)
    return name, vals


def build(grids=(), ranges=(), seeds_=(), ssv=(), sample=None, n_samples=None, design_seed=0,
          zip_=False):
    """A design from the command-line forms (strings as in the module docstring).

    ``sample``: None, "lhs" or "sobol" (then the ranges are bounds and ``n_samples`` cases are
    drawn). Raises DesignError on any malformed or empty dimension.

    Parameters
    ----------
    grids : sequence of str
        ``--grid`` arguments.
    ranges : sequence of str
        ``--range`` arguments.
    seeds_ : sequence of str
        ``--seeds`` arguments.
    ssv : sequence of str
        ``--ssv`` arguments.
    sample : {None, "lhs", "sobol"}
        Space-filling sample over the ranges, or None for ``span`` dimensions.
    n_samples : int, optional
        Number of sampled cases.
    design_seed : int
        Seed of the sampler.
    zip_ : bool
        Zip the dimensions instead of their product.

    Returns
    -------
    Design
        The cases, with ``spec`` recording the arguments.

    Raises
    ------
    DesignError
        A range without ``n`` and no sample, or no dimension at all.
    """
    dims = [[{n: v} for v in vals] for n, vals in map(parse_grid, grids)]
    parsed = [parse_range(r) for r in ranges]
    if sample:
        bounds = {name: (lo, hi) for name, lo, hi, _, _ in parsed}
        logs = {name for name, _, _, _, log in parsed if log}
        dims.append({"lhs": lhs, "sobol": sobol}[sample](bounds, n_samples or 0, design_seed, log=logs))
    else:
        for name, lo, hi, n, log in parsed:
            if n is None:
                raise DesignError(f"design: --range {name}={lo}:{hi} has no n (lo:hi:n), "
                                  "and no --lhs/--sobol sample uses it")
            dims.append(span(name, lo, hi, n, log))
    for text in seeds_:
        name, vals = parse_seeds(text)
        dims.append(seeds(vals, name))
    if ssv:
        dims.append(ssv_sets(*[tuple(s.split("+")) for text in ssv for s in text.split(",")]))
    if not dims:
        raise DesignError("design: empty (give --grid, --range, --seeds, --ssv or --design FILE)")
    spec = {"grid": list(grids), "range": list(ranges), "seeds": list(seeds_), "ssv": list(ssv),
            "sample": sample, "n": n_samples, "design_seed": design_seed, "zip": zip_}
    return Design(zipped(*dims) if zip_ else product(*dims), spec)


def load(path):
    """A design from a TOML file with the command line's keys::

        grid = ["controller.kp=10,16,20"]
        range = ["plant.c=0.1:1:4:log"]
        seeds = ["1-10"]
        ssv = ["a.ssv,b.ssv"]
        sample = "lhs"        # or "sobol"; then n = 32, design_seed = 1
        zip = false

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML design file.

    Returns
    -------
    Design
        The cases, as :func:`build` makes them.

    Raises
    ------
    DesignError
        The file cannot be read, is not TOML, has unknown keys or an unknown ``sample``.
    """
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except OSError as err:
        raise DesignError(f"{path}: cannot read: {err}") from None
    except tomllib.TOMLDecodeError as err:
        raise DesignError(f"{path}: not valid TOML: {err}") from None
    known = {"grid", "range", "seeds", "ssv", "sample", "n", "design_seed", "zip"}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise DesignError(f"{path}: unknown key(s) {', '.join(unknown)}; expected {', '.join(sorted(known))}")
    lists = {k: [doc[k]] if isinstance(doc.get(k), str) else list(doc.get(k, [])) for k in
             ("grid", "range", "seeds", "ssv")}
    if doc.get("sample") not in (None, "lhs", "sobol"):
        raise DesignError(f"{path}: sample must be 'lhs' or 'sobol', got {doc['sample']!r}")
    return build(lists["grid"], lists["range"], [str(s) for s in lists["seeds"]], lists["ssv"],
                 doc.get("sample"), doc.get("n"), int(doc.get("design_seed", 0)), bool(doc.get("zip")))
