"""Goal generators (Goal GAN and baselines) behind one interface; see base.GoalGenerator."""

from __future__ import annotations

from goalgan_core.config import ExperimentConfig
from goalgan_core.envs.base import GoalTask
from goalgan_core.methods import method_spec
from goalgan_core.goals.base import GoalGenerator, GoalOutcomes, TeacherContext
from goalgan_core.goals.goal_gan import GoalGANGenerator
from goalgan_core.goals.oracle import OracleGoals
from goalgan_core.goals.sagg_riac import SaggRiacGoals
from goalgan_core.goals.self_play import SelfPlayGoals
from goalgan_core.goals.uniform import UniformGoals

def make_generator(cfg: ExperimentConfig, task: GoalTask) -> GoalGenerator:
    """The goal generator a config names (``run.method``), for a task's goal space."""
    return method_spec(cfg.run.method).factory(cfg, task)


__all__ = ["GoalGenerator", "GoalOutcomes", "TeacherContext", "GoalGANGenerator", "OracleGoals", "SaggRiacGoals",
           "SelfPlayGoals", "UniformGoals", "make_generator"]
