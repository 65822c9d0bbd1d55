"""Plot recorded signals of a results.csv to a PNG."""
from __future__ import annotations

from pathlib import Path

from orchestrator.results import read_csv


def plot(result_csv, signals=(), out=None, title=None):
    """One panel per component, the chosen signals (default: all) over time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = read_csv(result_csv)
    names = list(signals) or res.names
    missing = [n for n in names if n not in res]
    if missing:
        raise KeyError(f"{result_csv}: no signal(s) {', '.join(missing)}; recorded: {', '.join(res.names)}")
    groups = {}
    for n in names:
        groups.setdefault(n.split(".", 1)[0], []).append(n)
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 2.4 * len(groups) + 0.6), sharex=True, squeeze=False)
    unit = dict(zip(res.names, res.units))
    for ax, (comp, sigs) in zip(axes[:, 0], groups.items()):
        for n in sigs:
            ax.plot(res.time, res[n], label=n.split(".", 1)[1] + (f" [{unit[n]}]" if unit.get(n) else ""))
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
