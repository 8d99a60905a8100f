"""The task registry: one declarative spec per task, and user tasks as plugins.

A ``TaskSpec`` says how to build a task (``factory(env_cfg, eval_cfg) -> GoalTask``), which
profile table fills its hyperparameters (``family``), which arguments it takes, its budget rules
and the cost estimate a sweep's ``--dry-run`` uses. ``make_task``, the profiles and
``goalgan sweep`` read it, so adding a task means adding one spec (and, for a built-in with a
gymnasium id, its line in ``envs.builtins.ENV_IDS``).

Users add tasks three ways; each is recorded in ``config.json`` as ``env.name``, so a resumed run,
a sweep worker or a Ray task builds the same task again:

* ``register_task(name, factory)`` in their own code (the process that resumes must register it
  again: the error says so);
* ``--env module:factory``: ``factory`` imported from ``module`` in every process;
* ``--env gym:ENV_ID``: any registered gymnasium goal env through ``envs.gym_adapter``
  (``gym:module:ENV_ID`` imports ``module`` first, as ``gymnasium.make`` does).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

from goalgan_core.config import EnvConfig, EvalConfig
from goalgan_core.envs.base import GoalTask
from goalgan_core.envs.builtins import BUILDERS
from goalgan_core.errors import ConfigError, GoalGANError

FAMILIES = ("maze", "point-nd", "ant-maze", "free-ant", "generic")
"""Rows of the profile tables (``profiles.PROFILE_TABLES``): the point-mass mazes, the N-dim point
mass, the Ant in a maze, the Ant on a plane, and ``generic`` for tasks the profiles know nothing
about (the profile's algorithm values only; horizons and the like come from the task's
``defaults``)."""
ANT_FAMILIES = ("ant-maze", "free-ant")
"""Rows of the Ant tasks (their own reduced scales, contact forces)."""


@dataclass(frozen=True)
class TaskSpec:
    name: str
    """The ``--env`` / ``env.name`` of the task."""
    factory: Callable[..., Any]
    """``factory(env_cfg, eval_cfg) -> GoalTask``."""
    family: str = "generic"
    """Which profile table fills its hyperparameters (``FAMILIES``)."""
    description: str = ""
    defaults: dict[str, Any] = field(default_factory=dict)
    """Dotted config values of this task, applied after the profile's (e.g. its horizon)."""
    takes_dim: bool = False
    """``--dim`` applies (the N-dim point mass)."""
    takes_maze_file: bool = False
    """``--maze-file`` applies."""
    needs_maze_file: bool = False
    in_sweeps: bool = True
    """Can be swept without per-run arguments."""
    paper_budget_at_quick: Optional[int] = None
    """Outer iterations of the quick scale when it runs the paper's per-iteration budget."""
    seconds_per_iteration: float = 6.0
    """Fallback cost of an outer iteration for ``goalgan sweep --dry-run`` when the results tree
    holds no finished run of the task: measured on the 2-core development machine (quick scale,
    code profile, one run per core)."""


BUILTIN_TASKS = (
    TaskSpec("point-maze", BUILDERS["point-maze"], "maze", "point mass in the U-maze", seconds_per_iteration=6.0),
    TaskSpec("multi-path-maze", BUILDERS["multi-path-maze"], "maze", "point mass in the multi-path maze",
             paper_budget_at_quick=100, seconds_per_iteration=6.0),
    TaskSpec("maze", BUILDERS["maze"], "maze", "point mass in a maze file", takes_maze_file=True,
             needs_maze_file=True, in_sweeps=False, seconds_per_iteration=6.0),
    TaskSpec("point-nd", BUILDERS["point-nd"], "point-nd", "N-dim point mass", takes_dim=True,
             paper_budget_at_quick=100, seconds_per_iteration=2.3),
    TaskSpec("free-ant", BUILDERS["free-ant"], "free-ant", "MuJoCo Ant on a plane, goals in [-5, 5]^2",
             seconds_per_iteration=28.0),
    TaskSpec("ant-maze", BUILDERS["ant-maze"], "ant-maze", "MuJoCo Ant in the U-maze (or a maze file)",
             takes_maze_file=True, seconds_per_iteration=42.0),
)
TASKS: dict[str, TaskSpec] = {spec.name: spec for spec in BUILTIN_TASKS}


def register_task(name: str, factory: Callable[..., Any], family: str = "generic",
                  defaults: Optional[dict[str, Any]] = None, description: str = "") -> TaskSpec:
    """Register a user task: ``factory(env_cfg, eval_cfg)`` returns a ``GoalTask`` (for a
    gymnasium goal env, ``envs.gym_adapter.GymGoalTask``). Then ``build_config(env=name)``,
    ``goalgan run --env name`` (in a process that registered it) and sweeps use it."""
    if not name or ":" in name or "/" in name:
        raise ConfigError(f"task name {name!r} is not usable (':' and '/' are reserved); use letters, digits and '-'")
    if name in TASKS and TASKS[name].factory is not factory:
        raise ConfigError(f"task {name!r} is registered already; choose another name")
    if family not in FAMILIES:
        raise ConfigError(f"family {family!r} is unknown; choose one of {', '.join(FAMILIES)}")
    spec = TaskSpec(name, factory, family, description, defaults=dict(defaults or {}))
    TASKS[name] = spec
    return spec


def task_spec(name: str) -> TaskSpec:
    """The spec of a registered task, a ``module:factory`` plugin or a ``gym:ENV_ID`` env."""
    if name in TASKS:
        return TASKS[name]
    if name.startswith("gym:"):
        return _gym_spec(name)
    if ":" in name:
        module, _, attr = name.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as err:
            raise ConfigError(f"env {name!r}: cannot import {attr!r} from module {module!r} ({err}); "
                              f"check the module is importable here (PYTHONPATH)") from None
        if not callable(factory):
            raise ConfigError(f"env {name!r}: {module}.{attr} is not a callable factory(env_cfg, eval_cfg)")
        return TaskSpec(name, factory, "generic", f"plugin {name}")
    raise ConfigError(f"env {name!r} is unknown; choose one of {', '.join(TASKS)}, or use module:factory, "
                      f"gym:ENV_ID, or goalgan_core.register_task in this process")


def _gym_spec(name: str) -> TaskSpec:
    from goalgan_core.envs.gym_adapter import gym_task_defaults, make_gym_task

    env_id = name[len("gym:"):]
    return TaskSpec(name, lambda env, evaluation: make_gym_task(env_id, env, evaluation), "generic",
                    f"gymnasium env {env_id}", defaults=gym_task_defaults(env_id), in_sweeps=True,
                    seconds_per_iteration=30.0)


def check_env(env: EnvConfig, spec: Optional[TaskSpec] = None) -> TaskSpec:
    """The checks of an ``EnvConfig`` that need its task's spec (looked up unless given); returns
    the spec."""
    spec = spec or task_spec(env.name)
    if spec.needs_maze_file and env.maze_file is None:
        raise ConfigError(f"env {env.name!r} needs a maze file; pass --maze-file FILE")
    if env.maze_file is not None and not spec.takes_maze_file:
        raise ConfigError(f"env.maze_file is only for envs 'maze' and 'ant-maze' (got env {env.name!r})")
    if env.contact_forces and spec.family not in ANT_FAMILIES:
        raise ConfigError(f"env.contact_forces is only for the Ant tasks (got env {env.name!r})")
    return spec


def make_task(env: EnvConfig, evaluation: EvalConfig | None = None) -> GoalTask:
    """Build the batched task an ``EnvConfig`` names: built-in, registered, plugin or gymnasium.
    A user's factory that raises is a one-line error naming the task (a built-in's is a bug: its
    traceback is kept)."""
    spec = check_env(env)
    try:
        task = spec.factory(env, evaluation or EvalConfig())
    except GoalGANError:
        raise
    except Exception as err:
        if spec in BUILTIN_TASKS:
            raise
        detail = " ".join(str(err).split()) or "no message"
        raise ConfigError(f"env {env.name!r}: its factory raised {type(err).__name__} ({detail})") from None
    task.only_feasible = env.only_feasible
    return task
