"""The interface every goal generator implements, so the experiment loop never changes.

Per outer iteration the loop calls ``sample(rng)`` for the goal list, trains the policy on it,
then ``update(outcomes, visited)`` with what happened. Generators see only arrays.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np


class GoalOutcomes(NamedTuple):
    """What the policy did with this iteration's goal list."""

    goals: np.ndarray  # (n, goal_dim)
    attempts: np.ndarray  # (n,) episodes run towards each goal
    mean_return: np.ndarray  # (n,) estimated success probability R̄^g (nan where attempts == 0)
    labelled: np.ndarray  # (n,) bool: attempted often enough to be labelled
    goid: np.ndarray  # (n,) bool: label y_g = 1 (goal of intermediate difficulty)


class GoalGenerator(ABC):
    """Chooses the goals the policy trains on."""

    def initialize(self, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        """Called once before training with goal-space states visited by the initial policy."""
        return {}

    @abstractmethod
    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """The goal list for this outer iteration, shape (n, goal_dim)."""

    def update(self, outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        """Learn from the labelled outcomes; ``visited`` are goal-space states of the current policy.
        Returns scalars to log (namespaced 'goals/...')."""
        return {}

    @property
    def replay_size(self) -> int:
        return 0

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass
