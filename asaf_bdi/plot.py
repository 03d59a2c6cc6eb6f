"""What every plot shares: matplotlib off-screen (Agg), one figure saved to a file and
closed, the labels of a single-axis plot, and the moments of a run as dotted lines."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path


@contextmanager
def figure(path: Path, ncols: int = 1, figsize=(8, 4.5), nrows: int = 1, **subplots):
    """``with figure(path) as (fig, ax): ...`` draws, then saves to ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(nrows, ncols, figsize=figsize, dpi=110, **subplots)
    try:
        yield fig, ax
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)


def label(ax, xlabel: str, ylabel: str, title: str, legend: int = 7, loc: str = "best") -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=legend, loc=loc)


def moments(ax, summary: dict, marks) -> None:
    """A dotted vertical line for each (key, label, colour) whose time the summary has."""
    for key, text, color in marks:
        if summary.get(key) is not None:
            ax.axvline(summary[key], ls=":", color=color, label=f"{text} ({summary[key]:.2f} s)")
