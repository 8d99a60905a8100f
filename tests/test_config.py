import json

import pytest

from goalgan_core.config import ExperimentConfig
from goalgan_core.profiles import build_config
from goalgan_core.errors import ConfigError


SUPPLEMENT_STATES = {
    "trpo.gamma": 0.998, "trpo.gae_lambda": 0.995,          # B.5: discount 0.998, GAE lambda 0.995
    "trpo.batch_size": 100, "trpo.batch_unit": "episodes",  # B.5: 100 episodes per TRPO iteration
    "goals.generator_hidden": (128, 128),                   # A.1: generator 2 x 128 ReLU
    "goals.discriminator_hidden": (256, 256),               # A.1: discriminator 2 x 256 ReLU
    "goals.gan_iterations": 200, "goals.goal_noise": 1.0,   # A.1: 200 iterations; unit-variance noise
    "goals.n_new_goals": 200, "goals.n_old_goals": 100,     # A.1: 2/3 new goals, 1/3 replay of 300
    "goals.r_min": 0.1, "goals.r_max": 0.9,                 # paper §4: R_min, R_max
    "trpo.max_kl": 0.01, "run.outer_iterations": 300,
}
"""What the paper's supplement states (sections in the comments), for every built-in task."""

CODE_LAUNCHERS = {
    "point-maze": {"trpo.batch_size": 20000, "trpo.gamma": 0.99, "trpo.gae_lambda": 1.0, "env.horizon": 200,
                   "goals.goal_noise": 0.5, "goals.replay_on_policy": 10000, "goals.gan_iterations": 300,
                   "policy.hidden_sizes": (64, 64), "policy.learn_std": False},   # maze/maze_gan.py
    "point-nd": {"env.horizon": 200, "trpo.gamma": 0.995, "goals.pretrain_iterations": 30,
                 "goals.gan_iterations": 100, "goals.label_source": "rollouts", "run.outer_iterations": 100,
                 "eval.n_goals": 50, "eval.n_rollouts": 1, "eval.fresh_goals": True},     # point_nd/goal_point_nd_gan.py
    "free-ant": {"trpo.batch_size": 100000, "env.horizon": 500, "goals.goal_noise": 0.3,
                 "goals.gan_iterations": 250, "goals.replay_on_policy": 0},        # goal_ant/ant_gan.py
    "ant-maze": {"trpo.batch_size": 100000, "env.horizon": 500, "goals.goal_noise": 0.5,
                 "goals.replay_on_policy": 10000},                                 # maze_ant/maze_ant_gan.py
}
"""Values of the authors' launchers (rllab-curriculum, curriculum/experiments/goals/...)."""


def _value(cfg, key):
    section, name = key.split(".")
    return getattr(getattr(cfg, section), name)


@pytest.mark.parametrize("env", ["point-maze", "multi-path-maze", "free-ant", "ant-maze"])
def test_supplement_profile_gives_what_the_supplement_states(env):
    cfg = build_config(env, scale="paper", profile="supplement")
    assert cfg.run.profile == "supplement"
    assert {k: _value(cfg, k) for k in SUPPLEMENT_STATES} == SUPPLEMENT_STATES
    assert cfg.goals.replay_radius is None  # novelty radius = the success epsilon


def test_the_default_profile_is_the_one_the_shipped_runs_used():
    """A command without --profile must give the numbers of the committed figures and reports."""
    import json
    from pathlib import Path

    shipped = {json.loads(p.read_text())["config"]["run"]["profile"]
               for p in (Path(__file__).parents[1] / "results" / "quick").rglob("config.json")}
    assert shipped == {build_config("point-maze").run.profile}


@pytest.mark.parametrize("env", sorted(CODE_LAUNCHERS))
def test_code_profile_gives_the_authors_launcher_values(env):
    cfg = build_config(env, profile="code", scale="paper", **({"dim": 4} if env == "point-nd" else {}))
    assert {k: _value(cfg, k) for k in CODE_LAUNCHERS[env]} == CODE_LAUNCHERS[env]


def test_code_profile_fixes_the_policy_std_of_the_ndim_baselines_as_their_launcher_does():
    """point_nd/goal_point_nd_trpo.py (uniform and feasible-uniform goals) builds its policy with
    learn_std=False; point_nd/goal_point_nd_gan.py (Goal GAN) with learn_std=True."""
    std = {method: build_config("point-nd", method=method, profile="code", scale="paper", dim=3).policy.learn_std
           for method in ("uniform", "oracle-feasible", "goal-gan")}
    assert std == {"uniform": False, "oracle-feasible": False, "goal-gan": True}
    assert build_config("point-nd", method="uniform", profile="supplement", scale="paper", dim=3).policy.learn_std


def test_code_profile_counts_ndim_goals_near_the_slab_as_reached_except_where_it_cannot_matter():
    """The N-dim launcher's first runs had no feasibility check (docs/fidelity.md item 11): the
    goal-proposing methods run without it. The feasible-uniform oracle keeps it, which is the
    same run: every goal it draws is feasible, so ``reachable`` is all-true either way."""
    import numpy as np

    from goalgan_core.tasks import make_task

    assert not any(build_config("point-nd", method=method, profile="code", scale="paper", dim=6).env.only_feasible
                   for method in ("goal-gan", "gan-fit-all", "uniform"))
    for only_feasible in ("true", "false"):
        task = make_task(build_config("point-nd", method="oracle-feasible", profile="code", dim=6,
                                      overrides={"env.only_feasible": only_feasible}).env)
        assert task.reachable(task.sample_feasible(2000, np.random.default_rng(0))).all()
    assert build_config("point-maze", profile="code").env.only_feasible


def test_a_user_task_gets_the_profiles_algorithm_values_but_not_the_mazes_dynamics():
    """A task the profiles do not know (family 'generic') must not silently inherit the maze's
    horizon or accelerations: those keep the field defaults unless the task sets them."""
    from goalgan_core.config import EnvConfig
    from goalgan_core.tasks import make_task
    from goalgan_core.tasks import TASKS, register_task

    register_task("generic-test-task", lambda env_cfg, eval_cfg: make_task(EnvConfig()),
                  defaults={"env.horizon": 77})
    try:
        for profile in ("supplement", "code"):
            user = build_config("generic-test-task", profile=profile, scale="paper")
            maze = build_config("point-maze", profile=profile, scale="paper")
            assert user.env.horizon == 77
            assert user.env.accel_max == EnvConfig().accel_max  # code maze: 4.8; not inherited
            assert (user.trpo, user.goals.goal_noise) == (maze.trpo, maze.goals.goal_noise)
    finally:
        TASKS.pop("generic-test-task", None)


def test_docs_profile_tables_are_the_generated_ones():
    from pathlib import Path

    from goalgan_core.profiles import profile_tables_markdown

    doc = (Path(__file__).parents[1] / "docs" / "profiles.md").read_text()
    start, end = "<!-- profile tables: generated -->\n", "<!-- end of generated profile tables -->"
    assert doc[doc.index(start) + len(start):doc.index(end)] == profile_tables_markdown(), \
        "docs/profiles.md is stale: paste the output of `goalgan config --profiles` between its markers"


def test_quick_scale_runs_ndim_and_multipath_at_the_paper_budget():
    """The default figures' N-dim and multi-path runs: the paper's per-iteration budget, 100
    outer iterations; only the scale label differs from ``--scale paper`` (N-dim: identical)."""
    import dataclasses

    for profile in ("code", "supplement"):
        quick = build_config("point-nd", profile=profile, scale="quick", dim=5)
        paper = build_config("point-nd", profile=profile, scale="paper", dim=5)
        assert dataclasses.replace(quick.run, scale="paper") == paper.run
        assert (quick.trpo, quick.goals, quick.env, quick.eval) == (paper.trpo, paper.goals, paper.env, paper.eval)
        mp_quick = build_config("multi-path-maze", profile=profile, scale="quick")
        mp_paper = build_config("multi-path-maze", profile=profile, scale="paper")
        assert mp_quick.run.outer_iterations == 100 and mp_paper.run.outer_iterations == 300
        assert (mp_quick.trpo, mp_quick.goals) == (mp_paper.trpo, mp_paper.goals)
    maze = build_config("point-maze", profile="code", scale="quick")  # the U-maze keeps the reduced budget
    assert maze.run.outer_iterations == 60 and maze.goals.gan_iterations == 100


def test_overrides_are_parsed_to_field_types():
    cfg = build_config("point-maze", overrides={"trpo.max_kl": "0.02", "policy.hidden_sizes": "64,64",
                                                "policy.learn_std": "false", "goals.replay_radius": "none"})
    assert cfg.trpo.max_kl == 0.02 and cfg.policy.hidden_sizes == (64, 64)
    assert cfg.policy.learn_std is False and cfg.goals.replay_radius is None


def test_config_round_trips_through_json_dict():
    cfg = build_config("point-nd", dim=3, scale="smoke")
    assert ExperimentConfig.from_dict(cfg.to_dict()) == cfg


@pytest.mark.parametrize("kwargs, message", [
    ({"env": "moon-maze"}, "env 'moon-maze' is unknown"),
    ({"method": "magic"}, "run.method='magic' is unknown"),
    ({"scale": "huge"}, "scale 'huge' is unknown"),
    ({"overrides": {"trpo.max_kl": "big"}}, "trpo.max_kl='big' must be a number"),
    ({"overrides": {"trpo.max_kl": "2"}}, r"trpo.max_kl=2.0 must be in \(0, 1\)"),
    ({"overrides": {"trpo.cg_iters": "1.5"}}, "must be an integer"),
    ({"overrides": {"trpo.nope": "1"}}, "unknown key 'nope'"),
    ({"overrides": {"nosection.x": "1"}}, "unknown section 'nosection'"),
    ({"overrides": {"max_kl": "1"}}, "must look like section.key"),
    ({"overrides": {"goals.r_min": "0.95"}}, "need 0 <= r_min < r_max <= 1"),
    ({"dim": 3}, "--dim is only for env point-nd"),
    ({"env": "maze"}, "needs a maze file"),
])
def test_bad_values_raise_one_line_config_errors(kwargs, message):
    with pytest.raises(ConfigError, match=message) as err:
        build_config(**kwargs)
    assert "\n" not in str(err.value)


def test_config_list_names_every_set_key_with_its_type_default_and_doc(capsys):
    import dataclasses

    from goalgan_core.cli import main
    from goalgan_core.config import ExperimentConfig, resolve_key

    assert main(["config", "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    listed = {line.split()[0] for line in lines}
    every = {f"{s.name}.{f.name}" for s in dataclasses.fields(ExperimentConfig)
             for f in dataclasses.fields(type(getattr(ExperimentConfig(), s.name)))}
    assert listed == every
    for key in every:
        resolve_key(key)  # each listed key is accepted by --set
    undocumented = [line.split()[0] for line in lines if len(line.split("default", 1)[1].split()) < 2]
    assert not undocumented, f"fields without a docstring: {undocumented}"
    assert main(["config", "--env", "point-nd", "--dim", "3", "--profile", "code", "--set", "trpo.max_kl=0.02"]) == 0
    resolved = json.loads(capsys.readouterr().out)
    assert resolved["env"]["dim"] == 3 and resolved["trpo"]["max_kl"] == 0.02


def test_every_bound_in_field_metadata_is_enforced_with_a_message_naming_key_and_bound():
    """Property: for each numeric bound a field declares, its default passes and a value just
    past the bound is refused in one line that names the key and repeats the bound."""
    import dataclasses
    import re

    from goalgan_core.config import ExperimentConfig

    checked = 0
    for section in dataclasses.fields(ExperimentConfig):
        cls = type(getattr(ExperimentConfig(), section.name))
        for f in dataclasses.fields(cls):
            rule = f.metadata.get("rule")
            bound = re.fullmatch(r"must be (>=|>) (\S+)|must be in ([\[(])(\S+), (\S+)([\])])", rule.says) if rule else None
            if bound is None:
                continue
            if bound.group(1):
                bad = float(bound.group(2)) - (1 if bound.group(1) == ">=" else 0)
            else:
                low = float(bound.group(4))
                bad = low - (1 if bound.group(3) == "[" else 0)
            if isinstance(f.default, int):
                bad = int(bad)
            with pytest.raises(ConfigError) as err:
                cls(**{f.name: bad})
            assert str(err.value).startswith(f"{section.name}.{f.name}=") and rule.says in str(err.value)
            checked += 1
    assert checked >= 50


@pytest.mark.parametrize("section, key, value, text", [
    ("policy", "hidden_sizes", [64, 64], "64,64"), ("goals", "replay_radius", None, "none"),
    ("goals", "replay_radius", 0.3, "0.3"), ("policy", "learn_std", False, "false"),
    ("trpo", "cg_iters", 12, "12"), ("env", "maze_file", None, "null"),
])
def test_json_values_and_set_text_convert_to_the_same_field_value(section, key, value, text):
    from goalgan_core.config import ExperimentConfig

    from_json = ExperimentConfig.from_dict({section: {key: value}})
    from_text = ExperimentConfig.from_dict({section: {key: text}})
    assert from_json == from_text
    assert getattr(getattr(from_json, section), key) == (tuple(value) if isinstance(value, list) else value)


def test_build_config_looks_its_task_up_once(monkeypatch):
    """A gym: or module:factory task resolves its id or imports its module when its spec is looked
    up, so build_config does that once and passes the spec down."""
    from goalgan_core import profiles, tasks

    calls = []
    real = tasks.task_spec
    monkeypatch.setattr(profiles, "task_spec", lambda name: calls.append(name) or real(name))
    monkeypatch.setattr(tasks, "task_spec", lambda name: calls.append(name) or real(name))
    build_config("gym:goalgan/PointMaze-v0", "uniform", scale="smoke")
    assert calls == ["gym:goalgan/PointMaze-v0"]
