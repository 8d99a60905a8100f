"""Rejection-sampling oracle (docs/methods.md): each outer iteration, label uniformly
drawn *feasible* goals with new rollouts of the current policy and keep the GOID ones, round
after round, until enough are kept. An upper bound, not a method: its labelling costs orders of
magnitude more rollouts, counted as teacher steps (``teacher_env_steps``), not on the x-axis.
"""

from __future__ import annotations

import numpy as np

from goalgan_core.config import OracleConfig
from goalgan_core.goals.base import GoalGenerator


class OracleGoals(GoalGenerator):
    def __init__(self, cfg: OracleConfig, r_min: float, r_max: float) -> None:
        self.cfg, self.r_min, self.r_max = cfg, r_min, r_max
        self.last_rounds = 0
        self.last_shortfall = 0

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        task, cfg = self.context.task, self.cfg
        kept: list[np.ndarray] = []
        n_kept = 0
        candidates = np.zeros((0, task.goal_dim))
        for round_ in range(1, cfg.max_rounds + 1):
            candidates = task.sample_feasible(cfg.candidates, rng)
            rate = self.context.success_rates(candidates, cfg.rollouts, rng)
            goid = candidates[(rate >= self.r_min) & (rate <= self.r_max)]
            kept.append(goid)
            n_kept += len(goid)
            if n_kept >= cfg.keep:
                break
        self.last_rounds, self.last_shortfall = round_, max(0, cfg.keep - n_kept)
        if n_kept == 0:  # nothing of intermediate difficulty: train on the last feasible candidates
            return candidates
        return np.concatenate(kept)

    def update(self, outcomes, visited, rng) -> dict[str, float]:
        return {"goals/oracle_rounds": self.last_rounds, "goals/oracle_shortfall": self.last_shortfall}
