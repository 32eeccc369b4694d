"""Report figures: profiles against references, log-log convergence, error against cost, and
the history of a relaxation. Each figure drawn here has its data written beside it,
``STEM.csv`` beside ``STEM.png``: one row per point, the series' label first (every point
given, those a log axis cannot draw included), by :func:`write_data`, which the other
sections' figures write their data with too."""

from __future__ import annotations

from pathlib import Path

import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["profile_figure", "convergence_figure", "cost_figure", "history_figure", "data_link",
           "write_data"]

_MARKERS = "osD^v<>p*h"


def _positive(x, values):
    """The points of a log-log series with a positive, finite error (a zero error, exact to
    round-off, has no place on a log axis) and how many were left out."""
    x, values = np.asarray(x, dtype=float), np.asarray(values, dtype=float)
    keep = np.isfinite(values) & (values > 0) & np.isfinite(x) & (x > 0)
    return x[keep], values[keep], int(np.count_nonzero(~keep))


def _legend(ax, left_out: int = 0) -> None:
    """The legend beside the axes (never over a curve); points left off a log axis said."""
    if left_out:
        ax.text(0.02, 0.02, f"{left_out} point(s) with zero or non-finite error not drawn",
                transform=ax.transAxes, fontsize=7, va="bottom")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  borderaxespad=0.0)
    else:
        ax.text(0.5, 0.5, "no positive error to draw", transform=ax.transAxes,
                ha="center", va="center", fontsize=9)


def write_data(path: Path, columns: tuple[str, ...], series) -> None:
    """``series`` (label, x, y, ...) as ``path`` with the suffix .csv: one row per point, the
    label first, then a value from each of the series' arrays (``columns`` names them all,
    "series" first; None is written as nan)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(".csv"), "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for label, *values in series:
            values = [np.asarray([np.nan if v is None else v for v in np.ravel(value)],
                                 dtype=float) for value in values]
            for point in zip(*values):
                writer.writerow([label, *(repr(float(v)) for v in point)])


def data_link(png) -> str:
    """The markdown link to the data beside figure ``png`` (``STEM.csv``), by bare file name
    as a section names its figures (the report puts them in ``fig/``)."""
    return f"[data]({Path(png).stem}.csv)"


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def profile_figure(path: Path, title: str, curves, reference=None, field="T",
                   xlabel="x or r") -> Path:
    """``curves``: list of (label, x, values), each its own marker and colour, hollow so
    that coincident methods stay visible; ``reference``: (label, x, values) drawn as a line."""
    write_data(path, ("series", xlabel, field),
               ([reference] if reference is not None else []) + list(curves))
    fig, ax = plt.subplots(figsize=(6.6, 3.6))
    if reference is not None:
        label, x, y = reference
        order = np.argsort(x)
        ax.plot(np.asarray(x)[order], np.asarray(y)[order], "k-", lw=1.5, label=label)
    for index, ((label, x, y), marker) in enumerate(zip(curves, _MARKERS)):
        ax.plot(x, y, marker, ms=3 + 1.5 * (len(curves) - 1 - index), ls="none",
                mfc="none", mew=0.8, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(field)
    ax.set_title(title, fontsize=9)
    _legend(ax)
    return _save(fig, path)


def convergence_figure(path: Path, title: str, series, slopes=(1, 2, 3), norm="l2",
                       xlabel="resolution N") -> Path:
    """``series``: list of (label, resolutions, errors); dashed reference slopes N^-p."""
    write_data(path, ("series", xlabel, f"relative {norm.upper()} error"), series)
    fig, ax = plt.subplots(figsize=(6.6, 3.6))
    anchor, left_out, drawn = None, 0, []
    for (label, n, e), marker in zip(series, _MARKERS):
        n, e, dropped = _positive(n, e)
        left_out += dropped
        if not len(n):
            continue
        ax.loglog(n, e, marker + "-", ms=4, label=label)
        drawn.append(n)
        if anchor is None:
            anchor = (n[0], e[0])
    if anchor is not None:
        n_all = np.array(sorted({v for n in drawn for v in n}), dtype=float)
        for p in slopes:
            ax.loglog(n_all, anchor[1] * (n_all / anchor[0]) ** (-p), "k:", lw=0.8)
            ax.annotate(f"p={p}", (n_all[-1], anchor[1] * (n_all[-1] / anchor[0]) ** (-p)),
                        fontsize=7)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"relative {norm.upper()} error")
    ax.set_title(title, fontsize=9)
    _legend(ax, left_out)
    return _save(fig, path)


def cost_figure(path: Path, title: str, series, norm="l2") -> Path:
    """``series``: list of (label, wall_seconds, errors)."""
    write_data(path, ("series", "wall time per run [s]", f"relative {norm.upper()} error"),
               series)
    fig, ax = plt.subplots(figsize=(6.6, 3.6))
    left_out = 0
    for (label, t, e), marker in zip(series, _MARKERS):
        t, e, dropped = _positive(np.maximum(t, 1e-4), e)
        left_out += dropped
        if len(t):
            # ordered by error, so that timer noise at the millisecond end does not zig-zag
            order = np.argsort(-e)
            ax.loglog(t[order], e[order], marker + "-", ms=4, label=label)
    ax.set_xlabel("wall time per run [s]")
    ax.set_ylabel(f"relative {norm.upper()} error")
    ax.set_title(title, fontsize=9)
    _legend(ax, left_out)
    return _save(fig, path)


def history_figure(path: Path, title: str, series, tolerances=()) -> Path:
    """|value| against t on a log axis: ``series`` a list of (label, t, values),
    ``tolerances`` a list of (label, value) drawn as dotted horizontal lines in the colours
    of the series. The axis starts three decades below the smallest tolerance (a state set
    up at rest has K = 0, a residual crossing zero dips without bound)."""
    floor = 1e-3 * min((value for _, value in tolerances), default=1e-9)
    write_data(path, ("series", "t", "value"), series)
    fig, ax = plt.subplots(figsize=(6.6, 3.6))
    for label, t, values in series:
        # a figure measured at some steps only (NaN, or null from the store, between them)
        # is drawn through the steps that measured it, marked
        values = np.array([np.nan if v is None else v for v in values], dtype=float)
        t = np.asarray(t, dtype=float)
        keep = np.isfinite(values)
        sparse = 0 < keep.sum() < len(keep)
        ax.semilogy(t[keep], np.maximum(np.abs(values[keep]), floor), "-",
                    marker="." if sparse else None, ms=3, lw=1.2, label=label)
    for (label, value), colour in zip(tolerances, ("C0", "C1", "C2", "C3")):
        ax.axhline(value, color=colour, ls=":", lw=0.8, label=label)
    ax.set_ylim(bottom=floor)
    ax.set_xlabel("t")
    ax.set_title(title, fontsize=9)
    _legend(ax)
    return _save(fig, path)
