"""Stock pythonfmu FMUs (pythonfmu's own ``Fmi2Slave``, none of dobsim's wrappers).

- ``FirstOrderPlant``: input ``u``, output ``y``, parameters ``K`` (1), ``T`` (0.5 s);
  T y' = K u - y, one explicit Euler step per doStep: y += h (K u - y) / T.
- ``PController``: input ``y``, output ``u``, parameters ``r`` (1), ``kp`` (2);
  u = kp (r - y), computed in doStep (so u(t_k+1) uses y(t_k)).

pythonfmu writes ModelStructure/Outputs without ``dependencies`` attributes, so by FMI 2.0
each output depends on every input and the two form an algebraic loop for a Gauss-Seidel
master that trusts the declaration. DefaultExperiment: stop 10 s, stepSize 1 ms.

    from stockfmu import build
    fmus = build(tmp_path)   # {"FirstOrderPlant": Path, "PController": Path}

Outputs are initial="exact" (start 0), so ModelStructure needs no InitialUnknowns and both
pass fmpy.validation.validate_fmu with zero messages.
"""
from __future__ import annotations

import hashlib
import os
import zipfile
from pathlib import Path

import pythonfmu

__all__ = ["MODELS", "build"]

HERE = Path(__file__).resolve().parent
MODELS = ("FirstOrderPlant", "PController")


def build(out_dir: str | os.PathLike, models=MODELS, here=HERE, package=pythonfmu) -> dict[str, Path]:
    """Build stock FMUs with a pythonfmu package's ``FmuBuilder`` into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Folder for ``<Model>.fmu`` (created if missing).
    models, here, package : optional
        The model scripts ``here/<model>.py`` and the builder's package (default: this
        folder's FMI 2.0 models, pythonfmu; tests/stockfmu3 passes its own and pythonfmu3).

    Returns
    -------
    dict[str, Path]
        {model name: FMU}. An FMU whose zip comment carries the same content hash (script and
        package version) is reused, so a session builds each once.
    """
    from importlib import import_module
    FmuBuilder = import_module(f"{package.__name__}.builder").FmuBuilder

    out_dir = Path(out_dir)
    fmus = {}
    for name in models:
        script = here / f"{name}.py"
        stamp = hashlib.sha256(package.__version__.encode() + b"\0" + script.read_bytes()).hexdigest().encode()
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
