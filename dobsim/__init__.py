"""dobsim: FMI 2.0 / 3.0 co-simulation components and an SSP-driven orchestrator.

The public API, imported on first use so that ``import dobsim`` stays cheap:

- :func:`simulate` runs an SSP system (or one FMU) and returns a :class:`Result`;
- :class:`RunOptions`, :class:`Result`, :func:`read_results` (results.csv, results.mcap or a
  campaign's runs/<id>.parquet), :func:`read_csv`;
- :func:`check` runs the compliance checks on FMUs and SSP archives;
- :func:`sweep` runs a parameter sweep / Monte-Carlo campaign (``pip install 'dobsim[sweep]'``);
- :mod:`dobsim.errors` holds every exception dobsim raises on purpose.

The rooms: ``dobsim.orchestrator`` (the general tool), ``dobsim.fmus`` (the FMU wrappers and
their build tooling), ``dobsim.controllers`` and ``dobsim.plants`` (the algorithms),
``dobsim.ssp`` (the paper systems as SSP sources) and ``dobsim.studies`` (the paper studies).
"""
__version__ = "0.2.0"

_LAZY = {
    "simulate": ("dobsim.orchestrator.execution", "simulate"),
    "RunOptions": ("dobsim.orchestrator.execution", "RunOptions"),
    "Simulation": ("dobsim.orchestrator.execution", "Simulation"),
    "Result": ("dobsim.orchestrator.results", "Result"),
    "read_csv": ("dobsim.orchestrator.results", "read_csv"),
    "read_results": ("dobsim.orchestrator.results", "read_results"),
    "Problem": ("dobsim.orchestrator.problems", "Problem"),
    "check": ("dobsim.orchestrator.check", "check_paths"),
    "sweep": ("dobsim.orchestrator.campaign", "sweep"),
    "errors": ("dobsim.errors", None),
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name):
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'dobsim' has no attribute {name!r}") from None
    import importlib
    mod = importlib.import_module(module)
    value = mod if attr is None else getattr(mod, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
