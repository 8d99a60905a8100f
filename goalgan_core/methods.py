"""The method registry: one spec per goal generator of the paper (name, legend, colour, factory).

``config.METHODS``, ``goals.make_generator`` and the figures' legend names, colours and order all
derive from ``METHOD_SPECS``, whose order is the legends' (Goal GAN first, then its variants, the
baselines, the oracles last, as the paper's). Factories import the generators when called, so
reading the registry needs no torch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from goalgan_core.errors import ConfigError


@dataclass(frozen=True)
class MethodSpec:
    name: str
    """``--method`` / ``run.method``."""
    legend: str
    """Its name in the paper's legends (the paper spells 'Asymetric')."""
    colour: str
    """Its colour in the figures: the paper's where it has one (matplotlib tab10)."""
    factory: Callable[[Any, Any], Any]
    """``factory(cfg, task) -> GoalGenerator``."""


def _goal_gan(rule: str):
    def factory(cfg, task):
        from goalgan_core.goals.goal_gan import GoalGANGenerator

        goals = cfg.goals
        radius = goals.replay_radius if goals.replay_radius is not None else task.epsilon
        return GoalGANGenerator(task.goal_low, task.goal_high, goals, radius, rule)

    return factory


def _uniform(feasible: bool):
    def factory(cfg, task):
        from goalgan_core.goals.uniform import UniformGoals

        n = cfg.goals.n_new_goals + cfg.goals.n_old_goals
        return UniformGoals(task.goal_low, task.goal_high, n, sampler=task.sample_feasible if feasible else None)

    return factory


def _oracle(cfg, task):
    from goalgan_core.goals.oracle import OracleGoals

    return OracleGoals(cfg.oracle, cfg.goals.r_min, cfg.goals.r_max)


def _sagg_riac(cfg, task):
    from goalgan_core.goals.sagg_riac import SaggRiacGoals

    return SaggRiacGoals(task.goal_low, task.goal_high, cfg.sagg)


def _self_play(cfg, task):
    from goalgan_core.goals.self_play import SelfPlayGoals

    return SelfPlayGoals(cfg.selfplay, cfg.trpo)


METHOD_SPECS = (
    MethodSpec("goal-gan", "Goal GAN (ours)", "tab:red", _goal_gan("goid")),
    MethodSpec("goal-gan-true-label", "Goal GAN true label", "tab:cyan", _goal_gan("goid")),
    MethodSpec("goal-gan-progress", "Goal GAN progress", "tab:olive", _goal_gan("progress")),
    MethodSpec("gan-fit-all", "GAN fit all", "tab:purple", _goal_gan("all")),
    MethodSpec("uniform", "Uniform Sampling", "tab:green", _uniform(False)),
    MethodSpec("uniform-l2", "Uniform Sampling with L2 loss", "tab:pink", _uniform(False)),
    MethodSpec("sagg-riac", "SAGG-RIAC", "tab:orange", _sagg_riac),
    MethodSpec("self-play", "Asymmetric Self-play", "tab:blue", _self_play),
    MethodSpec("oracle", "Rejection Sampling (oracle)", "tab:grey", _oracle),
    MethodSpec("oracle-feasible", "Oracle (uniform feasible)", "tab:grey", _uniform(True)),
)
"""Goal GAN's variants differ in the label rule their GAN trains with (true label: where the GOID
labels come from, ``goals.label_source``, set by ``profiles.method_values``)."""
METHODS_BY_NAME = {spec.name: spec for spec in METHOD_SPECS}


def method_spec(name: str) -> MethodSpec:
    if name not in METHODS_BY_NAME:
        raise ConfigError(f"method {name!r} is unknown; choose one of {', '.join(METHODS_BY_NAME)}")
    return METHODS_BY_NAME[name]
