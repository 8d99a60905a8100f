"""Profiles and scales: the values that fill ExperimentConfig, and ``build_config``.

Two *profiles* give the algorithmic values, one table each (``PROFILE_TABLES``; docs/profiles.md
prints them, ``goalgan config --profiles``):

* ``supplement``: the values written in the paper's supplement (B.3-B.5, A.1):
  gamma 0.998 / lambda 0.995, 100 episodes per TRPO iteration, 400-step episodes with up to
  5 m/s^2, generator 128-128 / discriminator 256-256 ReLU, 200 GAN iterations, unit-variance
  goal noise, replay novelty radius = the success epsilon, N-dim policy 32-32 tanh; where the
  supplement is silent, the code's value (``_SUPPLEMENT``).
* ``code`` (the default, ``config.DEFAULT_PROFILE``): the values of the authors' code
  (rllab-curriculum): per environment, e.g. point maze
  policy 64-64 with fixed std, gamma 0.99 / lambda 1, 20 000 steps per TRPO iteration, generator
  256-256 ReLU / discriminator 128-128 leaky ReLU, 300 GAN iterations, goal noise 0.5, novelty
  radius 0.3, on-policy states into the replay, c=1, 200-step training episodes (the U-maze
  launcher's; test episodes 400); N-dim: 200-step episodes, 2 m/s^2, labels from 3 new rollouts,
  goals normalised for the GAN by the box's half-width, 50 fresh test goals per evaluation, goals
  within epsilon of the feasible box counted as reached (``env.only_feasible``).
  Where the authors' history or launchers leave a value open, the choice is measured
  (docs/fidelity.md).

Three *scales* set only budgets: ``smoke`` (seconds, CI), ``quick`` (minutes on a laptop core;
the paper's budget for the N-dim point mass and the multi-path maze, ``PAPER_BUDGET_AT_QUICK``),
``paper`` (the paper's budgets). Resolution order: field defaults <- profile <- scale <- ``--set``.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Optional

from goalgan_core.config import DEFAULT_PROFILE, PROFILES, SCALES, ExperimentConfig, resolve_key
from goalgan_core.tasks import ANT_FAMILIES, BUILTIN_TASKS, FAMILIES, TaskSpec, check_env, task_spec
from goalgan_core.errors import ConfigError

_SUPPLEMENT = {
    "env.horizon": 400, "env.eval_horizon": 400, "env.accel_max": 5.0,
    "policy.hidden_sizes": (64, 64), "policy.learn_std": False,
    "trpo.gamma": 0.998, "trpo.gae_lambda": 0.995, "trpo.batch_size": 100, "trpo.batch_unit": "episodes",
    "goals.generator_hidden": (128, 128), "goals.discriminator_hidden": (256, 256),
    "goals.discriminator_leaky_slope": 0.0, "goals.gan_iterations": 200, "goals.pretrain_iterations": 200,
    "goals.goal_noise": 1.0, "goals.replay_radius": None, "goals.replay_on_policy": 10000,
    "goals.lsgan_c": 1.0, "goals.label_source": "trpo", "eval.n_rollouts": 3,
}
"""The supplement's values (B.3-B.5, A.1) as the point-mass mazes get them. Where it is silent,
the authors' code value (docs/profiles.md): LSGAN c = 1, fixed policy std and on-policy replay
states, and the policy size: B.5's 32-32 tanh policy is the N-dim point mass's ("accelerations in
the N dimensions"); with it the U-maze plateaus at coverage ~0.53 at the quick scale, so mazes use
the code's 64-64."""

_ANT = {
    "env.horizon": 500, "env.eval_horizon": 400, "policy.hidden_sizes": (64, 64), "policy.learn_std": True,
    "goals.label_source": "trpo", "goals.lsgan_c": 1.0,
    "eval.n_rollouts": 3, "eval.cell_resolution": 4,
}
"""Both profiles on the Ant (the authors' Ant launchers, goal_ant/ant_gan.py and
maze_ant/maze_ant_gan.py): 500-step episodes, 400-step coverage episodes, 64-64 tanh policy with
learned std (B.5's 32-32 describes the point mass), the linear value baseline (the code fits a
Gaussian MLP for Free Ant)."""

_CODE = {
    "trpo.batch_size": 20000, "trpo.batch_unit": "steps", "trpo.gamma": 0.99, "trpo.gae_lambda": 1.0,
    "goals.generator_hidden": (256, 256), "goals.discriminator_hidden": (128, 128),
    "goals.discriminator_leaky_slope": 0.1, "goals.goal_noise": 0.5, "goals.replay_radius": 0.3,
    "goals.lsgan_c": 1.0,
}
"""What the authors' launchers share (rllab-curriculum, curriculum/experiments/goals/)."""

_ANT_CODE = {
    **_ANT, **_CODE, "env.obs_extras": "rllab", "trpo.batch_size": 100000, "trpo.n_envs": 200,
    "trpo.overshoot": "episode", "goals.gan_iterations": 250, "goals.pretrain_iterations": 250,
}
_ANT_SUPPLEMENT = {
    **_ANT, "env.obs_extras": "supplement", "trpo.gamma": 0.998, "trpo.gae_lambda": 0.995,
    "trpo.batch_size": 100, "trpo.batch_unit": "episodes",
    "goals.generator_hidden": (128, 128), "goals.discriminator_hidden": (256, 256),
    "goals.discriminator_leaky_slope": 0.0, "goals.gan_iterations": 200, "goals.pretrain_iterations": 200,
    "goals.goal_noise": 1.0, "goals.replay_radius": None,
}

PROFILE_TABLES: dict[str, dict[str, dict[str, Any]]] = {
    "supplement": {
        "maze": _SUPPLEMENT,
        "point-nd": {**_SUPPLEMENT, "policy.hidden_sizes": (32, 32), "policy.learn_std": True,
                     "goals.replay_on_policy": 0},
        "ant-maze": {**_ANT_SUPPLEMENT, "goals.replay_on_policy": 10000},
        "free-ant": {**_ANT_SUPPLEMENT, "goals.replay_on_policy": 0},
    },
    "code": {
        "maze": {**_CODE, "env.horizon": 200, "env.eval_horizon": 400, "env.accel_max": 4.8,
                 "policy.hidden_sizes": (64, 64), "policy.learn_std": False,
                 "goals.gan_iterations": 300, "goals.pretrain_iterations": 300,
                 "goals.replay_on_policy": 10000, "goals.label_source": "trpo", "eval.n_rollouts": 3},
        "point-nd": {**_CODE, "env.horizon": 200, "env.eval_horizon": 200, "env.accel_max": 2.0,
                     "policy.hidden_sizes": (32, 32), "policy.learn_std": True, "trpo.gamma": 0.995,
                     "goals.gan_iterations": 100, "goals.pretrain_iterations": 30, "goals.replay_on_policy": 0,
                     "goals.label_source": "rollouts", "goals.gan_scale": "r", "env.only_feasible": False,
                     "eval.n_goals": 50, "eval.n_rollouts": 1, "eval.fresh_goals": True},
        "ant-maze": {**_ANT_CODE, "goals.goal_noise": 0.5, "goals.replay_on_policy": 10000},
        "free-ant": {**_ANT_CODE, "goals.goal_noise": 0.3, "goals.replay_on_policy": 0},
    },
}
"""One table per profile: the algorithmic values of each row (``tasks.FAMILIES``), as dotted
config keys over the field defaults. ``goalgan config --profiles`` prints them (docs/profiles.md)."""

GENERIC_KEYS = ("policy.", "trpo.", "goals.", "eval.n_rollouts")
"""What a profile gives a task of the ``generic`` row: the maze row's algorithm values (policy,
TRPO, goal generation), not the maze's episode lengths or accelerations."""


def family_values(profile: str, family: str) -> dict[str, Any]:
    """A profile's row for a task family (``generic``: the maze row's GENERIC_KEYS)."""
    if profile not in PROFILE_TABLES:
        raise ConfigError(f"profile {profile!r} is unknown; choose one of {', '.join(PROFILES)}")
    if family == "generic":
        return {k: v for k, v in PROFILE_TABLES[profile]["maze"].items() if k.startswith(GENERIC_KEYS)}
    return dict(PROFILE_TABLES[profile][family])


def profile_values(profile: str, spec: TaskSpec) -> dict[str, Any]:
    """Algorithmic values of a profile for a task, as dotted keys: the row of its family, then
    the task's own ``defaults``."""
    return {**family_values(profile, spec.family), **spec.defaults}


METHOD_SWITCHES: dict[str, dict[str, Any]] = {
    "uniform-l2": {"env.dist_reward_weight": 1.0},
    "goal-gan-true-label": {"goals.label_source": "rollouts"},
    "alp-gmm-informed": {"teacher.random_source": "achieved"},
    "riac-informed": {"teacher.random_source": "achieved"},
}
"""What defines a method beyond its generator, in every profile and task."""

SAGG_RIAC_CODE = {"sagg.mode3_sigma": 0.1, "sagg.competence": "success", "sagg.interest": "rllab_compat",
                  "sagg.mode_draw": "fixed_counts"}
SAGG_RIAC_TABLES: dict[str, dict[str, dict[str, Any]]] = {
    "supplement": {"point-nd": {"sagg.n_goals": 200}, "other": {"sagg.n_goals": 300}},
    "code": {"point-nd": {"sagg.n_goals": 200, "sagg.gmax": 100, **SAGG_RIAC_CODE},
             "other": {"sagg.n_goals": 300, "sagg.gmax": 500, **SAGG_RIAC_CODE}},
}
"""SAGG-RIAC's disputed choices (docs/methods.md): the supplement's value in the ``supplement``
profile, the authors' launchers' in ``code``; per profile, the N-dim row and every other task."""


BASELINE_TABLES: dict[str, dict[str, dict[str, dict[str, Any]]]] = {
    "supplement": {},
    "code": {"point-nd": {"uniform": {"policy.learn_std": False},
                          "oracle-feasible": {"policy.learn_std": False, "env.only_feasible": True}},
             "ant-maze": {"oracle": {"oracle.candidates": 70, "oracle.keep": 40, "trpo.inner_iterations": 3}},
             "free-ant": {"oracle": {"oracle.candidates": 300, "oracle.keep": 50, "trpo.inner_iterations": 3,
                                     "policy.learn_std": False}}},
}
"""Where a baseline's launcher differs from Goal GAN's, per profile and task family: the authors'
N-dim uniform and feasible-uniform runs (point_nd/goal_point_nd_trpo.py) fix the policy std,
their Goal GAN launcher learns it (docs/fidelity.md, item 5). The feasible-uniform oracle keeps
``only_feasible`` on: it draws feasible goals only, so the switch cannot change its runs. The Ant
oracle takes the labelling settings of the authors' Ant launchers: per round 10 candidates per
free cell of the Ant Maze (70) and at least 40 kept, 300 candidates and 50 kept on Free Ant (with
a fixed policy std there), and 3 TRPO iterations per outer iteration on both."""


def method_values(method: str, profile: str, spec: TaskSpec) -> dict[str, Any]:
    """Values a method implies (``METHOD_SWITCHES``) and its settings under a profile."""
    family = spec.family
    values = dict(METHOD_SWITCHES.get(method, {}))
    values.update(BASELINE_TABLES[profile].get(family, {}).get(method, {}))
    if method == "sagg-riac":
        rows = SAGG_RIAC_TABLES[profile]
        values.update(rows.get(family, rows["other"]))
    return values


def _cell(value: Any) -> str:
    if isinstance(value, tuple):
        return "-".join(str(v) for v in value)
    return "none" if value is None else str(value)


def profile_tables_markdown() -> str:
    """The profile tables as markdown, one per profile: a row per key any table sets, a column
    per family, each cell the value a task of that family gets (the field default where the
    table is silent)."""
    defaults = {f"{section}.{key}": value for section, fields in ExperimentConfig().to_dict().items()
                for key, value in fields.items()}
    families = [f for f in FAMILIES if f != "generic"]
    keys = sorted({k for table in PROFILE_TABLES.values() for row in table.values() for k in row},
                  key=list(defaults).index)
    out = []
    for profile, table in PROFILE_TABLES.items():
        out += [f"`{profile}`:", "", "| key | " + " | ".join(families) + " |", "| --- |" + " --- |" * len(families)]
        out += [f"| `{key}` | " + " | ".join(_cell(table[f].get(key, defaults[key])) for f in families) + " |"
                for key in keys]
        out.append("")
    return "\n".join(out)


PAPER_BUDGET_AT_QUICK = {spec.name: spec.paper_budget_at_quick for spec in BUILTIN_TASKS if spec.paper_budget_at_quick}
"""Tasks cheap enough to run at the paper's budget in the default (``quick``) figures: the
profile's per-iteration budget unchanged, for this many outer iterations (``TaskSpec``). N-dim:
the paper's 100 ("coverage after 100 itr"). Multi-path maze: the paper does not say how long its
runs were; 100 is the least its learning curves (supp. Fig. 12) can span; ``--scale paper`` runs
300 (the point-maze launcher's)."""


def _capped(key: str, cap: int):
    """The profile's value of ``key``, at most ``cap``."""
    return lambda base: min(int(base[key]), cap)


def _per_batch_unit(episodes: int, steps: int):
    """A TRPO batch size for batches counted in episodes or in env steps (the profile's unit)."""
    return lambda base: episodes if base.get("trpo.batch_unit", "episodes") == "episodes" else steps


SCALE_TABLES: dict[str, dict[str, dict[str, Any]]] = {
    "paper": {
        "point-nd": {"run.outer_iterations": 100},
        "default": {"run.outer_iterations": 300},
    },
    "quick": {
        # Same batches as the profile (smaller ones leave too few goals attempted twice to label);
        # fewer outer iterations, GAN iterations and replay insertions.
        "default": {
            "run.outer_iterations": 60, "goals.gan_iterations": _capped("goals.gan_iterations", 100),
            "goals.pretrain_iterations": _capped("goals.pretrain_iterations", 100), "goals.init_states": 5000,
            "goals.replay_on_policy": _capped("goals.replay_on_policy", 2000), "run.checkpoint_every": 10,
        },
        # TRPO batches of 20 000 steps instead of the code's 100 000 (the supplement's 100 episodes
        # kept), and 60 GAN + 30 replay goals per outer iteration instead of 200 + 100, so that the
        # ~250 episodes of an outer iteration still attempt each goal about 3 times (with 300 goals
        # most were attempted once and stayed unlabelled: docs/tasks.md); 40 outer iterations, 100
        # GAN iterations, 128 episodes side by side.
        "ant": {
            "run.outer_iterations": 40, "trpo.batch_size": _per_batch_unit(100, 20000), "trpo.n_envs": 128,
            "goals.n_new_goals": 60, "goals.n_old_goals": 30, "goals.gan_iterations": 100,
            "goals.pretrain_iterations": 100, "goals.init_states": 5000, "run.checkpoint_every": 5,
        },
    },
    "smoke": {
        "default": {
            "run.outer_iterations": 4, "trpo.inner_iterations": 2, "trpo.batch_size": _per_batch_unit(30, 6000),
            "goals.n_new_goals": 40, "goals.n_old_goals": 20, "goals.gan_iterations": 30,
            "goals.pretrain_iterations": 30, "goals.init_states": 1000,
            "goals.replay_on_policy": _capped("goals.replay_on_policy", 500),
            "eval.cell_resolution": 2, "eval.n_goals": 20, "eval.n_rollouts": 2, "run.checkpoint_every": 2,
            "oracle.candidates": 40, "oracle.keep": 10, "oracle.max_rounds": 3,
            "sagg.n_goals": 60, "sagg.gmax": 20, "sagg.zeta": 20, "selfplay.n_goals": 40,
            "teacher.riac_max_region": 20,
        },
        # 100-step episodes, tiny batches
        "ant": {
            "run.outer_iterations": 3, "trpo.inner_iterations": 2, "trpo.batch_size": _per_batch_unit(8, 1500),
            "env.horizon": 100, "env.eval_horizon": 100, "goals.n_new_goals": 20, "goals.n_old_goals": 10,
            "goals.gan_iterations": 20, "goals.pretrain_iterations": 20, "goals.init_states": 500,
            "goals.replay_on_policy": _capped("goals.replay_on_policy", 200),
            "eval.cell_resolution": 1, "eval.n_goals": 16, "eval.n_rollouts": 1, "run.checkpoint_every": 1,
            "oracle.candidates": 20, "oracle.keep": 5, "oracle.max_rounds": 2,
            "sagg.n_goals": 30, "sagg.gmax": 10, "sagg.zeta": 10, "selfplay.n_goals": 20,
            "teacher.riac_max_region": 10,
        },
    },
}
"""The budget of each scale, a row per group of tasks: ``ant`` (both Ant tasks, at the reduced
scales; at ``paper`` they run as every task does), ``point-nd`` (its paper budget is the paper's
100 outer iterations) and ``default``. A value is a number, or a function of the profile's values
(a cap on them, or a batch size for the profile's batch unit). At ``quick``, a task with
``TaskSpec.paper_budget_at_quick`` keeps the profile's per-iteration budget for that many outer
iterations instead (``PAPER_BUDGET_AT_QUICK``)."""


def scale_values(scale: str, spec: TaskSpec, base: dict[str, Any]) -> dict[str, Any]:
    """Budget overrides of a scale for a task (``SCALE_TABLES``), given the profile values ``base``."""
    if scale not in SCALE_TABLES:
        raise ConfigError(f"scale {scale!r} is unknown; choose one of {', '.join(SCALES)}")
    if scale == "quick" and spec.paper_budget_at_quick:
        return {"run.outer_iterations": spec.paper_budget_at_quick}
    rows = SCALE_TABLES[scale]
    row = rows["ant"] if spec.family in ANT_FAMILIES and "ant" in rows else rows.get(spec.family, rows["default"])
    return {key: value(base) if callable(value) else value for key, value in row.items()}


def build_config(
    env: str = "point-maze",
    method: str = "goal-gan",
    seed: int = 0,
    scale: str = "quick",
    profile: str = DEFAULT_PROFILE,
    dim: Optional[int] = None,
    maze_file: Optional[str] = None,
    overrides: Optional[dict[str, str]] = None,
) -> ExperimentConfig:
    """Resolve defaults <- profile <- scale <- overrides (strings from ``--set``) into a config.
    The task's spec is looked up once (a ``gym:`` or ``module:factory`` task resolves its id or
    imports its module there) and passed down; a ``module:factory`` method is imported too."""
    spec = task_spec(env)
    if profile not in PROFILES:
        raise ConfigError(f"profile {profile!r} is unknown; choose one of {', '.join(PROFILES)}")
    if scale not in SCALES:
        raise ConfigError(f"scale {scale!r} is unknown; choose one of {', '.join(SCALES)}")
    if dim is not None and not spec.takes_dim:
        raise ConfigError(f"--dim is only for env point-nd (got env {env!r}); drop --dim")
    if maze_file is not None and not spec.takes_maze_file:
        raise ConfigError(f"--maze-file is only for envs 'maze' and 'ant-maze' (got env {env!r}); use --env maze")
    values = profile_values(profile, spec)
    values.update(method_values(method, profile, spec))
    values.update(scale_values(scale, spec, values))
    values.update({"env.name": env, "run.method": method, "run.seed": seed,
                   "run.scale": scale, "run.profile": profile})
    if dim is not None:
        values["env.dim"] = dim
    if maze_file is not None:
        values["env.maze_file"] = maze_file
    data: dict[str, dict[str, Any]] = {f.name: {} for f in dataclasses.fields(ExperimentConfig)}
    for key, value in values.items():
        section, name = key.split(".")
        data[section][name] = value
    for key, text in (overrides or {}).items():
        section, name, _ = resolve_key(key)
        data[section][name] = text  # from_dict coerces it to the field's type
    cfg = ExperimentConfig.from_dict(data)
    check_env(cfg.env, spec)
    from goalgan_core.goals import method_factory

    method_factory(method)  # a plugin's module imported here, so a bad one is refused before a run starts
    return cfg


