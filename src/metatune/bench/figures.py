"""The bench figures (PNG, matplotlib's headless Agg backend).

- `cost_distribution.png`: L of every seed, per case study (one panel each) and method,
  as box plots with the seeds drawn on top, so a spread that a mean hides shows;
- `success_vs_nfe.png`: mean success score against mean total NFE, one marker per
  (case, method), the per-method average as a larger marker: the paper's trade-off
  (cases below 100% are named).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from metatune import config
from metatune.bench.summary import Summary


def write_figures(summary: Summary, out_dir: Path) -> list[Path]:
    """Write the bench figures into `out_dir`; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [_cost_distribution(summary, out_dir / "cost_distribution.png", plt),
             _success_vs_nfe(summary, out_dir / "success_vs_nfe.png", plt)]
    plt.close("all")
    return paths


def _colors(plt, n: int) -> list:
    cmap = plt.get_cmap("tab10")
    return [cmap(i % 10) for i in range(n)]


def _cost_distribution(summary: Summary, path: Path, plt) -> Path:
    n = len(summary.cases)
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.2 * rows), squeeze=False)
    colors = _colors(plt, len(summary.methods))
    labels = [m.label for m in summary.methods]
    for ax, case in zip(axes.flat, summary.cases, strict=False):
        data, diverged = [], []
        for m in summary.methods:
            values = np.array([r["cost"] for r in summary.rows_of(case, m.label)])
            bad = values >= config.COST_PENALTY
            diverged.append(int(bad.sum()))
            data.append(values[~bad])
        positions = np.arange(1, len(labels) + 1)
        kept = [(p, d) for p, d in zip(positions, data, strict=True) if d.size]
        if kept:
            box = ax.boxplot([d for _p, d in kept], positions=[p for p, _d in kept],
                             widths=0.6, patch_artist=True, showfliers=False)
            for patch, (p, _d) in zip(box["boxes"], kept, strict=True):
                patch.set_facecolor(colors[p - 1])
                patch.set_alpha(0.35)
        rng = np.random.default_rng(0)  # jitter only, fixed so the figure is reproducible
        for p, d in zip(positions, data, strict=True):
            ax.scatter(p + rng.uniform(-0.15, 0.15, d.size), d, s=14, color=colors[p - 1],
                       zorder=3)
        for p, k in zip(positions, diverged, strict=True):
            if k:
                ax.annotate(f"{k} diverged", (p, 1.0), xycoords=("data", "axes fraction"),
                            ha="center", va="top", fontsize=7, color="red")
        ax.axhline(0.0, color="grey", lw=0.8, ls="--")
        ax.set_title(case, fontsize=10)
        ax.set_xticks(positions)
        ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=8)
        ax.set_ylabel("baseline cost L")
        ax.grid(axis="y", alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle("Baseline cost L per seed (lower is better; L < 0 beats every target on "
                 "average)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path


def _success_vs_nfe(summary: Summary, path: Path, plt) -> Path:
    fig, ax = plt.subplots(figsize=(8.5, 5.2))
    colors = _colors(plt, len(summary.methods))
    markers = "osD^v<>pXh"
    for i, m in enumerate(summary.methods):
        cells = [(c, summary.cells.get((c, m.label))) for c in summary.cases]
        cells = [(c, cell) for c, cell in cells if cell is not None]
        if not cells:
            continue
        x = np.array([cell.nfe_mean for _c, cell in cells])
        y = np.array([cell.success_mean for _c, cell in cells])
        ax.scatter(x, y, color=colors[i], marker=markers[i % len(markers)], s=30, alpha=0.7,
                   label=m.label)
        for (case, _cell), xi, yi in zip(cells, x, y, strict=True):
            if yi < 100.0:  # the misses are worth naming; the row at 100 would be a blur
                ax.annotate(case, (xi, yi), fontsize=6, alpha=0.7, xytext=(3, 3),
                            textcoords="offset points")
        avg = summary.average("success", m)
        if avg is not None:
            ax.scatter([avg[2]], [avg[0]], color=colors[i], marker=markers[i % len(markers)],
                       s=160, edgecolor="black", zorder=4)
    ax.set_xscale("log")
    ax.set_xlabel("mean total NFE per run (closed-loop simulations, log scale)")
    ax.set_ylabel("mean success score (%)")
    ax.set_ylim(-5, 105)
    ax.grid(alpha=0.3)
    ax.set_title("Success vs cost: one marker per case study (named below 100),\n"
                 "large = average over cases", fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path
