"""Goal-conditioned environments: batched tasks plus their gymnasium registrations."""

from goalgan_core.envs.base import GoalTask
from goalgan_core.envs.maze import Maze, load_maze_file, parse_maze
from goalgan_core.envs.point_mass import PointMassTask
from goalgan_core.envs.builtins import ENV_IDS, register_envs

register_envs()

__all__ = ["GoalTask", "Maze", "PointMassTask", "ENV_IDS", "load_maze_file", "parse_maze",
           "register_envs"]
