"""Report figures: profiles against references, log-log convergence, error against cost, and
the history of a relaxation."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["profile_figure", "convergence_figure", "cost_figure", "history_figure"]

_MARKERS = "osD^v<>p*h"


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def profile_figure(path: Path, title: str, curves, reference=None, field="T",
                   xlabel="x or r") -> Path:
    """``curves``: list of (label, x, values); ``reference``: (label, x, values) drawn as a line."""
    fig, ax = plt.subplots(figsize=(5.2, 3.6))
    if reference is not None:
        label, x, y = reference
        order = np.argsort(x)
        ax.plot(np.asarray(x)[order], np.asarray(y)[order], "k-", lw=1.5, label=label)
    for (label, x, y), marker in zip(curves, _MARKERS):
        ax.plot(x, y, marker, ms=3, ls="none", label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(field)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    return _save(fig, path)


def convergence_figure(path: Path, title: str, series, slopes=(1, 2, 3), norm="l2",
                       xlabel="resolution N") -> Path:
    """``series``: list of (label, resolutions, errors); dashed reference slopes N^-p."""
    fig, ax = plt.subplots(figsize=(5.2, 3.6))
    anchor = None
    for (label, n, e), marker in zip(series, _MARKERS):
        ax.loglog(n, e, marker + "-", ms=4, label=label)
        if anchor is None and len(n):
            anchor = (n[0], e[0])
    if anchor is not None:
        n_all = np.array(sorted({v for _, n, _ in series for v in n}), dtype=float)
        for p in slopes:
            ax.loglog(n_all, anchor[1] * (n_all / anchor[0]) ** (-p), "k:", lw=0.8)
            ax.annotate(f"p={p}", (n_all[-1], anchor[1] * (n_all[-1] / anchor[0]) ** (-p)),
                        fontsize=7)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"relative {norm.upper()} error")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    return _save(fig, path)


def cost_figure(path: Path, title: str, series, norm="l2") -> Path:
    """``series``: list of (label, wall_seconds, errors)."""
    fig, ax = plt.subplots(figsize=(5.2, 3.6))
    for (label, t, e), marker in zip(series, _MARKERS):
        ax.loglog(np.maximum(t, 1e-4), e, marker + "-", ms=4, label=label)
    ax.set_xlabel("wall time per run [s]")
    ax.set_ylabel(f"relative {norm.upper()} error")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    return _save(fig, path)


def history_figure(path: Path, title: str, series, tolerances=()) -> Path:
    """|value| against t on a log axis: ``series`` a list of (label, t, values),
    ``tolerances`` a list of (label, value) drawn as dotted horizontal lines in the colours
    of the series. The axis starts three decades below the smallest tolerance (a state set
    up at rest has K = 0, a residual crossing zero dips without bound)."""
    floor = 1e-3 * min((value for _, value in tolerances), default=1e-9)
    fig, ax = plt.subplots(figsize=(5.2, 3.6))
    for label, t, values in series:
        ax.semilogy(t, np.maximum(np.abs(values), floor), "-", lw=1.2, label=label)
    for (label, value), colour in zip(tolerances, ("C0", "C1", "C2", "C3")):
        ax.axhline(value, color=colour, ls=":", lw=0.8, label=label)
    ax.set_ylim(bottom=floor)
    ax.set_xlabel("t")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    return _save(fig, path)
