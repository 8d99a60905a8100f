"""Uniform baselines (docs/methods.md): goals uniform over the whole goal box every outer iteration
(Uniform Sampling, also with the L2 reward), or uniform over the feasible set (the N-dim
"oracle"). No curriculum and no replay."""

from __future__ import annotations

from typing import Callable

import numpy as np

from goalgan_core.goals.base import GoalGenerator

Sampler = Callable[[int, np.random.Generator], np.ndarray]


class UniformGoals(GoalGenerator):
    def __init__(self, low: np.ndarray, high: np.ndarray, n_goals: int, sampler: Sampler | None = None) -> None:
        """``sampler(n, rng)`` replaces the box sampler (e.g. ``task.sample_feasible``)."""
        self.low, self.high, self.n_goals = np.asarray(low), np.asarray(high), n_goals
        self.sampler = sampler

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        if self.sampler is not None:
            return self.sampler(self.n_goals, rng)
        return rng.uniform(self.low, self.high, size=(self.n_goals, len(self.low)))
