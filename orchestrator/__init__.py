"""dobsim's orchestrator: SSP systems of FMI 2.0 co-simulation FMUs, fixed-step masters."""
from orchestrator.master import Simulation, SimulationError, simulate
from orchestrator.results import Result, read_csv
from orchestrator.ssp import SSPError

__all__ = ["simulate", "Simulation", "SimulationError", "SSPError", "Result", "read_csv"]
