"""Goal generators (Goal GAN and baselines) behind one interface; see base.GoalGenerator."""

from __future__ import annotations

from goalgan_core.config import ExperimentConfig
from goalgan_core.envs.base import GoalTask
from goalgan_core.errors import ConfigError
from goalgan_core.goals.base import GoalGenerator, GoalOutcomes, TeacherContext
from goalgan_core.goals.goal_gan import GoalGANGenerator
from goalgan_core.goals.oracle import OracleGoals
from goalgan_core.goals.sagg_riac import SaggRiacGoals
from goalgan_core.goals.self_play import SelfPlayGoals
from goalgan_core.goals.uniform import UniformGoals

GAN_LABEL_RULES = {"goal-gan": "goid", "goal-gan-true-label": "goid", "gan-fit-all": "all",
                   "goal-gan-progress": "progress"}
"""Goal GAN variants: the label rule each trains its GAN with (true-label differs in where the
GOID labels come from, ``goals.label_source``)."""


def make_generator(cfg: ExperimentConfig, task: GoalTask) -> GoalGenerator:
    """The goal generator a config names (``run.method``), for a task's goal space."""
    method, goals = cfg.run.method, cfg.goals
    low, high = task.goal_low, task.goal_high
    if method in GAN_LABEL_RULES:
        radius = goals.replay_radius if goals.replay_radius is not None else task.epsilon
        return GoalGANGenerator(low, high, goals, radius, GAN_LABEL_RULES[method])
    if method in ("uniform", "uniform-l2"):
        return UniformGoals(low, high, goals.n_new_goals + goals.n_old_goals)
    if method == "oracle-feasible":
        return UniformGoals(low, high, goals.n_new_goals + goals.n_old_goals, sampler=task.sample_feasible)
    if method == "oracle":
        return OracleGoals(cfg.oracle, goals.r_min, goals.r_max)
    if method == "sagg-riac":
        return SaggRiacGoals(low, high, cfg.sagg)
    if method == "self-play":
        return SelfPlayGoals(cfg.selfplay, cfg.trpo)
    raise ConfigError(f"method {method!r} is unknown")  # pragma: no cover - validated in config


__all__ = ["GoalGenerator", "GoalOutcomes", "TeacherContext", "GoalGANGenerator", "OracleGoals", "SaggRiacGoals",
           "SelfPlayGoals", "UniformGoals", "make_generator"]
