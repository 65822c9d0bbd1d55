"""Every exception dobsim raises on purpose, in one module.

Each derives from :class:`DobsimError` and from the built-in type that says what kind of
failure it is (``ValueError``: bad input, named in the message; ``RuntimeError``: a run or an
FMU call that failed), so ``except ValueError`` keeps working where it did.
"""
from __future__ import annotations


class DobsimError(Exception):
    """Base of dobsim's exceptions."""


class XMLProblem(DobsimError, ValueError):
    """A document that cannot be parsed; the message names the document."""


class SSPError(DobsimError, ValueError):
    """A system or FMU that cannot be used; the message names the file, element and rule.

    ``problems`` holds every :class:`~dobsim.orchestrator.problems.Problem` found (at least one).
    """

    def __init__(self, message, problems=()):
        super().__init__(message)
        self.problems = list(problems)


class FMUError(DobsimError, RuntimeError):
    """An FMU call failed; the message names the component, the call, the status and the log."""


class Diverged(FMUError):
    """A published output that is not finite or exceeds the divergence limit.

    ``component``, ``variable``, ``value`` and ``t`` [s] say which, what and when.
    """

    def __init__(self, message, component, variable, value, t):
        super().__init__(message)
        self.component, self.variable, self.value, self.t = component, variable, value, t


class SimulationError(DobsimError, RuntimeError):
    """A run stopped by a failing FMU, a non-finite or diverging signal, or results that could
    not be written.

    ``result`` holds every row computed before the fault (None when the run kept no rows in
    memory); files written so far stay readable.
    """

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


class Interrupted(SimulationError):
    """A run stopped by a signal (SIGINT, SIGTERM); ``signum`` names it. Every row computed
    was handed to the observers and the files are finalised."""

    def __init__(self, message, result=None, signum=None):
        super().__init__(message, result)
        self.signum = signum


class OutputError(DobsimError, RuntimeError):
    """An observer could not write its results (e.g. a full disk); the message names the file."""


class DesignError(DobsimError, ValueError):
    """A campaign design that cannot be built; the message names the dimension and what was expected."""


class MetricError(DobsimError, ValueError):
    """A metric expression that does not parse or names a signal that is not recorded."""


class CampaignError(DobsimError, ValueError):
    """A campaign that cannot start; the message names the culprit."""


class SourceError(DobsimError, ValueError):
    """A system source names something its FMI 3.0 FMU does not have, or fails its schema."""


class DescriptionError(DobsimError, ValueError):
    """A system description the SSP writer cannot write (or read back): the message names the
    component, connector, connection or parameter and what SSP cannot say about it."""


class CompositionError(SSPError):
    """A :class:`dobsim.System` call that cannot be done (a connection, a value, a component):
    the message is the one the SSP reader would give for the written file; ``problems`` holds
    the :class:`~dobsim.orchestrator.problems.Problem` objects."""


class MissingExtra(DobsimError, ImportError):
    """A command needs an optional part of dobsim that is not installed; the message names the
    extra to install (``pip install 'dobsim[sweep]'``)."""


class ComponentSourceError(DobsimError, ValueError):
    """A component file ``dobsim build`` cannot build (no such file, a syntax error, no Component
    class, a name not in it, an import an FMU cannot carry): the message names the file (and
    line) and what was expected."""
