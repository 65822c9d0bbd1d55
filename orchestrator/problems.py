"""Problems found in FMUs and systems: collected, never raised one at a time.

Readers return a list of :class:`Problem`; :func:`raise_errors` turns the errors among them into
one :class:`SSPError` for the runner, while ``dobsim check`` reports them all.
"""
from __future__ import annotations

from dataclasses import dataclass
from dobsim.errors import SSPError  # noqa: F401 (raised here)


@dataclass(frozen=True)
class Problem:
    """One violated rule: where (file, element), which rule (a stable id), what is wrong.

    severity is "error" (FMI/SSP rules: the file is not valid), "warning" (valid, but
    dobsim's house rules ask for more, or a harmless oddity) or "note" (information).
    """
    file: str
    element: str
    rule: str
    message: str
    severity: str = "error"

    def __str__(self):
        where = f"{self.file}: {self.element}: " if self.element else f"{self.file}: "
        return f"{where}{self.message} [{self.rule}]"


def errors(problems):
    """The problems whose severity is ``"error"``.

    Parameters
    ----------
    problems : iterable of Problem
        The problems found.

    Returns
    -------
    list of Problem
        The errors, in order.
    """
    return [p for p in problems if p.severity == "error"]


def raise_errors(problems):
    """Raise SSPError naming the first error (and how many more) if any problem is an error.

    Parameters
    ----------
    problems : iterable of Problem
        The problems found.

    Raises
    ------
    SSPError
        Some problem is an error (all errors in its ``problems``).
    """
    bad = errors(problems)
    if bad:
        more = f" (and {len(bad) - 1} more problem(s); dobsim check lists them all)" if len(bad) > 1 else ""
        raise SSPError(str(bad[0]) + more, bad)
