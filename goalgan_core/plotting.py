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
                  "oracle-feasible": "tab:grey", "gan-fit-all": "tab:purple", "goal-gan-true-label": "tab:cyan",
                  "goal-gan-progress": "tab:olive"}
"""One colour per method, the paper's where it has one (SPEC §4)."""
METHOD_LABELS = {"goal-gan": "Goal GAN (ours)", "uniform": "Uniform Sampling",
                 "uniform-l2": "Uniform Sampling with L2 loss", "self-play": "Asymmetric Self-play",
                 "sagg-riac": "SAGG-RIAC", "oracle": "Rejection Sampling (oracle)",
                 "oracle-feasible": "Oracle (uniform feasible)", "gan-fit-all": "GAN fit all",
                 "goal-gan-true-label": "Goal GAN true label", "goal-gan-progress": "Goal GAN progress"}
"""Legend names of the paper's figures (SPEC §4; the paper spells 'Asymetric')."""
CI_METHOD = "mean over seeds, 95% percentile bootstrap over seeds (2000 resamples, random_state=0)"


def _pivot(df: pd.DataFrame, column: str, index: str) -> np.ndarray:
    table = df.pivot_table(index="seed", columns=index, values=column)
    return table.to_numpy(), table.columns.to_numpy()


def _mean_with_band(ax, frame: pd.DataFrame, x_column: str, label_seeds: bool, marker: str | None = None) -> None:
    """One line (mean over seeds) and bootstrap band per method, over the x values every seed reached."""
    for method, group in frame.groupby("method", sort=False):
        scores, x = _pivot(group, "coverage", x_column)
        keep = ~np.isnan(scores).any(axis=0)
        mean, lo, hi = bootstrap_ci(scores[:, keep])
        colour = METHOD_COLOURS.get(method)
        label = METHOD_LABELS.get(method, method) + (f" ({scores.shape[0]} seeds)" if label_seeds else "")
        ax.plot(x[keep], mean, color=colour, marker=marker, label=label)
        ax.fill_between(x[keep], lo, hi, color=colour, alpha=0.25, linewidth=0)


def plot_coverage_curves(metrics: pd.DataFrame, ax=None, title: str | None = None):
    """Coverage vs outer iteration, one line and band per method. ``metrics`` has columns
    method, seed, outer_iteration, coverage."""
    ax = ax or plt.subplots(figsize=(5, 3.6))[1]
    _mean_with_band(ax, metrics, "outer_iteration", label_seeds=True)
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
    _mean_with_band(ax, final, "dim", label_seeds=False, marker="o")
    ax.set_xlabel("Dimension")
    ax.set_ylabel("Coverage after the last iteration")
    ax.set_ylim(0, 1.02)
    ax.set_xticks(sorted(final["dim"].unique()))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    return ax


GOAL_COLOURS = {"high": "tab:green", "goid": "tab:blue", "low": "tab:red", "unlabelled": "lightgrey"}
GOAL_LEGEND = {"high": "High rewards", "goid": "Good goals (GOID)", "low": "Low rewards",
               "unlabelled": "Fewer than 2 attempts"}


def draw_walls(ax, maze) -> None:
    """Grey squares for the wall cells of a ``Maze``; axes limited to its goal box."""
    half = maze.cell_size / 2
    for centre in maze.wall_cell_centres():
        ax.add_patch(plt.Rectangle(centre - half, maze.cell_size, maze.cell_size, color="0.6", linewidth=0))
    ax.set_xlim(maze.low[0], maze.high[0])
    ax.set_ylim(maze.low[1], maze.high[1])
    ax.set_aspect("equal")


def goal_categories(mean_return: np.ndarray, labelled: np.ndarray, goid: np.ndarray, r_max: float) -> np.ndarray:
    """'high' / 'goid' / 'low' / 'unlabelled' per goal, the paper's colour convention."""
    cat = np.where(goid, "goid", np.where(mean_return > r_max, "high", "low"))
    return np.where(labelled, cat, "unlabelled")


def plot_goals(goals: np.ndarray, categories: np.ndarray, maze=None, ax=None, title: str | None = None):
    """Scatter of training goals coloured high reward (green), GOID (blue), low reward (red)."""
    ax = ax or plt.subplots(figsize=(4, 4))[1]
    if maze is not None:
        draw_walls(ax, maze)
    for cat, colour in GOAL_COLOURS.items():
        keep = categories == cat
        if keep.any():
            ax.scatter(goals[keep, 0], goals[keep, 1], s=7, color=colour, label=GOAL_LEGEND[cat])
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def plot_coverage_map(test_goals: np.ndarray, success: np.ndarray, cell: float, maze=None, ax=None,
                      title: str | None = None):
    """Heatmap of success per test goal (one square per goal, jet 0-1), walls drawn."""
    ax = ax or plt.subplots(figsize=(4, 4))[1]
    if maze is not None:
        draw_walls(ax, maze)
    cmap = plt.get_cmap("jet")
    for (x, y), value in zip(test_goals, success):
        ax.add_patch(plt.Rectangle((x - cell / 2, y - cell / 2), cell, cell, color=cmap(float(value)), linewidth=0))
    if title:
        ax.set_title(title, fontsize=9)
    return ax
