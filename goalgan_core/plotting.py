"""Figures from results tables: axes in, axes out; one palette keyed by method.

Colours follow the paper's figures (matplotlib tab10): Goal GAN red, uniform sampling green.
Curves are means over seeds with seeded 95% bootstrap bands (stats.bootstrap_ci).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from goalgan_core.stats import bootstrap_ci  # noqa: E402

METHOD_COLOURS = {"goal-gan": "tab:red", "uniform": "tab:green", "self-play": "tab:blue",
                  "sagg-riac": "tab:orange", "uniform-l2": "tab:pink", "oracle": "tab:grey",
                  "gan-fit-all": "tab:purple"}
METHOD_LABELS = {"goal-gan": "Goal GAN (ours)", "uniform": "Uniform Sampling"}
CI_METHOD = "mean over seeds, 95% percentile bootstrap over seeds (2000 resamples, random_state=0)"


def _pivot(df: pd.DataFrame, column: str, index: str) -> np.ndarray:
    table = df.pivot_table(index="seed", columns=index, values=column)
    return table.to_numpy(), table.columns.to_numpy()


def plot_coverage_curves(metrics: pd.DataFrame, ax=None, title: str | None = None):
    """Coverage vs outer iteration, one line and band per method. ``metrics`` has columns
    method, seed, outer_iteration, coverage."""
    ax = ax or plt.subplots(figsize=(5, 3.6))[1]
    for method, group in metrics.groupby("method", sort=False):
        scores, x = _pivot(group, "coverage", "outer_iteration")
        keep = ~np.isnan(scores).any(axis=0)  # only iterations every seed reached
        mean, lo, hi = bootstrap_ci(scores[:, keep])
        colour = METHOD_COLOURS.get(method)
        n = scores.shape[0]
        ax.plot(x[keep], mean, color=colour, label=f"{METHOD_LABELS.get(method, method)} ({n} seeds)")
        ax.fill_between(x[keep], lo, hi, color=colour, alpha=0.25, linewidth=0)
    ax.set_xlabel("Outer Iterations")
    ax.set_ylabel("Coverage")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    if title:
        ax.set_title(title)
    return ax


def plot_coverage_vs_dim(final: pd.DataFrame, ax=None, title: str | None = None):
    """Final coverage vs dimension N, one line and band per method. ``final`` has columns
    method, seed, dim, coverage (the coverage after the last outer iteration)."""
    ax = ax or plt.subplots(figsize=(5, 3.6))[1]
    for method, group in final.groupby("method", sort=False):
        scores, dims = _pivot(group, "coverage", "dim")
        keep = ~np.isnan(scores).any(axis=0)
        mean, lo, hi = bootstrap_ci(scores[:, keep])
        colour = METHOD_COLOURS.get(method)
        ax.plot(dims[keep], mean, marker="o", color=colour, label=METHOD_LABELS.get(method, method))
        ax.fill_between(dims[keep], lo, hi, color=colour, alpha=0.25, linewidth=0)
    ax.set_xlabel("Dimension")
    ax.set_ylabel("Coverage after the last iteration")
    ax.set_ylim(0, 1.02)
    ax.set_xticks(sorted(final["dim"].unique()))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    return ax
