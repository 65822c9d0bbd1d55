"""Stock pythonfmu3 FMUs (pythonfmu3's own ``Fmi3Slave``, none of dobsim's wrappers).

- ``Tally``: outputs ``count`` (Int32, +1 per doStep), ``odd`` (Boolean, count is odd),
  ``n_out`` (Int32), ``flag_out`` (Boolean), ``y`` (Float64): the inputs ``n_in``, ``flag_in``,
  ``x`` of the last doStep, and ``ns_code`` = ns[1] + 10 ns[2] + 100 ns[3], ``flags_code`` =
  flags[1] + 2 flags[2] of the array inputs ``ns`` (Int32[3]) and ``flags`` (Boolean[2]); parameters ``t_end``, ``t_early`` (1e9 s): a doStep at t >= t_end
  returns terminateSimulation (fmi3OK, the FMU ends the run), one at t >= t_early returns
  earlyReturn (fmi3OK). DefaultExperiment: stop 2 s, stepSize 0.1 s.

    from stockfmu3 import build
    fmus = build(tmp_path)   # {"Tally": Path}
"""
from __future__ import annotations

import os
from pathlib import Path

import pythonfmu3

import stockfmu

__all__ = ["MODELS", "build"]

HERE = Path(__file__).resolve().parent
MODELS = ("Tally",)


def build(out_dir: str | os.PathLike) -> dict[str, Path]:
    """Build the stock FMI 3.0 FMUs with pythonfmu3's ``FmuBuilder`` into ``out_dir``
    (:func:`stockfmu.build`, reusing an FMU built from the same script and pythonfmu3).

    Parameters
    ----------
    out_dir : path-like
        Folder for ``<Model>.fmu`` (created if missing).

    Returns
    -------
    dict[str, Path]
        {model name: FMU}.
    """
    return stockfmu.build(out_dir, MODELS, HERE, pythonfmu3)
