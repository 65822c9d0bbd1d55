"""dobsim: FMI 2.0 / 3.0 co-simulation components and an SSP-driven orchestrator.

The public API, imported on first use so that ``import dobsim`` stays cheap:

- :func:`simulate` runs an SSP system (or one FMU) and returns a :class:`Result`;
- :class:`RunOptions`, :class:`Result`, :func:`read_results` (results.csv, results.mcap or a
  campaign's runs/<id>.parquet), :func:`read_csv`;
- :class:`System` composes FMUs into an SSP system (connect, parameters, write, simulate);
- :func:`check` runs the compliance checks on FMUs and SSP archives;
- :func:`sweep` runs a parameter sweep / Monte-Carlo campaign (``pip install 'dobsim[sweep]'``);
- :mod:`dobsim.errors` holds every exception dobsim raises on purpose;
- :class:`Component`, :class:`Input`, :class:`Output`, :class:`Parameter`, :class:`StepFailed`:
  the base of a component of your own, which ``dobsim build FILE.py`` makes FMI 2.0 and FMI 3.0
  FMUs of (docs/components.md).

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
    "System": ("dobsim.orchestrator.compose", "System"),
    "sweep": ("dobsim.orchestrator.campaign", "sweep"),
    "errors": ("dobsim.errors", None),
    # the component SDK (docs/components.md): dobsim build FILE.py makes FMUs of these
    "Component": ("dobsim.fmus._component", "Component"),
    "Input": ("dobsim.fmus._component", "Input"),
    "Output": ("dobsim.fmus._component", "Output"),
    "Parameter": ("dobsim.fmus._component", "Parameter"),
    "StepFailed": ("dobsim.fmus._component", "StepFailed"),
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
