"""The batched goal-task interface every environment implements.

A ``GoalTask`` is a vector of independent episodes stepped together: the batch axis is the
episode axis. It owns the goal space (box, feasibility, success radius, coverage test goals);
the rollout collector, the coverage evaluation and the gymnasium wrappers are written against it,
so a new agent (the Ant) only has to implement these methods.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class FeasibleSet:
    """Where goals are feasible: a maze's free cells, or a box (the point mass's feasible box, the
    Free Ant's goal box). The point-mass and Ant tasks both ask it, so the rule exists once."""

    def __init__(self, maze=None, low: np.ndarray | None = None, high: np.ndarray | None = None) -> None:
        if (maze is None) == (low is None or high is None):
            raise ValueError("give exactly one of a maze or a box (low, high)")
        self.maze = maze
        self.low = None if low is None else np.asarray(low, dtype=np.float64)
        self.high = None if high is None else np.asarray(high, dtype=np.float64)

    def contains(self, goals: np.ndarray) -> np.ndarray:
        goals = np.asarray(goals, dtype=np.float64)
        if self.maze is not None:
            return self.maze.is_free(goals)
        return np.all((goals >= self.low) & (goals <= self.high), axis=-1)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Goals uniform over the set."""
        if self.maze is not None:
            return self.maze.sample_free(n, rng)
        return rng.uniform(self.low, self.high, size=(n, len(self.low)))


class GoalTask(ABC):
    """Batched goal-conditioned task; arrays have the episode batch as their first axis."""

    name: str
    obs_dim: int
    goal_dim: int
    action_dim: int
    horizon: int
    eval_horizon: int
    epsilon: float
    goal_low: np.ndarray
    goal_high: np.ndarray
    only_feasible: bool = True
    """Only feasible goals can be reached (``env.only_feasible``; the task builder sets it)."""

    @abstractmethod
    def reset_batch(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Initial states of n episodes, shape (n, state_dim)."""

    @abstractmethod
    def step_batch(self, state: np.ndarray, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance every episode one step; return (next_state, alive); alive=False ends an
        episode as a failure (e.g. the Ant falling over). Actions are clipped to [-1, 1]."""

    def end_episodes(self, state: np.ndarray) -> None:
        """The episodes of these rows ended (their slots restart); tasks that hold resources per
        episode release them here (``envs.gym_adapter``)."""

    @abstractmethod
    def observe(self, state: np.ndarray) -> np.ndarray:
        """Agent observation (without the goal), shape (n, obs_dim)."""

    @abstractmethod
    def achieved_goal(self, state: np.ndarray) -> np.ndarray:
        """Goal-space projection f(s), shape (n, goal_dim)."""

    @abstractmethod
    def is_feasible(self, goals: np.ndarray) -> np.ndarray:
        """True for goals inside the feasible set (vectorised over the batch)."""

    @abstractmethod
    def test_goals(self) -> np.ndarray:
        """The fixed set of feasible goals over which coverage is measured."""

    @property
    def policy_input_dim(self) -> int:
        """Width of the policy input ``policy_input`` builds."""
        return self.obs_dim + self.goal_dim

    def policy_input(self, state: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """What the policy sees at ``state``: ``observation_input`` of its observation."""
        return self.observation_input(self.observe(state), goal)

    def observation_input(self, observation: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The policy input from an observation (as ``observe`` gives it, and as the gymnasium
        env's ``observation["observation"]``) and the goal: the observation with the goal
        appended. Tasks may add goal-relative features (the Ant's vector to the goal); doing it
        here lets a trained policy act outside the training loop (``load_policy``)."""
        return np.concatenate([observation, goal], axis=1)

    def reachable(self, goals: np.ndarray) -> np.ndarray:
        """Goals whose epsilon-ball counts as success: the feasible ones, or all of them when
        ``only_feasible`` is off."""
        goals = np.asarray(goals, dtype=np.float64)
        return self.is_feasible(goals) if self.only_feasible else np.ones(goals.shape[:-1], dtype=bool)

    def compute_success(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        """Success indicator: within epsilon of a reachable goal (by default a *feasible* one, the
        authors' GoalExplorationEnv only_feasible)."""
        desired = np.asarray(desired, dtype=np.float64)
        return self.within_epsilon(achieved, desired) & self.reachable(desired)

    def within_epsilon(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        """||f(s) - g|| < epsilon, vectorised over leading axes (feasibility not checked)."""
        diff = np.asarray(achieved, dtype=np.float64) - np.asarray(desired, dtype=np.float64)
        return np.einsum("...i,...i->...", diff, diff) < self.epsilon**2

    def sample_goal_box(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Goals uniform over the whole goal box (feasible or not)."""
        return rng.uniform(self.goal_low, self.goal_high, size=(n, self.goal_dim))

    def sample_feasible(self, n: int, rng: np.random.Generator, max_tries: int = 1000) -> np.ndarray:
        """Goals uniform over the feasible set, by rejection from the goal box (tasks with a
        direct sampler override this)."""
        out = np.zeros((0, self.goal_dim))
        for _ in range(max_tries):
            cand = self.sample_goal_box(max(n, 64), rng)
            out = np.concatenate([out, cand[self.is_feasible(cand)]])
            if len(out) >= n:
                return out[:n]
        raise RuntimeError(f"{self.name}: found fewer than {n} feasible goals in {max_tries} rounds")
