"""Goal GAN on a gymnasium goal env of someone else's: Gymnasium-Robotics' ``PointMaze_UMaze-v3``.

The env's desired-goal space is unbounded, so this factory gives the adapter the maze's box,
which goals are feasible (inside a free cell of the maze map) and the test goals of the coverage
(every free cell's centre and the points a quarter cell around it). Success is the env's own:
its sparse ``compute_reward`` (within 0.45 of the goal).

    pip install 'goalgan[examples]'
    PYTHONPATH=. goalgan run --env examples.pointmaze_umaze:make_task --method goal-gan --profile code \\
        --scale quick --set run.outer_iterations=20 --out runs/pointmaze_gg
"""

from __future__ import annotations

import numpy as np

from goalgan_core.envs.gym_adapter import GymGoalTask

ENV_ID = "PointMaze_UMaze-v3"


def _maze_geometry():
    import gymnasium
    import gymnasium_robotics

    gymnasium.register_envs(gymnasium_robotics)
    maze = gymnasium.make(ENV_ID).unwrapped.maze
    free = np.array(maze.maze_map) == 0
    return free, maze.maze_size_scaling, maze.x_map_center, maze.y_map_center


def make_task(env_cfg, eval_cfg) -> GymGoalTask:
    free, size, x_centre, y_centre = _maze_geometry()
    rows, cols = free.shape

    def is_feasible(goals: np.ndarray) -> np.ndarray:
        col = np.floor((goals[..., 0] + x_centre) / size).astype(int)
        row = np.floor((y_centre - goals[..., 1]) / size).astype(int)
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        return inside & free[np.clip(row, 0, rows - 1), np.clip(col, 0, cols - 1)]

    centres = np.array([[(j + 0.5) * size - x_centre, y_centre - (i + 0.5) * size] for i, j in zip(*np.nonzero(free))])
    offsets = size / 4 * np.array([[0, 0], [1, 1], [1, -1], [-1, 1], [-1, -1]])
    test_goals = (centres[:, None, :] + offsets[None]).reshape(-1, 2)
    return GymGoalTask(ENV_ID, horizon=env_cfg.horizon, eval_horizon=env_cfg.eval_horizon,
                       goal_low=[-x_centre, -y_centre], goal_high=[x_centre, y_centre], is_feasible=is_feasible,
                       test_goals=test_goals, name="pointmaze-umaze")
