"""A run's goal and coverage snapshots read into arrays, for the goals-and-coverage grids.

Figures take arrays in (``plotting.goal_snapshot_grid``); reading the run store and rebuilding
the task for its maze and test-goal grid happens here, before.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Sequence

import numpy as np

from goalgan_core.goals.labels import label_returns
from goalgan_core.results import RunStore
from goalgan_core.tasks import make_task


def goal_categories(mean_return: np.ndarray, labelled: np.ndarray, goid: np.ndarray, r_max: float) -> np.ndarray:
    """'high' / 'goid' / 'low' / 'unlabelled' per goal, the paper's colour convention."""
    cat = np.where(goid, "goid", np.where(mean_return > r_max, "high", "low"))
    return np.where(labelled, cat, "unlabelled")


@dataclass
class GoalSnapshots:
    """What a goals-and-coverage grid draws of one 2-D run (``plotting.goal_snapshot_grid``)."""

    goals: dict[int, tuple[np.ndarray, np.ndarray]]
    """iteration -> (goals, category per goal: 'high' / 'goid' / 'low' / 'unlabelled')."""
    coverage: dict[int, tuple[np.ndarray, np.ndarray]]
    """iteration -> (test goals, success rate per test goal)."""
    maze: Any
    """The run's maze (walls drawn), or None (Free Ant: the goal box)."""
    cell: float
    """Side of one coverage-map square: the test goals' spacing."""
    goal_low: np.ndarray
    goal_high: np.ndarray


def goal_snapshots(store: RunStore, iterations: Sequence[int], gan_only: bool = False,
                   min_attempts: Optional[int] = None) -> GoalSnapshots:
    """Read a run's goal and coverage snapshots at ``iterations``. ``gan_only`` keeps the
    generator's samples (the first ``goals.n_new_goals`` of each list), not the replay's;
    ``min_attempts`` relabels the goals with another attempt threshold (SAGG-RIAC's goals are
    mostly attempted once: 1 colours each by its success over all its attempts)."""
    cfg = store.read_config()
    task = make_task(cfg.env, cfg.eval)
    if task.maze is not None:
        cell = task.maze.cell_size / cfg.eval.cell_resolution
    else:  # a regular grid over the goal box (Free Ant): its spacing
        grid = task.test_goals()
        cell = float(np.min(np.diff(np.unique(grid[:, 0])))) if len(grid) > 1 else 1.0
    goals, coverage = {}, {}
    for it in iterations:
        g = store.read_arrays("goals", it)
        keep = slice(0, cfg.goals.n_new_goals) if gan_only else slice(None)
        if min_attempts is None:
            labelled, goid = g["labelled"][keep], g["goid"][keep]
        else:
            out = label_returns(g["goals"][keep], g["attempts"][keep], g["mean_return"][keep],
                                cfg.goals.r_min, cfg.goals.r_max, min_attempts)
            labelled, goid = out.labelled, out.goid
        goals[it] = (g["goals"][keep], goal_categories(g["mean_return"][keep], labelled, goid, cfg.goals.r_max))
        c = store.read_arrays("coverage", it)
        coverage[it] = (c["test_goals"], c["success_rate"])
    return GoalSnapshots(goals, coverage, task.maze, cell, np.asarray(task.goal_low), np.asarray(task.goal_high))
