"""The built-in tasks' factories (config -> GoalTask) and their gymnasium registrations.

The task registry is ``goalgan_core.tasks`` (one spec per task, ``make_task`` builds any task); this
module holds what it registers for the built-ins.

Registered ids (single env with Dict observations; ``gymnasium.make_vec`` gives the batched one):

* ``goalgan/PointMaze-v0``      point mass in the U-maze (supplement B.2)
* ``goalgan/MultiPathMaze-v0``  point mass in the multi-path maze (paper §5.2; our layout, the paper's was not recovered)
* ``goalgan/Maze-v0``           point mass in a user maze: ``gymnasium.make(..., maze_file=F)``
* ``goalgan/PointND-v0``        N-dim point mass (paper §5.3, supplement B.3): ``gymnasium.make(..., dim=N)``
* ``goalgan/FreeAnt-v0``        MuJoCo Ant on an open plane, goals in [-5, 5]^2 (supplement B.1)
* ``goalgan/AntMaze-v0``        MuJoCo Ant in the U-maze (supplement B.2), or ``maze_file=F``
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np

from goalgan_core.config import EnvConfig, EvalConfig
from goalgan_core.envs.base import GoalTask
from goalgan_core.envs.maps import MULTI_PATH_MAZE, U_MAZE
from goalgan_core.envs.maze import Maze, load_maze_file, parse_maze
from goalgan_core.envs.point_mass import PointMassTask

MAZE_EPSILON = 0.3
"""Success radius of the point-mass mazes (authors' point-maze launchers, docs/profiles.md)."""

NDIM_GOAL_HALF_WIDTH = 5.0
"""N-dim goal box [-5, 5]^N."""

NDIM_FEASIBLE_HALF_WIDTHS = (1.0, 5.0, 0.3)
"""N-dim feasible box half-widths: x1 in [-1, 1], x2 in [-5, 5], the rest in [-0.3, 0.3]."""


def ndim_epsilon(dim: int) -> float:
    """Success radius of the N-dim point mass, 0.3 * sqrt(N / 2) (paper §5.3, supplement B.3)."""
    return 0.3 * math.sqrt(dim / 2)


FREE_ANT_HALF_WIDTH = 5.0
"""Free Ant goal box [-5, 5]^2, all of it feasible (supplement B.1)."""

ANT_EPSILON = {"free-ant": 0.5, "ant-maze": 1.0}
"""Success radius of the Ant tasks in metres (authors' terminal_eps, curriculum/envs/goal_env.py)."""


def load_maze(env: EnvConfig) -> Maze:
    if env.name in ("point-maze", "ant-maze") and env.maze_file is None:
        return parse_maze(U_MAZE, source="u_maze")
    if env.name == "multi-path-maze":
        return parse_maze(MULTI_PATH_MAZE, source="multi_path_maze")
    return load_maze_file(env.maze_file)


def _ant_task(env: EnvConfig, evaluation: EvalConfig) -> GoalTask:
    from goalgan_core.envs.ant import AntTask  # imports mujoco; point-mass runs do not need it

    ant = dict(epsilon=env.epsilon or ANT_EPSILON[env.name], horizon=env.horizon, eval_horizon=env.eval_horizon,
               obs_extras=env.obs_extras, eval_cell_resolution=evaluation.cell_resolution,
               eval_grid=max(1, math.isqrt(evaluation.n_goals)), contact_forces=env.contact_forces)
    if env.name == "free-ant":
        half = FREE_ANT_HALF_WIDTH * np.ones(2)
        return AntTask(name="free-ant", goal_low=-half, goal_high=half, **ant)
    maze = load_maze(env)
    return AntTask(name="ant-maze" if env.maze_file is None else f"ant-{maze.name}", goal_low=maze.low,
                   goal_high=maze.high, maze=maze, **ant)


def _point_mass_common(env: EnvConfig, evaluation: EvalConfig) -> dict:
    return dict(horizon=env.horizon, eval_horizon=env.eval_horizon, accel_max=env.accel_max, v_max=env.v_max,
                eval_cell_resolution=evaluation.cell_resolution, eval_n_goals=evaluation.n_goals)


def _ndim_task(env: EnvConfig, evaluation: EvalConfig) -> GoalTask:
    n = env.dim
    half = np.array([NDIM_FEASIBLE_HALF_WIDTHS[min(i, 2)] for i in range(n)])
    return PointMassTask(
        name=f"point-nd-{n}", dim=n,
        goal_low=-NDIM_GOAL_HALF_WIDTH * np.ones(n), goal_high=NDIM_GOAL_HALF_WIDTH * np.ones(n),
        epsilon=env.epsilon or ndim_epsilon(n), feasible_low=-half, feasible_high=half,
        **_point_mass_common(env, evaluation))


def _maze_task(env: EnvConfig, evaluation: EvalConfig) -> GoalTask:
    maze = load_maze(env)
    return PointMassTask(name=env.name if env.name != "maze" else maze.name, dim=2,
                         goal_low=maze.low, goal_high=maze.high,
                         epsilon=env.epsilon or MAZE_EPSILON, maze=maze, **_point_mass_common(env, evaluation))


BUILDERS = {"point-maze": _maze_task, "multi-path-maze": _maze_task, "maze": _maze_task, "point-nd": _ndim_task,
            "free-ant": _ant_task, "ant-maze": _ant_task}
"""The built-in tasks' factories, by name (their specs: ``goalgan_core.tasks.BUILTIN_TASKS``)."""


ENV_IDS = {
    "goalgan/PointMaze-v0": "point-maze",
    "goalgan/MultiPathMaze-v0": "multi-path-maze",
    "goalgan/Maze-v0": "maze",
    "goalgan/PointND-v0": "point-nd",
    "goalgan/FreeAnt-v0": "free-ant",
    "goalgan/AntMaze-v0": "ant-maze",
}
"""gymnasium id -> built-in task name."""


def register_envs() -> None:
    """Register every goalgan env with gymnasium (idempotent)."""
    for env_id, name in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        ant = BUILDERS[name] is _ant_task
        gymnasium.register(
            id=env_id,
            entry_point="goalgan_core.gym_envs:GoalGANEnv",
            vector_entry_point="goalgan_core.gym_envs:GoalGANVectorEnv",
            max_episode_steps=500 if ant else EnvConfig().horizon,
            kwargs={"name": name, **({"horizon": 500, "eval_horizon": 400} if ant else {})},
        )
