"""Compose a system from FMUs in Python: :class:`System` (``dobsim.System``), no XML written by hand.

    from dobsim import System
    s = System("loop")
    s.add("gain", "Gain.fmu", parameters={"k": -2.0})
    s.add("lag", "Lag.fmu")
    s.connect("gain.y", "lag.u")
    s.connect("lag.y", "gain.u")
    s.experiment(step=1e-3, stop=5.0, master="gauss-seidel")
    s.write("loop.ssp")              # SSD + FMUs (+ .ssv files) packed; or "loop.ssd" beside the FMUs
    res = s.simulate()               # runs it (a temporary archive), returns the Result

    s = System.read("loop.ssp")      # an existing archive, to change and write again
    s.replace("lag", "Lag2.fmu"); s.remove("gain"); s.write("other.ssp")

:meth:`System.add` reads the FMU (FMI 2.0 or 3.0, :func:`~dobsim.orchestrator.fmumodel.read_fmu`,
so an array dimension given by a structural parameter takes its start value) and declares its ports: every
input and output, an FMI 3.0 array as one connector with its dimensions. :meth:`System.connect`
checks a connection with the reader's own rules (:func:`~dobsim.orchestrator.system.connection_wires`:
an output drives an input, types, units, shapes, one driver per input) and raises
:class:`~dobsim.errors.CompositionError` with the message ``dobsim run`` or ``dobsim check``
would give for the written file; parameter values are checked as the reader checks bindings.

What :meth:`System.write` writes (through :mod:`~dobsim.orchestrator.sspwriter`, the one SSD/SSV
writer, validated against the SSP schemas): SSP 1.0 when every declared connector and parameter
is a scalar (FMI 3.0 scalar types as ``ssc:Real`` / ``ssc:Integer``), else SSP 2.0 (FMI 3.0's own
types, ``ssc:Dimension`` per axis, ``startIndices``/``endIndices`` for one element). The SSD
declares every output (an Enumeration output only when connected: libcosim aborts on an
unconnected ``ssc:Enumeration`` connector), every connected input and every bound parameter;
an open input is left undeclared because FMPy's ``simulate_ssp`` feeds a declared open input 0
instead of its start value. Parameters are bound inline (one ``ssv:ParameterSet`` per
component); named sets (:meth:`System.ssv`) become ``resources/<name>.ssv``. The experiment is
the DefaultExperiment (startTime, stopTime) plus dobsim's ``org.dobsim.master`` annotation (step,
master) that other tools ignore.

Why dobsim's own writer and not ``pyssp-standard`` (PyPI 0.9.1, alpha, read for this module):
its model of the SSP files has no ``ssc:Dimension`` (no SSP 2.0 array connectors or
parameters, though it ships the 2.0 schemas); its FMU reader takes FMI 2.0 ScalarVariables
only (no FMI 3.0 variables, no structural-parameter dimensions) and types nothing for you
(connectors and connections are built by hand, unchecked against the FMUs); it works through
file-mode objects (``SSD(path, mode="w")``) rather than plain data, and brings ``xmlschema``
and ``pint``. :mod:`~dobsim.orchestrator.sspwriter` already writes and parses SSP 1.0 and 2.0,
schema-checked, and is the writer of the paper systems: a second writer would only add a way
for two files of one system to disagree.

The pieces, one job each (``System`` composes them): ``parts`` (a component, a connection end),
``components`` (add, remove, replace), ``connections`` (connect, checked with the reader's
rules), ``values`` (parameter values, named sets, experiment), ``writing`` (the sspwriter model,
write, simulate), ``reading`` (``System.read``, ``describe``).
"""
from __future__ import annotations

from dobsim.orchestrator.compose.components import ComponentEditing
from dobsim.orchestrator.compose.connections import ConnectionEditing
from dobsim.orchestrator.compose.reading import describe_system, read_system
from dobsim.orchestrator.compose.values import ParameterValues
from dobsim.orchestrator.compose.writing import SspWriting

__all__ = ["System"]


class System(ComponentEditing, ConnectionEditing, ParameterValues, SspWriting):
    """A system of FMU components, built in Python and written as an SSP archive.

    Parameters
    ----------
    name : str
        The system's name (the SSD's ``name``).
    description : str, optional
        The SSD's description.
    """

    def __init__(self, name: str, description: str | None = None):
        self.name, self.description = str(name), description
        self.components = {}          # name -> _Part, in the order added
        self.connections = []         # sspwriter.Connection
        self.parameter_sets = {}      # .ssv name -> {"comp.var": value}
        self.ssv_files = {}           # an archive's .ssv files, kept as they are: path in it -> bytes
        self._experiment = None       # sspwriter Experiment or None
        self._tmp = None              # an archive read: where its FMUs were extracted

    def __repr__(self):
        return (f"System({self.name!r}: {len(self.components)} components, {len(self.connections)} connections, "
                f"SSP {self.version})")

    @classmethod
    def read(cls, path) -> System:
        """Read an .ssp archive (or an .ssd file) into a System that can be changed and written.

        Parameters
        ----------
        path : str or pathlib.Path
            The archive (its FMUs are extracted into a folder that lives as long as the
            System) or an .ssd (its sources resolve against its folder); an .fmu gives a
            system of that one component, named after the file (as ``dobsim run X.fmu``).

        Returns
        -------
        System
            Its components, inline parameter values, connections (checked again), named
            parameter sets (an archive's ``.ssv`` files) and experiment.

        Raises
        ------
        CompositionError
            A component whose FMU is missing, or a connection or value the rules refuse.
        DescriptionError
            What the SSP model cannot hold (nested systems, signal dictionaries, other
            annotations ...), named with its line.
        """
        return read_system(cls, path)

    def describe(self) -> dict:
        """What the system holds, as plain data (``dobsim info SYSTEM --json``).

        Returns
        -------
        dict
            ``name``, ``ssp_version``, ``components`` (name, fmu file, FMI version, ports,
            parameters bound), ``connections`` (text and ends), ``parameter_sets`` and
            ``experiment``.
        """
        return describe_system(self)
