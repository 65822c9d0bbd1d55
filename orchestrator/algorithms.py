"""Fixed-step master algorithms (libcosim's ``algorithm``): what happens in one macro step.

Each algorithm steps the components of an :class:`~orchestrator.execution.Execution` through its
four operations — ``set_inputs(c)``, ``do_step(c, t, h)``, ``fetch(c)`` (read the outputs into
the component's pending buffer) and ``publish(c)`` (check them and make them the signals others
see) — and nothing else; recording is the observers' business.

Multi-rate (both algorithms): a component with rate N steps at macro steps k = 0, N, 2N, ... over
N h, reading its inputs as they are at t_k. Its outputs for t_k + N h are published only when
that step completes, at the end of macro step k + N - 1 (as libcosim's ``fixed_step_algorithm``
hands them on); until then the others see its previous outputs (sample and hold). With every
rate 1 this is the plain Jacobi / Gauss-Seidel scheme. A macro step that does not finish (a
component ends the run at t_k, a fault) leaves nothing of it published: Execution.step puts the
signals back, as the compiled kernel does (orchestrator/kernel.py states the whole contract).

* :class:`Jacobi`: every active component gets the signals of t_k, then all step; outputs are
  published after all have stepped. The order does not matter.
* :class:`GaussSeidel`: components step one after another in dependency order, each seeing what
  its predecessors just published. The order comes from the FMUs' ModelStructure and the wires:
  A before B when an input of B fed by A has direct feedthrough to an output of B; a loop of such
  edges is an algebraic loop, reported by name.

Both end a completed macro step with the FMI 3.0 clock events at t_{k+1} (periodic ticks and the
triggered clocks they raise, :mod:`orchestrator.clocks`): the components with an event publish
their outputs again, so the others see the values after the event from the next step on.
"""
from __future__ import annotations

from dobsim.orchestrator.problems import SSPError


def dependency_order(system):
    """Components ordered so that direct feedthrough always flows forward.

    Parameters
    ----------
    system : orchestrator.system.System
        The system; its wires and the FMUs' direct feedthrough give the edges.

    Returns
    -------
    (list of str or None, str)
        The order, or None and a message naming the algebraic loop.
    """
    names = list(system.components)
    deps, why = {n: set() for n in names}, {}
    for w in system.wires:
        if w.input.name in _feedthrough_inputs(system.components[w.end].fmu):
            if w.start == w.end:
                return None, (f"algebraic loop: {w} feeds a component's output back to itself "
                              "through direct feedthrough")
            deps[w.end].add(w.start)
            why.setdefault((w.start, w.end), str(w))
    order, done = [], set()
    while len(order) < len(names):
        ready = [n for n in names if n not in done and deps[n] <= done]
        if not ready:
            loop = [n for n in names if n not in done]
            edges = [why[(a, b)] for b in loop for a in sorted(deps[b]) if a in loop]
            return None, ("algebraic loop between components " + ", ".join(loop) + ": direct feedthrough along "
                          + "; ".join(edges) + ". Gauss-Seidel cannot order it; give --order or use Jacobi")
        order.append(ready[0])
        done.add(ready[0])
    return order, ""


def _clock_ticks(ex, k):
    """The FMI 3.0 clock events at t_k, after every component has stepped there
    (orchestrator/clocks.py: they re-publish the outputs of the components they touch). True."""
    clocks = getattr(ex, "clocks", None)
    if clocks:
        clocks.tick(ex, k)
    return True


def _feedthrough_inputs(fmu):
    return {i for ins in fmu.feedthrough.values() for i in ins}


class Algorithm:
    """A fixed-step master over components with integer rates (``rates[name] >= 1``)."""
    name = ""

    def __init__(self, system, rates):
        self.rates = dict(rates)
        self.order = list(system.components)

    def step(self, ex, k):
        """Macro step k: from t_k = start + k h to t_{k+1}. Returns False when a component ended
        the simulation (:meth:`Execution.step <orchestrator.execution.Execution.step>` then puts
        back what this step published, as on a fault).

        Parameters
        ----------
        ex : orchestrator.execution.Execution
            The execution whose components are stepped (its ``h`` is the macro step, in s).
        k : int
            Index of the macro step (0-based).

        Returns
        -------
        bool
            True when the step completed, False when a component ended the simulation.

        Raises
        ------
        NotImplementedError
            Always, on the base class; subclasses implement the scheme.
        """
        raise NotImplementedError


class Jacobi(Algorithm):
    name = "jacobi"

    def step(self, ex, k):
        """Macro step k, Jacobi: every active component steps from the signals of t_k.

        Parameters
        ----------
        ex : orchestrator.execution.Execution
            The execution whose components are stepped.
        k : int
            Index of the macro step (0-based).

        Returns
        -------
        bool
            True when the step completed, False when a component ended the simulation.
        """
        t, h = ex.time(k), ex.h
        active = [n for n in self.order if k % self.rates[n] == 0]
        for n in active:
            ex.set_inputs(n, k)
        for n in active:
            if not ex.do_step(n, t, h * self.rates[n]):
                return False
            ex.fetch(n)
        t_next = ex.time(k + 1)
        for n in self.order:
            if (k + 1) % self.rates[n] == 0:
                ex.publish(n, t_next)
        return _clock_ticks(ex, k + 1)


class GaussSeidel(Algorithm):
    name = "gauss-seidel"

    def __init__(self, system, rates, order=None):
        super().__init__(system, rates)
        names = list(system.components)
        if order:
            if sorted(order) != sorted(names):
                raise SSPError(f"the given order {list(order)} must name every component exactly once: {names}")
            self.order = list(order)
        else:
            self.order, why = dependency_order(system)
            if self.order is None:
                raise SSPError(why)

    def step(self, ex, k):
        """Macro step k, Gauss-Seidel: components step in order, each seeing its predecessors' outputs.

        Parameters
        ----------
        ex : orchestrator.execution.Execution
            The execution whose components are stepped.
        k : int
            Index of the macro step (0-based).

        Returns
        -------
        bool
            True when the step completed, False when a component ended the simulation.
        """
        t, h, t_next = ex.time(k), ex.h, ex.time(k + 1)
        for n in self.order:
            every = self.rates[n]
            if k % every == 0:
                ex.set_inputs(n, k)
                if not ex.do_step(n, t, h * every):
                    return False
                ex.fetch(n)
            if (k + 1) % every == 0:
                ex.publish(n, t_next)
        return _clock_ticks(ex, k + 1)


ALGORITHMS = {"jacobi": Jacobi, "gauss-seidel": GaussSeidel}
