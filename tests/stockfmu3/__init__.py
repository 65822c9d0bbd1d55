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

import hashlib
import os
import zipfile
from pathlib import Path

import pythonfmu3

__all__ = ["MODELS", "build"]

HERE = Path(__file__).resolve().parent
MODELS = ("Tally",)


def build(out_dir: str | os.PathLike) -> dict[str, Path]:
    """Build the stock FMI 3.0 FMUs with pythonfmu3's ``FmuBuilder`` into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Folder for ``<Model>.fmu`` (created if missing).

    Returns
    -------
    dict[str, Path]
        {model name: FMU}. An FMU whose zip comment carries the same content hash (script and
        pythonfmu3 version) is reused, so a session builds each once.
    """
    from pythonfmu3.builder import FmuBuilder

    out_dir = Path(out_dir)
    fmus = {}
    for name in MODELS:
        script = HERE / f"{name}.py"
        stamp = hashlib.sha256(pythonfmu3.__version__.encode() + b"\0" + script.read_bytes()).hexdigest().encode()
        fmu = out_dir / f"{name}.fmu"
        if fmu.is_file():
            with zipfile.ZipFile(fmu) as z:
                if z.comment == stamp:
                    fmus[name] = fmu
                    continue
        built = Path(FmuBuilder.build_FMU(script, dest=out_dir))
        with zipfile.ZipFile(built, "a") as z:
            z.comment = stamp
        fmus[name] = built
    return fmus
