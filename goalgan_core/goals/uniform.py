"""Uniform Sampling baseline: every outer iteration, goals uniform over the whole goal box
(feasible or not), no curriculum and no replay (SPEC §4)."""

from __future__ import annotations

import numpy as np

from goalgan_core.goals.base import GoalGenerator


class UniformGoals(GoalGenerator):
    def __init__(self, low: np.ndarray, high: np.ndarray, n_goals: int) -> None:
        self.low, self.high, self.n_goals = np.asarray(low), np.asarray(high), n_goals

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(self.low, self.high, size=(self.n_goals, len(self.low)))
