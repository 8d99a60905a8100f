"""Figures from results tables: axes in, axes out; one palette keyed by method.

Colours follow the paper's figures (matplotlib tab10): Goal GAN red, uniform sampling green.
Curves are means over seeds with a band: seeded 95% bootstrap from 5 seeds on, else the seeds' range
(stats.mean_and_band).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from typing import Sequence  # noqa: E402

from goalgan_core.methods import METHOD_SPECS, METHODS_BY_NAME, USER_METHODS, is_plugin, method_spec  # noqa: E402
from goalgan_core.study.stats import BOOTSTRAP, mean_and_band  # noqa: E402

METHOD_COLOURS = {spec.name: spec.colour for spec in METHOD_SPECS}
"""One colour per method, the paper's where it has one (``goalgan_core.methods``)."""
METHOD_LABELS = {spec.name: spec.legend for spec in METHOD_SPECS}
"""Legend names of the paper's figures."""
METHOD_ORDER = [spec.name for spec in METHOD_SPECS]
"""Legend order: Goal GAN first, then its variants, the baselines, the oracle last (as the paper's legends)."""
CI_METHOD = f"mean over seeds; band: with 5 or more seeds a bootstrap over seeds ({BOOTSTRAP}), with 2-4 seeds their range (min to max)"


def _pivot(df: pd.DataFrame, column: str, index: str) -> np.ndarray:
    table = df.pivot_table(index="seed", columns=index, values=column)
    return table.to_numpy(), table.columns.to_numpy()


def _mean_with_band(ax, frame: pd.DataFrame, x_column: str, label_seeds: bool, marker: str | None = None,
                    faint_seeds: bool = False) -> None:
    """One line (mean over seeds) and band (``mean_and_band``) per method, over the x values every seed reached;
    methods in ``METHOD_ORDER`` (others after them, in the frame's order). Where a frame marks runs
    ``finished``, a method's unfinished runs beside finished ones are drawn apart, dashed and marked
    in progress, and not averaged (the mean would stop where they stop); ``faint_seeds``: each
    averaged seed also drawn faintly."""
    groups = dict(tuple(frame.groupby("method", sort=False)))
    rank = {m: i for i, m in enumerate(METHOD_ORDER)}
    for method in sorted(groups, key=lambda m: rank.get(m, len(rank))):
        group = groups[method]
        known = method in METHODS_BY_NAME or method in USER_METHODS or is_plugin(method)
        colour = method_spec(method).colour if known else None  # a registered teacher's own colour and legend
        name = method_spec(method).legend if known else method
        if "finished" in group and group["finished"].any() and not group["finished"].all():
            for seed, run in group[~group["finished"]].groupby("seed"):
                run = run.sort_values(x_column)
                ax.plot(run[x_column], run["coverage"], color=colour, linestyle="--", linewidth=0.9, alpha=0.8,
                        label=f"{name} seed {seed} (in progress, not averaged)")
            group = group[group["finished"]]
        scores, x = _pivot(group, "coverage", x_column)
        keep = ~np.isnan(scores).any(axis=0)
        mean, lo, hi = mean_and_band(scores[:, keep])
        label = name + (f" ({scores.shape[0]} seed{'' if scores.shape[0] == 1 else 's'})" if label_seeds else "")
        ax.plot(x[keep], mean, color=colour, marker=marker, label=label)
        ax.fill_between(x[keep], lo, hi, color=colour, alpha=0.25, linewidth=0)
        if faint_seeds and scores.shape[0] > 1:
            for row in scores[:, keep]:
                ax.plot(x[keep], row, color=colour, linewidth=0.5, alpha=0.35)


def plot_coverage_curves(metrics: pd.DataFrame, ax=None, title: str | None = None, faint_seeds: bool = False):
    """Coverage vs outer iteration, one line and band per method (n seeds in the legend; runs in
    progress apart, ``_mean_with_band``). ``metrics`` has columns method, seed, outer_iteration,
    coverage (and ``finished``)."""
    ax = ax or plt.subplots(figsize=(5, 3.6))[1]
    _mean_with_band(ax, metrics, "outer_iteration", label_seeds=True, faint_seeds=faint_seeds)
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


def draw_ant_task(ax, task, goal=None, title: str | None = None) -> str:
    """The Ant task in a panel: a MuJoCo offscreen render when OpenGL is available, otherwise its
    geometry drawn from the model (walls, goal box, the ant's torso and legs seen from above).
    Returns how it was drawn, for the caption."""
    from goalgan_core.envs.ant import render

    try:
        ax.imshow(render(task, goal=goal))
        ax.set_axis_off()
        how = "MuJoCo offscreen render (mujoco.Renderer)"
    except RuntimeError as err:
        if task.maze is not None:
            draw_walls(ax, task.maze)
        ax.add_patch(plt.Rectangle(task.goal_low, *(task.goal_high - task.goal_low), fill=False, linestyle="--",
                                   color="0.4", linewidth=1))
        for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):  # hip + thigh + shin reach 0.8 m per axis
            ax.plot([0, 0.8 * sx], [0, 0.8 * sy], color="#c8a070", linewidth=2.5, solid_capstyle="round")
        ax.add_patch(plt.Circle((0, 0), 0.25, color="#c8a070"))
        if goal is not None:
            ax.scatter([goal[0]], [goal[1]], color="#d03030", s=30, zorder=3)
        ax.set_xlim(task.goal_low[0] - 0.5, task.goal_high[0] + 0.5)
        ax.set_ylim(task.goal_low[1] - 0.5, task.goal_high[1] + 0.5)
        ax.set_aspect("equal")
        how = f"drawn from the model geometry ({err})"
    if title:
        ax.set_title(title, fontsize=9)
    return how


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


def plot_reference_curve(ax, curves: pd.DataFrame, method: str, x: str = "outer_iteration",
                         label: str | None = "paper") -> None:
    """The paper's mean curve of a method (rows of ``reproduction.paper_curves()`` for one panel,
    or any table with method, ``x`` and coverage columns) as a thin dashed line in its colour;
    ``label=None`` leaves it out of the legend (see ``reference_legend_entry``). Its legend name
    drops the "(ours)" of the paper's legends: beside our runs that word would name the wrong curve."""
    ref = curves[curves["method"] == method].sort_values(x)
    if not ref.empty:
        name = METHOD_LABELS.get(method, method).removesuffix(" (ours)")
        ax.plot(ref[x], ref["coverage"], linestyle="--", linewidth=1.0, color=METHOD_COLOURS.get(method),
                label=None if label is None else f"{name} ({label})")


def reference_legend_entry(ax, label: str = "dashed: the paper's values") -> None:
    """One grey dashed legend entry standing for every reference curve drawn with ``label=None``."""
    ax.plot([], [], linestyle="--", linewidth=1.0, color="0.4", label=label)


def plot_regions(lo: np.ndarray, hi: np.ndarray, interest: np.ndarray, maze=None, ax=None, title: str | None = None):
    """SAGG-RIAC regions as rectangles coloured by interest (viridis, shared 0..max scale)."""
    ax = ax or plt.subplots(figsize=(4, 4))[1]
    vmax = float(np.max(interest)) if len(interest) and np.max(interest) > 0 else 1.0
    cmap = plt.get_cmap("viridis")
    for a, b, value in zip(lo, hi, interest):
        ax.add_patch(plt.Rectangle(a[:2], *(b[:2] - a[:2]), facecolor=cmap(float(value) / vmax),
                                   edgecolor="k", linewidth=0.2))
    if maze is not None:
        half = maze.cell_size / 2
        for centre in maze.wall_cell_centres():
            ax.add_patch(plt.Rectangle(centre - half, maze.cell_size, maze.cell_size, fill=False,
                                       edgecolor="0.9", hatch="///", linewidth=0.6))
    ax.set_xlim(lo[:, 0].min(), hi[:, 0].max())
    ax.set_ylim(lo[:, 1].min(), hi[:, 1].max())
    ax.set_aspect("equal")
    ax.figure.colorbar(plt.cm.ScalarMappable(norm=plt.Normalize(0, vmax), cmap=cmap), ax=ax, shrink=0.7,
                       label="interest")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def unavailable_panel(ax, text: str) -> None:
    """A panel that says what is missing instead of showing anything made up."""
    import textwrap

    wrapped = "\n".join(textwrap.fill(part, width) if part else "" for part in text.split("\n")
                        for width in [30])
    ax.text(0.5, 0.5, wrapped, ha="center", va="center", fontsize=8, transform=ax.transAxes)
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_linestyle(":")


def goal_snapshot_grid(snapshots, title: str, which: str = "training goals"):
    """Training goals (top row: green high reward, blue GOID, red low reward) and coverage maps
    (bottom row) of one 2-D run at some iterations, from ``figures.goal_snapshots`` (arrays per
    iteration, the maze or the goal box, the coverage grid's spacing)."""
    iterations = list(snapshots.goals)
    fig, axes = plt.subplots(2, len(iterations), figsize=(3.3 * len(iterations), 6.6), squeeze=False)
    for col, it in enumerate(iterations):
        goals, categories = snapshots.goals[it]
        plot_goals(goals, categories, snapshots.maze, ax=axes[0, col], title=f"Iteration {it}: {which}")
        test_goals, success = snapshots.coverage[it]
        plot_coverage_map(test_goals, success, snapshots.cell, snapshots.maze, ax=axes[1, col],
                          title=f"Iteration {it}: coverage = {success.mean():.2f}")
        if snapshots.maze is None:
            for ax in axes[:, col]:
                ax.set_xlim(snapshots.goal_low[0], snapshots.goal_high[0])
                ax.set_ylim(snapshots.goal_low[1], snapshots.goal_high[1])
                ax.set_aspect("equal")
    axes[0, 0].legend(loc="upper left", fontsize=6, markerscale=1.5)
    # the paper's heatmaps carry a 0-1 jet colour bar: success rate per test goal
    fig.subplots_adjust(right=0.9)
    bottom = axes[1, -1].get_position()
    fig.colorbar(plt.cm.ScalarMappable(norm=plt.Normalize(0, 1), cmap=plt.get_cmap("jet")),
                 cax=fig.add_axes([0.92, bottom.y0, 0.012, bottom.height]), label="success rate")
    fig.suptitle(title, fontsize=10)
    return fig


def snapshot_iterations(last: int, wanted: Sequence[int] = ()) -> list[int]:
    """Three iterations to show for a run of ``last`` iterations: early, middle, last (or the
    wanted ones that exist)."""
    chosen = [i for i in wanted if 1 <= i <= last]
    return chosen or sorted({max(1, last // 12), max(1, last // 3), last})
