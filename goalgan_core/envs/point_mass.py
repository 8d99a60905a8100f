"""Batched point mass: an N-dimensional double integrator, in a maze or in a box.

State ``s = (p, v)`` with ``p, v`` in R^N, time step ``DT = 0.02`` s. One step (supplement B.3):

    a  = clip(action, -1, 1) * accel_max
    v' = clip(v + a * DT, -v_max, v_max)
    p' = p + v' * DT, then
         box:  p' = clip(p', position_low, position_high)   (the faces act as walls)
         maze: a move that would end in a wall cell is resolved per axis: the component that
               causes the collision is undone and its velocity zeroed (an inelastic contact
               with an axis-aligned wall); the other component slides on. The authors' point
               maze undoes the whole step (MANUAL_COLLISION) on top of MuJoCo wall contacts,
               which already stop the motion; keeping the velocity alone would glue the point
               to the wall until it reverses, so we model the contact.

Episodes start at rest at the start position. The goal space is the position space.
"""

from __future__ import annotations

import numpy as np

from goalgan_core.envs.base import FeasibleSet, GoalTask
from goalgan_core.envs.maze import Maze

DT = 0.02
"""Simulation time step in seconds (supplement B.3)."""

TEST_GOAL_SEED = 2018
"""Seed of the fixed random test-goal set of box tasks, shared by every run and method."""


class PointMassTask(GoalTask):
    """Point mass with goals in position space; walls from a ``Maze`` or a feasible box."""

    def __init__(
        self,
        name: str,
        dim: int,
        goal_low: np.ndarray,
        goal_high: np.ndarray,
        epsilon: float,
        horizon: int,
        eval_horizon: int,
        accel_max: float,
        v_max: float,
        maze: Maze | None = None,
        feasible_low: np.ndarray | None = None,
        feasible_high: np.ndarray | None = None,
        start: np.ndarray | None = None,
        eval_cell_resolution: int = 4,
        eval_n_goals: int = 100,
    ) -> None:
        if (maze is None) == (feasible_low is None):
            raise ValueError("give exactly one of maze or feasible_low/feasible_high")
        self.name = name
        self.dim = dim
        self.goal_dim = dim
        self.action_dim = dim
        self.obs_dim = 2 * dim
        self.goal_low = np.asarray(goal_low, dtype=np.float64)
        self.goal_high = np.asarray(goal_high, dtype=np.float64)
        self.epsilon = float(epsilon)
        self.horizon = int(horizon)
        self.eval_horizon = int(eval_horizon)
        self.accel_max = float(accel_max)
        self.v_max = float(v_max)
        self.maze = maze
        self.feasible_low = None if feasible_low is None else np.asarray(feasible_low, dtype=np.float64)
        self.feasible_high = None if feasible_high is None else np.asarray(feasible_high, dtype=np.float64)
        self.feasible = FeasibleSet(maze, self.feasible_low, self.feasible_high)
        self.start = np.zeros(dim) if start is None else np.asarray(start, dtype=np.float64)
        self.eval_cell_resolution = eval_cell_resolution
        self.eval_n_goals = eval_n_goals

    # ------------------------------------------------------------------ dynamics
    def reset_batch(self, n: int, rng: np.random.Generator) -> np.ndarray:
        state = np.zeros((n, 2 * self.dim))
        state[:, : self.dim] = self.start
        return state

    def step_batch(self, state: np.ndarray, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # min/max instead of np.clip: same values, a fraction of the dispatch cost on this hot path
        d = self.dim
        p, v = state[:, :d], state[:, d:]
        a = np.minimum(np.maximum(action, -1.0), 1.0) * self.accel_max
        v_new = v + a * DT
        np.minimum(np.maximum(v_new, -self.v_max, out=v_new), self.v_max, out=v_new)
        p_new = p + v_new * DT
        if self.maze is not None:
            p_new, v_new = self._collide(p, p_new, v_new)
        else:
            np.minimum(np.maximum(p_new, self.feasible_low, out=p_new), self.feasible_high, out=p_new)
        out = np.empty_like(state)
        out[:, :d], out[:, d:] = p_new, v_new
        return out, np.ones(len(state), dtype=bool)

    def _collide(self, p: np.ndarray, p_new: np.ndarray, v_new: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        maze = self.maze
        rows, cols = maze.cell_index(p_new)
        blocked = ~maze.free_at(rows, cols)
        if not blocked.any():
            return p_new, v_new
        idx = np.nonzero(blocked)[0]
        old_rows, old_cols = maze.cell_index(p[idx])
        keep_x = maze.free_at(old_rows, cols[idx])  # x moves, y stays: free?
        keep_y = maze.free_at(rows[idx], old_cols) & ~keep_x  # at a corner, slide along x only
        resolved = p[idx].copy()
        resolved[keep_x, 0] = p_new[idx[keep_x], 0]
        resolved[keep_y, 1] = p_new[idx[keep_y], 1]
        vel = v_new[idx]
        vel[~keep_y, 1] = 0.0  # y was blocked (x slides on, or nothing moves)
        vel[~keep_x, 0] = 0.0  # x was blocked
        p_new[idx], v_new[idx] = resolved, vel
        return p_new, v_new

    def observe(self, state: np.ndarray) -> np.ndarray:
        return state

    def achieved_goal(self, state: np.ndarray) -> np.ndarray:
        return state[:, : self.dim]

    # ------------------------------------------------------------------ goal space
    def is_feasible(self, goals: np.ndarray) -> np.ndarray:
        return self.feasible.contains(goals)

    def test_goals(self) -> np.ndarray:
        if self.maze is not None:
            return self.maze.cell_grid(self.eval_cell_resolution)
        rng = np.random.default_rng(TEST_GOAL_SEED)
        return rng.uniform(self.feasible_low, self.feasible_high, size=(self.eval_n_goals, self.dim))

    def sample_feasible(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Goals uniform over the feasible set (a maze's free cells, or the feasible box)."""
        return self.feasible.sample(n, rng)
