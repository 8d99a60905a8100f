"""Coverage (supplement B.2; authors' maze_evaluate.py): mean success probability over a fixed set of feasible test goals.

Each test goal gets ``n_rollouts`` episodes of the stochastic policy, all stepped as one batch;
a rollout succeeds if the agent comes within epsilon of the goal before ``eval_horizon`` steps
(the episode stops at success, so this is the authors' minimum-distance criterion).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from goalgan_core.envs.base import GoalTask
from goalgan_core.rollouts import Actor, FixedGoalOrder, run_episodes, success_counts


class Coverage(NamedTuple):
    coverage: float  # mean of success_rate
    test_goals: np.ndarray  # (m, goal_dim)
    success_rate: np.ndarray  # (m,) per test goal: the coverage map
    env_steps: int


def evaluate_coverage(task: GoalTask, act: Actor, rng: np.random.Generator, n_rollouts: int,
                      test_goals: np.ndarray | None = None, max_slots: int = 4096) -> Coverage:
    goals = task.test_goals() if test_goals is None else np.asarray(test_goals, dtype=np.float64)
    order = np.repeat(np.arange(len(goals)), n_rollouts)
    episodes = run_episodes(task, act, goals, FixedGoalOrder(order), rng, n_episodes=len(order),
                            horizon=task.eval_horizon, n_slots=min(len(order), max_slots))
    attempts, successes = success_counts(episodes, len(goals))
    rate = successes / np.maximum(attempts, 1)
    return Coverage(float(rate.mean()), goals, rate, int(episodes.length.sum()))
