"""Connecting a System's ports, checked with the SSP reader's own connection rules
(:func:`~dobsim.orchestrator.system.connection_wires`)."""
from __future__ import annotations

from dobsim.orchestrator import sspwriter as W
from dobsim.orchestrator.compose.parts import _raise, _ref
from dobsim.orchestrator.system import SsdConnection, _elements, connection_wires


class ConnectionEditing:
    """A System's connections: connect, disconnect, auto-connect, and the check of them all."""

    def _rules(self):
        """What the reader's connection rules take: connectors, elements, units."""
        connectors = {n: p.connectors() for n, p in self.components.items()}
        elements = {n: _elements(p.fmu) for n, p in self.components.items()}
        units = {k: v for p in self.components.values() for k, v in p.fmu.units.items()}
        return connectors, elements, units

    def _wires(self, connections, P, fed=None):
        """Check connections in order with the reader's rules; returns the inputs they feed."""
        connectors, elements, units = self._rules()
        fed = {} if fed is None else fed
        for c in connections:
            con = SsdConnection(c.start_element, c.start_connector, c.end_element, c.end_connector,
                                1.0 if c.factor is None else float(c.factor),
                                0.0 if c.offset is None else float(c.offset),
                                c.factor is not None or c.offset is not None, 0, tuple(c.start_indices),
                                tuple(c.end_indices))
            connection_wires(self.name, connectors, elements, con, units, fed, P)
        return fed

    def _check_all(self):
        P = []
        self._wires(self.connections, P)
        for name, part in self.components.items():
            for var, value in part.parameters.items():
                P += self._binding(name, var, value)[0]
        _raise(P)

    def connect(self, start: str, end: str, factor: float | None = None, offset: float | None = None):
        """Connect an output to an input: ``end := start`` (times ``factor`` plus ``offset``).

        Parameters
        ----------
        start : str
            ``"component.output"``; ``"component.array[i]"`` names one element (1-based).
        end : str
            ``"component.input"`` (or one element, as for ``start``).
        factor, offset : float, optional
            A linear transformation (an ``ssc:LinearTransformation``).

        Returns
        -------
        sspwriter.Connection
            The connection added.

        Raises
        ------
        CompositionError
            What the reader would report for it in the written file (same message and rule):
            no such component or connector, not output -> input, types or units that do not
            match, different shapes, an input already driven.
        """
        (a, va, ia), (b, vb, ib) = self._end(start), self._end(end)
        con = W.Connection(a, va, b, vb, ia, ib, factor, offset)
        fed = self._wires(self.connections, [])
        P = []
        self._wires([con], P, fed)
        _raise(P)
        self.connections.append(con)
        return con

    def _end(self, text):
        """(component, connector, indices); an FMI 2.0 port named 'q[1]' is a name of its own."""
        comp, var, ix = _ref(text)
        whole = str(text).partition(".")[2]
        if ix and comp in self.components and whole in self.components[comp].connectors():
            return comp, whole, ()
        return comp, var, ix

    def disconnect(self, end: str):
        """Remove the connections that drive an input.

        Parameters
        ----------
        end : str
            ``"component.input"``.

        Returns
        -------
        list of sspwriter.Connection
            The connections removed.
        """
        comp, var, ix = self._end(end)
        gone = [c for c in self.connections if (c.end_element, c.end_connector) == (comp, var)
                and (not ix or tuple(c.end_indices) == ix)]
        self.connections = [c for c in self.connections if c not in gone]
        return gone

    def auto_connect(self):
        """Connect every output to the inputs of other components that have its name.

        An input already driven, or whose name is an output of two other components, is left
        alone; every connection made passes :meth:`connect`'s checks.

        Returns
        -------
        list of sspwriter.Connection
            The connections made, in component order.

        Raises
        ------
        CompositionError
            Two ports of one name that cannot be connected (the reader's message).
        """
        outputs = {}
        for name, part in self.components.items():
            for port, vs in part.ports().items():
                if vs[0].causality == "output":
                    outputs.setdefault(port, []).append(name)
        fed = {(c.end_element, c.end_connector) for c in self.connections}
        made = []
        for name, part in self.components.items():
            for port, vs in part.ports().items():
                sources = [s for s in outputs.get(port, ()) if s != name]
                if vs[0].causality == "input" and len(sources) == 1 and (name, port) not in fed:
                    made.append(self.connect(f"{sources[0]}.{port}", f"{name}.{port}"))
        return made
