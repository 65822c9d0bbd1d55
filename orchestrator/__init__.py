"""dobsim's orchestrator, the general tool: SSP 1.0/2.0 systems of FMI 2.0 and FMI 3.0
co-simulation FMUs, fixed-step masters. It knows FMUs and SSPs, never a paper: nothing here
imports dobsim's studies, paper systems, wrappers, controllers or plants.

Module map: :mod:`~dobsim.orchestrator.system` (the System model: SSD + FMUs, wired),
:mod:`~dobsim.orchestrator.fmumodel` (what an FMU declares), :mod:`~dobsim.orchestrator.fmu` (the one
place that calls FMUs), :mod:`~dobsim.orchestrator.algorithms` (Jacobi, Gauss-Seidel, multi-rate),
:mod:`~dobsim.orchestrator.execution` (options, signals, the loop, :func:`simulate`),
:mod:`~dobsim.orchestrator.kernel` (the compiled loop), :mod:`~dobsim.orchestrator.observers` (CSV,
MCAP, progress, memory), :mod:`~dobsim.orchestrator.results`, :mod:`~dobsim.orchestrator.check`
(compliance rules), :mod:`~dobsim.orchestrator.pack` (SSD + FMUs into an .ssp),
:mod:`~dobsim.orchestrator.compose` (:class:`System`: compose FMUs into an SSP in Python),
:mod:`~dobsim.orchestrator.campaign` (sweeps on Dask).

The names below are imported on first use (``import dobsim.orchestrator`` stays cheap).
"""
_LAZY = {
    "simulate": "execution", "RunOptions": "execution", "Execution": "execution",
    "Simulation": "execution", "request_stop": "execution",
    "Result": "results", "read_csv": "results", "read_results": "results",
    "Problem": "problems",
    "System": "compose",
}
_ERRORS = ("SimulationError", "Interrupted", "SSPError", "FMUError", "OutputError", "CompositionError")

__all__ = [*_LAZY, *_ERRORS]


def __getattr__(name):
    import importlib
    if name in _ERRORS:
        value = getattr(importlib.import_module("dobsim.errors"), name)
    elif name in _LAZY:
        value = getattr(importlib.import_module(f"dobsim.orchestrator.{_LAZY[name]}"), name)
    else:
        raise AttributeError(f"module 'dobsim.orchestrator' has no attribute {name!r}")
    globals()[name] = value
    return value
