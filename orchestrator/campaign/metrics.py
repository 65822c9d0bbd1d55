"""Scalar KPIs of one run, parsed from a small vocabulary (no ``eval``) and evaluated in the worker.

Syntax: ``[NAME=]FUNC(SIGNAL[, ARG ...])``, SIGNAL a recorded ``component.variable`` and ARG a
time window ``t>=4``, ``t<8`` (several are and-ed) or, for ``settle``, numbers. Over the samples
x_k of SIGNAL at times t_k inside the window:

===========================  ==========================================================
``maxabs(s)``                max_k |x_k|
``max(s)`` / ``min(s)``      max_k x_k / min_k x_k
``mean(s)``                  (1/K) sum_k x_k  (sample mean; fixed step, so a time mean)
``rms(s)``                   sqrt((1/K) sum_k x_k^2)
``final(s)``                 x at the last sample of the window
``tv(s)``                    total variation sum_k |x_{k+1} - x_k|
``settle(s, band[, t0])``    settling time [s]: T - t0 for the earliest T >= t0 after which
                             |x_k - x_final| <= band (band in the signal's unit) for all t_k >= T
===========================  ==========================================================

The column of a metric in the case table is NAME, or the expression without spaces. An empty
window gives NaN.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
from dobsim.errors import MetricError  # noqa: F401 (raised here)

_FUNCS = {
    "maxabs": lambda x: np.max(np.abs(x)),
    "max": np.max,
    "min": np.min,
    "mean": np.mean,
    "rms": lambda x: np.sqrt(np.mean(np.square(x))),
    "final": lambda x: x[-1],
    "tv": lambda x: np.sum(np.abs(np.diff(x))),
}
FUNCTIONS = tuple(_FUNCS) + ("settle",)
_EXPR = re.compile(r"^\s*(?:(?P<name>[A-Za-z_][\w.]*)\s*=)?\s*(?P<func>[A-Za-z_]\w*)\s*\((?P<args>.*)\)\s*$")
_SIGNAL = re.compile(r"^[A-Za-z_][\w.\[\]]*\.[\w.\[\]]+$")
_WINDOW = re.compile(r"^t\s*(<=|>=|<|>)\s*(\S+)$")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_OPS = {">=": np.greater_equal, ">": np.greater, "<=": np.less_equal, "<": np.less}


@dataclass(frozen=True)
class Metric:
    """One parsed KPI: ``name`` (its column), ``func``, ``signal``, ``window`` ((op, t) pairs),
    ``numbers`` (the positional numbers of ``settle``)."""

    name: str
    func: str
    signal: str
    window: tuple = ()
    numbers: tuple = ()

    def evaluate(self, time, values):
        """The KPI of samples ``values`` (K,) at ``time`` (K,) [s], as a float (NaN: empty window).

        Parameters
        ----------
        time : array_like of float, shape (K,)
            Sample times [s].
        values : array_like of float, shape (K,)
            Samples of the signal.

        Returns
        -------
        float
            The KPI (``settle``: in s); NaN when the window holds no sample.
        """
        time, values = np.asarray(time, float), np.asarray(values, float)
        mask = np.ones(len(time), bool)
        for op, t in self.window:
            mask &= _OPS[op](time, t)
        if self.func == "settle":
            band = self.numbers[0]
            t0 = self.numbers[1] if len(self.numbers) > 1 else (time[0] if len(time) else 0.0)
            mask &= time >= t0
            x, tk = values[mask], time[mask]
            if not len(x):
                return float("nan")
            outside = np.nonzero(np.abs(x - x[-1]) > band)[0]  # never the last sample itself
            return float((tk[outside[-1] + 1] if len(outside) else tk[0]) - t0)
        x = values[mask]
        return float(_FUNCS[self.func](x)) if len(x) else float("nan")


def parse(text):
    """Parse one metric expression; raises MetricError naming what is wrong.

    Parameters
    ----------
    text : str
        ``[NAME=]FUNC(SIGNAL[, ARG ...])``.

    Returns
    -------
    Metric
        The parsed metric.

    Raises
    ------
    MetricError
        Unknown syntax or function, a signal that is not ``component.variable``, a bad argument,
        or ``settle`` without ``band >= 0``.
    """
    m = _EXPR.match(text)
    if not m:
        raise MetricError(f"metric {text!r}: expected FUNC(component.variable[, t>=T ...]), "
                          f"FUNC one of {', '.join(FUNCTIONS)}")
    func = m["func"]
    if func not in FUNCTIONS:
        raise MetricError(f"metric {text!r}: unknown function {func!r}; known: {', '.join(FUNCTIONS)}")
    args = [a.strip() for a in m["args"].split(",")]
    signal = args[0]
    if not _SIGNAL.match(signal):
        raise MetricError(f"metric {text!r}: {signal!r} is not a component.variable signal")
    window, numbers = [], []
    for a in args[1:]:
        w = _WINDOW.match(a)
        if w and _NUMBER.match(w[2]):
            window.append((w[1], float(w[2])))
        elif _NUMBER.match(a) and func == "settle":
            numbers.append(float(a))
        else:
            raise MetricError(f"metric {text!r}: argument {a!r} is not a window like t>=4"
                              + (" or a number" if func == "settle" else ""))
    if func == "settle" and not (1 <= len(numbers) <= 2 and numbers[0] >= 0):
        raise MetricError(f"metric {text!r}: settle needs (signal, band >= 0[, t0])")
    name = m["name"] or re.sub(r"\s+", "", text)
    return Metric(name, func, signal, tuple(window), tuple(numbers))


def check_signals(metrics, recorded):
    """Raise MetricError for the first metric whose signal is not among ``recorded``.

    Parameters
    ----------
    metrics : sequence of Metric
        The parsed metrics.
    recorded : collection of str
        Names of the recorded signals.

    Raises
    ------
    MetricError
        A metric's signal is not recorded.
    """
    for m in metrics:
        if m.signal not in recorded:
            raise MetricError(f"metric {m.name!r}: no signal {m.signal!r} in the system; "
                              f"recorded: {', '.join(recorded)}")


def evaluate(metrics, result):
    """{metric name: value} over a Result (``.time``, ``result[signal]``).

    Parameters
    ----------
    metrics : sequence of Metric
        The parsed metrics.
    result : orchestrator.Result
        The run.

    Returns
    -------
    dict
        ``{name: float}`` for every metric.
    """
    return {m.name: m.evaluate(result.time, result[m.signal]) for m in metrics}
