"""Goal generators (Goal GAN and baselines) behind one interface; see base.GoalGenerator."""

from __future__ import annotations

import importlib
from typing import Callable, Optional

from goalgan_core.config import ExperimentConfig
from goalgan_core.envs.base import GoalTask
from goalgan_core.errors import ConfigError, GoalGANError
from goalgan_core.methods import PLUGIN_COLOUR, UNKNOWN, MethodSpec, add_method, is_plugin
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
    "alp-gmm-informed": _teacher(AlpGmmGoals),  # teacher.random_source = "achieved" (profiles.METHOD_SWITCHES)
    "riac-informed": _teacher(RiacGoals),
}
"""What each method of ``goalgan_core.methods`` builds: ``build(cfg, task) -> GoalGenerator``."""

Factory = Callable[[ExperimentConfig, GoalTask], object]

USER_GENERATORS: dict[str, Factory] = {}
"""The factories of the methods registered in this process (``register_method``)."""


def register_method(name: str, factory: Factory, legend: Optional[str] = None, colour: Optional[str] = None
                    ) -> MethodSpec:
    """Register a user's goal generator, as ``register_task`` registers a task: ``factory(cfg,
    task)`` returns a ``GoalGenerator`` (or any object with its ``sample(rng)`` and ``update(outcomes,
    visited, rng)``), which gets the ``TeacherContext`` the built-in teachers get. Then
    ``build_config(method=name)`` and ``goalgan run --method name`` in this process use it, and the
    figures draw it under ``legend`` in ``colour``. ``config.json`` records the name, so the process
    that resumes must register it again; sweeps' and Ray's workers are processes of their own, so
    give them ``--method module:factory`` (imported in every process) instead."""
    if not callable(factory):
        raise ConfigError(f"register_method({name!r}): the factory must be callable as factory(cfg, task)")
    if name in USER_GENERATORS and USER_GENERATORS[name] is not factory:
        raise ConfigError(f"method {name!r} is registered already; choose another name")
    spec = MethodSpec(name, legend or name, colour or PLUGIN_COLOUR, "user")
    add_method(spec)
    USER_GENERATORS[name] = factory
    return spec


def method_factory(name: str) -> Factory:
    """The factory a method name builds with: a built-in's, a registered one's, or a plugin's
    ``module:factory`` imported (a one-line error where it cannot be)."""
    if name in GENERATORS:
        return GENERATORS[name]
    if name in USER_GENERATORS:
        return USER_GENERATORS[name]
    if is_plugin(name):
        module, _, attr = name.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as err:
            raise ConfigError(f"method {name!r}: cannot import {attr!r} from module {module!r} ({err}); "
                              "check the module is importable here (PYTHONPATH)") from None
        if not callable(factory):
            raise ConfigError(f"method {name!r}: {module}.{attr} is not a callable factory(cfg, task)")
        return factory
    raise ConfigError(f"method {name!r} {UNKNOWN}; a registered method must be registered again in the "
                      "process that runs or resumes it")


class _Adopted(GoalGenerator):
    """A user's object with ``sample`` and ``update`` but not the rest of ``GoalGenerator``: its
    other methods where it has them, the base class's defaults where not."""

    def __init__(self, inner: object) -> None:
        self.inner = inner

    def _call(self, name: str, *args, default=None):
        method = getattr(self.inner, name, None)
        return method(*args) if callable(method) else default

    def bind(self, context: TeacherContext) -> None:
        super().bind(context)
        self._call("bind", context)

    def initialize(self, visited, rng):
        return self._call("initialize", visited, rng) or {}

    def sample(self, rng):
        return self.inner.sample(rng)

    def update(self, outcomes, visited, rng):
        return self.inner.update(outcomes, visited, rng) or {}

    def snapshot(self):
        return self._call("snapshot") or {}

    @property
    def replay_size(self) -> int:
        return int(getattr(self.inner, "replay_size", 0))

    def state_dict(self):
        return self._call("state_dict") or {}

    def load_state_dict(self, state) -> None:
        self._call("load_state_dict", state)


def make_generator(cfg: ExperimentConfig, task: GoalTask) -> GoalGenerator:
    """The goal generator a config names (``run.method``), for a task's goal space: a built-in's,
    a registered method's or a ``module:factory`` plugin's. A user's factory that raises, or
    returns an object without ``sample``/``update``, is a one-line error naming the method."""
    name = cfg.run.method
    factory = method_factory(name)
    if name in GENERATORS:
        return factory(cfg, task)
    try:
        generator = factory(cfg, task)
    except GoalGANError:
        raise
    except Exception as err:
        detail = " ".join(str(err).split()) or "no message"
        raise ConfigError(f"method {name!r}: its factory raised {type(err).__name__} ({detail})") from None
    missing = [m for m in ("sample", "update") if not callable(getattr(generator, m, None))]
    if missing:
        raise ConfigError(f"method {name!r}: its factory returned a {type(generator).__name__}, which has no "
                          f"{' or '.join(missing)} method; return a goalgan_core.goals.base.GoalGenerator")
    return generator if isinstance(generator, GoalGenerator) else _Adopted(generator)


__all__ = ["register_method", "GoalGenerator", "GoalOutcomes", "TeacherContext", "GoalGANGenerator", "OracleGoals", "SaggRiacGoals",
           "SelfPlayGoals", "UniformGoals", "AlpGmmGoals", "CovarGmmGoals", "RiacGoals", "MegaGoals", "make_generator"]
