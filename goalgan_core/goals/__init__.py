"""Goal generators (Goal GAN and baselines) behind one interface; see base.GoalGenerator."""

from __future__ import annotations

import numpy as np

from goalgan_core.config import ExperimentConfig
from goalgan_core.errors import ConfigError
from goalgan_core.goals.base import GoalGenerator, GoalOutcomes
from goalgan_core.goals.goal_gan import GoalGANGenerator
from goalgan_core.goals.uniform import UniformGoals


def make_generator(cfg: ExperimentConfig, goal_low: np.ndarray, goal_high: np.ndarray,
                   epsilon: float) -> GoalGenerator:
    """The goal generator a config names (``run.method``)."""
    method, goals = cfg.run.method, cfg.goals
    if method == "goal-gan":
        radius = goals.replay_radius if goals.replay_radius is not None else epsilon
        return GoalGANGenerator(goal_low, goal_high, goals, radius)
    if method == "uniform":
        return UniformGoals(goal_low, goal_high, goals.n_new_goals + goals.n_old_goals)
    raise ConfigError(f"method {method!r} is unknown")  # pragma: no cover - validated in config


__all__ = ["GoalGenerator", "GoalOutcomes", "GoalGANGenerator", "UniformGoals", "make_generator"]
