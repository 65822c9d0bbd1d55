"""The optional parts of dobsim and the one-line message when one is missing."""
from __future__ import annotations

import importlib.util

from dobsim.errors import MissingExtra

#: extra -> the top-level modules it brings (pyproject.toml's optional dependencies)
EXTRAS = {
    "sweep": ("dask", "distributed", "pandas", "pyarrow", "scipy"),
    "papers": ("scipy", "cvxpy", "clarabel", "dask", "distributed", "pandas", "pyarrow"),
    "bench": ("libcosimpy", "ecospy"),
}


def require(extra, what):
    """Raise :class:`~dobsim.errors.MissingExtra` naming ``extra`` when one of its modules is not
    installed (looked up without importing it).

    Parameters
    ----------
    extra : str
        A key of :data:`EXTRAS`.
    what : str
        What needs it, for the message (e.g. ``"dobsim sweep"``).
    """
    missing = [m for m in EXTRAS[extra] if importlib.util.find_spec(m) is None]
    if missing:
        raise MissingExtra(f"{what} needs dobsim's '{extra}' extra ({', '.join(missing)} not installed): "
                           f"pip install 'dobsim[{extra}]'")
