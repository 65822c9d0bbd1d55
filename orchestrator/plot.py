"""Plot recorded signals of a run (results.csv, results.mcap, runs/<id>.parquet), or a metric of a campaign's cases, to a PNG."""
from __future__ import annotations

import re
from pathlib import Path

from dobsim.orchestrator.results import read_results


def plot(result_csv, signals=(), out=None, title=None, same_axes=False):
    """One panel per component (or one for all, ``same_axes``), the chosen signals (default:
    all numeric ones) over time.

    Parameters
    ----------
    result_csv : str or pathlib.Path
        A run's results: results.csv, results.mcap or a campaign's runs/<case-id>.parquet
        (:func:`~dobsim.orchestrator.results.read_results`).
    signals : sequence of str, optional
        ``component.variable`` names to plot (default: every recorded numeric signal).
    out : str or pathlib.Path, optional
        The PNG (default: results.png next to result_csv).
    title : str, optional
        Figure title (default: the results folder's name).
    same_axes : bool, optional
        Every signal on one axis (e.g. a reference and a plant's position).

    Returns
    -------
    pathlib.Path
        The PNG written.

    Raises
    ------
    KeyError
        A signal is not recorded.
    ValueError
        The file is not a run's results (the message names the formats expected), or a signal
        is a String.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = read_results(result_csv)
    names = _plotted(result_csv, res, signals)
    groups = {}  # one axis per component; another tool's names may have no "component." part
    for n in names:
        groups.setdefault("" if same_axes else n.split(".", 1)[0] if "." in n else "", []).append(n)
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 2.4 * len(groups) + 0.6), sharex=True, squeeze=False)
    unit = dict(zip(res.names, res.units))
    for ax, (comp, sigs) in zip(axes[:, 0], groups.items()):
        for n in sigs:
            label = n if same_axes else n.split(".", 1)[-1]
            ax.plot(res.time, res[n], label=label + (f" [{unit[n]}]" if unit.get(n) else ""))
        ax.set_ylabel(comp)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=min(4, len(sigs)))
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title or Path(result_csv).parent.name)
    fig.tight_layout()
    out = Path(out) if out else Path(result_csv).with_suffix(".png")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _plotted(result_csv, res, signals):
    """The signals to plot (default: every numeric one); KeyError / ValueError for one not recorded or text."""
    names = list(signals) or res.numeric_names
    missing = [n for n in names if n not in res]
    if missing:
        raise KeyError(f"{result_csv}: no signal(s) {', '.join(missing)}; recorded: {', '.join(res.names)}")
    text = [n for n in names if n in res.strings]
    if text:
        raise ValueError(f"{result_csv}: {', '.join(text)} hold text (String), not numbers to plot")
    return names


def plot_cases(cases, x, y, out=None):
    """A metric ``y`` of a campaign's ok cases against one parameter (every case as a point, the
    mean per value as a line) or two (a heat map of the mean when the cases form a grid, else
    points coloured by ``y``). ``cases``: OUT/cases.parquet or OUT.

    Parameters
    ----------
    cases : str or pathlib.Path
        The campaign folder or its cases.parquet.
    x : sequence of str
        One or two parameter columns.
    y : str
        The metric column.
    out : str or pathlib.Path, optional
        The PNG (default: ``<y>.png`` in the campaign folder).

    Returns
    -------
    pathlib.Path
        The PNG written.

    Raises
    ------
    ValueError
        Not one or two ``x`` and one ``y``, or a column the table lacks.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dobsim.orchestrator.campaign import load_cases
    frame = load_cases(cases)
    x = list(x)
    if not 1 <= len(x) <= 2 or not y:
        raise ValueError(f"{cases}: plot one metric (--y) against one or two parameters (--x)")
    missing = [c for c in x + [y] if c not in frame.columns]
    if missing:
        raise ValueError(f"{cases}: no column(s) {', '.join(missing)}; columns: {', '.join(frame.columns)}")
    ok = frame[frame.status == "ok"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if len(x) == 1:
        _against_one(ax, ok, x[0], y)
    else:
        _against_two(fig, ax, ok, x, y)
    ax.set_xlabel(x[0])
    failed = len(frame) - len(ok)
    ax.set_title(f"{y}: {len(ok)} ok cases" + (f" ({failed} failed, not shown)" if failed else ""))
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    base = Path(cases)
    stem = re.sub(r"[^\w.-]+", "_", y).strip("_")
    out = Path(out) if out else (base if base.is_dir() else base.parent) / f"{stem}.png"
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _against_one(ax, ok, x, y):
    """Every case as a point, the mean per value of x as a line."""
    ax.plot(ok[x], ok[y], "o", alpha=0.4, label="cases")
    mean = ok.groupby(x)[y].mean()
    ax.plot(mean.index, mean.values, "-", label="mean")
    ax.set_ylabel(y)
    ax.legend()


def _against_two(fig, ax, ok, x, y):
    """A heat map of the mean when the cases form a grid (at least 2 x 2), else points coloured by y."""
    table = ok.pivot_table(index=x[1], columns=x[0], values=y, aggfunc="mean")
    if table.notna().all().all() and table.size >= 4:
        mesh = ax.pcolormesh(table.columns, table.index, table.values, shading="nearest")
    else:
        mesh = ax.scatter(ok[x[0]], ok[x[1]], c=ok[y])
    fig.colorbar(mesh, ax=ax, label=y)
    ax.set_ylabel(x[1])
