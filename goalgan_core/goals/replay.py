"""Regularised replay buffer of goals with a novelty radius (supplement A.1, the authors' curriculum/state/utils.py StateCollection).

A candidate is kept only if it is farther than ``radius`` from every goal already in the buffer;
candidates are also thinned against each other, greedily in order. The buffer never shrinks.
"""

from __future__ import annotations

import numpy as np


class GoalReplay:
    def __init__(self, goal_dim: int, radius: float) -> None:
        self.radius = float(radius)
        self.goals = np.zeros((0, goal_dim))

    def __len__(self) -> int:
        return len(self.goals)

    def _far_from_buffer(self, candidates: np.ndarray, chunk: int = 2048) -> np.ndarray:
        keep = np.ones(len(candidates), dtype=bool)
        if len(self.goals) == 0:
            return keep
        r2 = self.radius**2
        for i in range(0, len(self.goals), chunk):
            block = self.goals[i:i + chunk]
            d2 = ((candidates[:, None, :] - block[None, :, :]) ** 2).sum(-1)
            keep &= ~(d2 <= r2).any(axis=1)
        return keep

    def add(self, candidates: np.ndarray) -> int:
        """Insert the novel candidates; return how many were inserted."""
        candidates = np.asarray(candidates, dtype=np.float64).reshape(-1, self.goals.shape[1])
        candidates = candidates[self._far_from_buffer(candidates)]
        accepted = np.empty_like(candidates)
        k = 0
        r2 = self.radius**2
        for c in candidates:  # greedy thinning among the survivors, in order
            if k and (((accepted[:k] - c) ** 2).sum(-1) <= r2).any():
                continue
            accepted[k] = c
            k += 1
        self.goals = np.concatenate([self.goals, accepted[:k]])
        return k

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n goals uniformly without replacement (all of them if fewer are stored)."""
        if len(self.goals) <= n:
            return self.goals.copy()
        return self.goals[rng.choice(len(self.goals), size=n, replace=False)]

    def state_dict(self) -> dict:
        return {"goals": self.goals.copy(), "radius": self.radius}

    def load_state_dict(self, state: dict) -> None:
        self.goals = np.asarray(state["goals"], dtype=np.float64)
        self.radius = float(state["radius"])
