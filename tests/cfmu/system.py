"""Write a plain SSP 1.0 or SSP 2.0 archive around any FMUs, as a third-party tool would.

    from cfmu.system import make_ssp
    make_ssp(tmp_path / "loop.ssp", {"gain": fmus["Gain"], "lag": fmus["Lag"]},
             [("gain.y", "lag.u"), ("lag.y", "gain.u")], {"gain.k": -1.0}, stop=5.0)
    make_ssp(tmp_path / "arrays.ssp", {"g": fmus3["Gain3"], "lag": fmus3["Lag3"], "old": fmus["Lag"]},
             [("g.y[2]", "lag.u"), ("lag.y", "old.u")], {"g.M": [[1, 0], [0, 1]]}, version="2.0")

A thin call of :class:`dobsim.System` (``orchestrator/compose/``), which types the connectors
from each FMU's modelDescription, checks connections and values with the SSP reader's rules
and writes the SSD with dobsim.orchestrator.sspwriter (schema-checked) before the archive.
"""
from __future__ import annotations

from pathlib import Path

from dobsim.orchestrator._xml import SSC, SSD, SSV  # noqa: F401 (the tests read the SSD with them)

__all__ = ["make_ssp"]


def make_ssp(path, components, connections=(), parameters=None, stop=None, step=None, master=None,
             version=None, checked=True) -> Path:
    """Write an SSP archive: ``SystemStructure.ssd`` plus the FMUs under ``resources/``.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` file to write (its stem names the system).
    components : dict[str, path-like]
        {component name: FMU file}; one FMU may serve several components.
    connections : iterable of (str, str) or (str, str, float, float)
        ("source.output", "sink.input") pairs (``"comp.var[i]"``: one element of an FMI 3.0
        array, SSP 2.0); a pair followed by a factor and an offset gets an
        ``ssc:LinearTransformation``.
    parameters : dict[str, value], optional
        {"component.parameter": value}, bound inline per component.
    stop : float, optional
        DefaultExperiment stopTime (startTime 0) [s].
    step, master : float, str, optional
        Communication step [s] and master algorithm for dobsim's ``org.dobsim.master``
        annotation. With neither, no annotation is written: a plain third-party SSP.
    version : {"1.0", "2.0"}, optional
        The SSP version written (default: 1.0 where every declared port is a scalar).
    checked : bool, optional
        False: write the connections without the reader's rules (a bad system, as a tool
        that does not check would write it, for the reader's tests).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        What :class:`dobsim.System` refuses (the SSP reader's messages), or what the SSP
        version cannot say.
    """
    from dobsim import System
    path = Path(path)
    s = System(path.stem)
    for name, fmu in components.items():
        s.add(name, fmu)
    for start, end, *transform in connections:
        if checked:
            s.connect(start, end, *transform)
        else:
            from dobsim.orchestrator.sspwriter import Connection
            (a, va, ia), (b, vb, ib) = s._end(start), s._end(end)
            s.connections.append(Connection(a, va, b, vb, ia, ib, *transform))
    s.parameters(parameters or {})
    if stop is not None or step is not None or master is not None:
        s.experiment(step=step, stop=stop, master=master)
    return s.write(path, version)
