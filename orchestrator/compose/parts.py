"""What the pieces of :class:`~dobsim.orchestrator.compose.System` share: a component (its FMU's
model, its ports and bound values), a connection end parsed, the one way a composition error is raised."""
from __future__ import annotations

from pathlib import Path

from dobsim.errors import CompositionError
from dobsim.orchestrator.problems import errors
from dobsim.orchestrator.system import _elements
from dobsim.orchestrator.system import Connector as _ReaderConnector

__all__ = ["System"]

PORTS = ("input", "output")
_SKIPPED_TYPES = ()  # every port type is declared (Clock connectors: orchestrator/clocks.py)
# FMI 3.0 types whose values SSP 1.0's ssc:Integer (an xs:int) cannot hold: written as SSP 2.0
_WIDE_INTEGERS = ("UInt32", "Int64", "UInt64")


def _raise(problems):
    bad = errors(problems)
    if bad:
        more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
        raise CompositionError(f"{bad[0]}{more}", bad)


def _ref(text, what="a connection end"):
    """'comp.var' / 'comp.var[i,j]' -> (comp, var, indices)."""
    comp, dot, var = str(text).partition(".")
    if not dot or not comp or not var:
        raise CompositionError(f"{text!r}: {what} is 'component.variable' (or 'component.array[i]')")
    base, bracket, rest = var.partition("[")
    if bracket and rest.endswith("]"):
        try:
            return comp, base, tuple(int(i) for i in rest[:-1].split(","))
        except ValueError:
            pass
    return comp, var, ()


class _Part:
    """A component: its FMU file, the FMU's model and its parameter values {variable: value}."""

    def __init__(self, name, path, fmu):
        self.name, self.path, self.fmu, self.parameters = name, Path(path), fmu, {}
        self.declared = {v.name: v for v in fmu.md.modelVariables}  # fmpy's: declaredType, dimensions

    def ports(self):
        """{connector name: [Variable, ...]}: every input and output, an array as one connector."""
        return {name: vs for name, vs in _elements(self.fmu).items()
                if vs[0].causality in PORTS and vs[0].type not in _SKIPPED_TYPES
                and (not vs[0].array or name == vs[0].array)}

    def connectors(self):
        """The reader's view of the ports and parameters (for the connection rules)."""
        out = {}
        for name, vs in _elements(self.fmu).items():
            v = vs[0]
            if v.array and name != v.array:
                continue  # one element: the rules select it through indices
            out[name] = _ReaderConnector(name, v.causality, v.fmi_type or v.type, None, 0,
                                         v.shape if v.array else ())
        return out
