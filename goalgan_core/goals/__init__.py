"""Goal generators (Goal GAN and baselines) behind one interface; see base.GoalGenerator."""

from __future__ import annotations

from typing import Callable

from goalgan_core.config import ExperimentConfig
from goalgan_core.envs.base import GoalTask
from goalgan_core.methods import method_spec
from goalgan_core.goals.base import GoalGenerator, GoalOutcomes, TeacherContext
from goalgan_core.goals.gmm_teachers import AlpGmmGoals, CovarGmmGoals
from goalgan_core.goals.goal_gan import GoalGANGenerator
from goalgan_core.goals.mega import MegaGoals
from goalgan_core.goals.oracle import OracleGoals
from goalgan_core.goals.riac import RiacGoals
from goalgan_core.goals.sagg_riac import SaggRiacGoals
from goalgan_core.goals.self_play import SelfPlayGoals
from goalgan_core.goals.uniform import UniformGoals

def _goal_gan(rule: str) -> Callable[[ExperimentConfig, GoalTask], GoalGenerator]:
    def build(cfg: ExperimentConfig, task: GoalTask) -> GoalGenerator:
        goals = cfg.goals
        radius = goals.replay_radius if goals.replay_radius is not None else task.epsilon
        return GoalGANGenerator(task.goal_low, task.goal_high, goals, radius, rule)

    return build


def _uniform(feasible: bool) -> Callable[[ExperimentConfig, GoalTask], GoalGenerator]:
    def build(cfg: ExperimentConfig, task: GoalTask) -> GoalGenerator:
        n = cfg.goals.n_new_goals + cfg.goals.n_old_goals
        return UniformGoals(task.goal_low, task.goal_high, n, sampler=task.sample_feasible if feasible else None)

    return build


def _teacher(cls: Callable[..., GoalGenerator]) -> Callable[[ExperimentConfig, GoalTask], GoalGenerator]:
    """A later teacher, with as many goals per outer iteration as Goal GAN's list unless set."""
    def build(cfg: ExperimentConfig, task: GoalTask) -> GoalGenerator:
        n = cfg.teacher.n_goals or cfg.goals.n_new_goals + cfg.goals.n_old_goals
        return cls(task.goal_low, task.goal_high, n, cfg.teacher)

    return build


GENERATORS: dict[str, Callable[[ExperimentConfig, GoalTask], GoalGenerator]] = {
    "goal-gan": _goal_gan("goid"),
    "goal-gan-true-label": _goal_gan("goid"),  # the GOID labels come from new rollouts (goals.label_source)
    "goal-gan-progress": _goal_gan("progress"),
    "gan-fit-all": _goal_gan("all"),
    "uniform": _uniform(False),
    "uniform-l2": _uniform(False),  # the L2 reward is the env's (env.dist_reward_weight)
    "sagg-riac": lambda cfg, task: SaggRiacGoals(task.goal_low, task.goal_high, cfg.sagg),
    "self-play": lambda cfg, task: SelfPlayGoals(cfg.selfplay, cfg.trpo),
    "oracle": lambda cfg, task: OracleGoals(cfg.oracle, cfg.goals.r_min, cfg.goals.r_max),
    "oracle-feasible": _uniform(True),
    "alp-gmm": _teacher(AlpGmmGoals),
    "covar-gmm": _teacher(CovarGmmGoals),
    "riac": _teacher(RiacGoals),
    "mega": _teacher(MegaGoals),
}
"""What each method of ``goalgan_core.methods`` builds: ``build(cfg, task) -> GoalGenerator``."""


def make_generator(cfg: ExperimentConfig, task: GoalTask) -> GoalGenerator:
    """The goal generator a config names (``run.method``), for a task's goal space."""
    method_spec(cfg.run.method)  # one line naming the methods for an unknown one
    return GENERATORS[cfg.run.method](cfg, task)


__all__ = ["GoalGenerator", "GoalOutcomes", "TeacherContext", "GoalGANGenerator", "OracleGoals", "SaggRiacGoals",
           "SelfPlayGoals", "UniformGoals", "AlpGmmGoals", "CovarGmmGoals", "RiacGoals", "MegaGoals", "make_generator"]
