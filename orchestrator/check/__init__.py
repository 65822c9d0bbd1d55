"""``dobsim check``: FMI 2.0 / 3.0 FMU and SSP 1.0 / 2.0 compliance checks, one room.

Modules: :mod:`.checker` (the rules over an FMU's model and binary, the dynamic smoke run in a
subprocess, SSP archives, the command), :mod:`.fmi3` (the FMI 3.0 model-description rules),
:mod:`.rules` (every rule id with its explanation), :mod:`.report` (text, JSON, JUnit and GitHub
reports, exit status), :mod:`.cache` (results kept by content hash).
"""
from dobsim.orchestrator.check.checker import (check_fmu_static, check_fmus_dynamic, check_paths, check_ssp,
                                               collect, main)
from dobsim.orchestrator.problems import Problem

__all__ = ["check_paths", "check_fmu_static", "check_fmus_dynamic", "check_ssp", "collect", "main", "Problem"]
