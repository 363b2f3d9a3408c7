"""Plots of planned motions: every coordinate against time, intervals marked (seed 000 Fig. 6)."""

from __future__ import annotations

import numpy as np


def plot_plan(t, x, names, path, title="", interval=None) -> str:
    """Write a PNG of each state coordinate over time; vertical lines every ``interval``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, x = np.asarray(t), np.asarray(x)
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 1.6 * len(names) + 0.6), sharex=True)
    for ax, name, column in zip(np.atleast_1d(axes), names, x.T):
        ax.plot(t, column, lw=1.4)
        ax.set_ylabel(name, rotation=0, ha="right", va="center")
        ax.grid(alpha=0.3)
        if interval:
            for edge in np.arange(0.0, t[-1] + 1e-9, interval):
                ax.axvline(edge, color="0.75", lw=0.6, zorder=0)
    np.atleast_1d(axes)[-1].set_xlabel("t")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return str(path)
