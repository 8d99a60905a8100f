"""A teacher of your own: goals whose success rate is near one half.

Goal GAN trains on goals of intermediate difficulty, R_min <= R(g) <= R_max. This teacher asks
the same question with no generator at all: it keeps every goal the policy attempted with its
estimated success rate, and proposes goals near those whose rate is closest to 0.5 (a small
Gaussian step around each), with a share drawn uniformly over the goal space so that it keeps
exploring. It shows the interface (``goalgan_core.goals.base.GoalGenerator``):
``sample(rng)`` gives the outer iteration's goal list, ``update(outcomes, visited, rng)`` learns
from what happened, and ``self.context`` (the ``TeacherContext``) holds the task.

Train it from the command line (the module must be importable in every process that builds
it, sweep and Ray workers included)::

    PYTHONPATH=. goalgan run --env point-maze --method examples.near_half_teacher:build \\
        --scale smoke --out runs/near_half

or register it under a name in your own code::

    goalgan_core.register_method("near-half", build, legend="Near one half", colour="tab:olive")
"""

from __future__ import annotations

import numpy as np

from goalgan_core.goals.base import GoalGenerator, GoalOutcomes


class NearHalfGoals(GoalGenerator):
    def __init__(self, low: np.ndarray, high: np.ndarray, n_goals: int, explore: float = 0.3,
                 step: float = 0.05, memory: int = 2000) -> None:
        self.low, self.high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        self.n_goals, self.explore, self.memory = n_goals, explore, memory
        self.step = step * (self.high - self.low)  # a step of 5% of the goal space's width
        self.goals = np.zeros((0, len(self.low)))
        self.rates = np.zeros(0)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        n_uniform = self.n_goals if len(self.goals) == 0 else int(round(self.explore * self.n_goals))
        uniform = rng.uniform(self.low, self.high, size=(n_uniform, len(self.low)))
        if n_uniform == self.n_goals:
            return uniform
        # the attempted goals ranked by |rate - 0.5|; the closest half of them are the seeds
        ranked = np.argsort(np.abs(self.rates - 0.5), kind="stable")[:max(1, len(self.goals) // 2)]
        seeds = self.goals[rng.choice(ranked, size=self.n_goals - n_uniform)]
        near = np.clip(seeds + rng.normal(size=seeds.shape) * self.step, self.low, self.high)
        return np.concatenate([near, uniform])

    def update(self, outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        attempted = outcomes.attempts > 0
        self.goals = np.concatenate([self.goals, outcomes.goals[attempted]])[-self.memory:]
        self.rates = np.concatenate([self.rates, outcomes.mean_return[attempted]])[-self.memory:]
        near = np.abs(outcomes.mean_return[attempted] - 0.5) <= 0.25
        return {"near_half": float(near.mean()) if near.size else 0.0}

    def state_dict(self) -> dict:
        return {"goals": self.goals, "rates": self.rates}

    def load_state_dict(self, state: dict) -> None:
        self.goals, self.rates = np.asarray(state["goals"]), np.asarray(state["rates"])


def build(cfg, task) -> NearHalfGoals:
    """The factory ``--method examples.near_half_teacher:build`` names: as many goals per outer
    iteration as Goal GAN's list, in the task's goal space."""
    return NearHalfGoals(task.goal_low, task.goal_high, cfg.goals.n_new_goals + cfg.goals.n_old_goals)
