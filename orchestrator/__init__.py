"""dobsim's orchestrator: SSP 1.0/2.0 systems of FMI 2.0 and FMI 3.0 co-simulation FMUs, fixed-step masters.

Module map: :mod:`~orchestrator.system` (the System model: SSD + FMUs, wired),
:mod:`~orchestrator.fmumodel` (what an FMU declares), :mod:`~orchestrator.fmu` (the one place
that calls FMUs), :mod:`~orchestrator.algorithms` (Jacobi, Gauss-Seidel, multi-rate),
:mod:`~orchestrator.execution` (options, signals, the loop, :func:`simulate`),
:mod:`~orchestrator.observers` (CSV, MCAP, progress, memory), :mod:`~orchestrator.results`,
:mod:`~orchestrator.check` (compliance rules), :mod:`~orchestrator.cli`.
"""
from dobsim.orchestrator.execution import Execution, Interrupted, RunOptions, Simulation, SimulationError, simulate
from dobsim.orchestrator.problems import Problem, SSPError
from dobsim.orchestrator.results import Result, read_csv

__all__ = ["simulate", "RunOptions", "Execution", "Simulation", "SimulationError", "Interrupted", "SSPError", "Problem",
           "Result", "read_csv"]
