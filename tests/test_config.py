import json

import pytest

from goalgan_core.config import ExperimentConfig
from goalgan_core.profiles import build_config
from goalgan_core.errors import ConfigError


def test_supplement_is_the_default_profile_with_its_values():
    cfg = build_config("point-maze", scale="paper")
    assert cfg.run.profile == "supplement"
    assert cfg.trpo.gamma == 0.998 and cfg.trpo.gae_lambda == 0.995
    assert cfg.trpo.batch_size == 100 and cfg.trpo.batch_unit == "episodes"
    assert cfg.policy.hidden_sizes == (64, 64) and not cfg.policy.learn_std  # maze: code value
    assert cfg.goals.lsgan_c == 1.0 and cfg.goals.replay_radius is None  # novelty radius = epsilon
    nd = build_config("point-nd", scale="paper", dim=3)
    assert nd.policy.hidden_sizes == (32, 32) and nd.policy.learn_std and nd.goals.replay_on_policy == 0
    assert cfg.goals.generator_hidden == (128, 128) and cfg.goals.discriminator_hidden == (256, 256)
    assert cfg.goals.gan_iterations == 200 and cfg.goals.goal_noise == 1.0
    assert cfg.env.horizon == 400 and cfg.env.accel_max == 5.0
    assert cfg.run.outer_iterations == 300


def test_code_profile_values_per_environment():
    maze = build_config("point-maze", profile="code", scale="paper")
    assert maze.trpo.batch_size == 20000 and maze.trpo.batch_unit == "steps"
    assert maze.trpo.gamma == 0.99 and maze.trpo.gae_lambda == 1.0
    assert maze.policy.hidden_sizes == (64, 64) and not maze.policy.learn_std
    assert maze.goals.lsgan_c == 1.0 and maze.goals.discriminator_leaky_slope == 0.1
    assert maze.goals.replay_radius == 0.3 and maze.goals.replay_on_policy == 10000
    nd = build_config("point-nd", profile="code", scale="paper", dim=4)
    assert nd.env.dim == 4 and nd.env.horizon == 200 and nd.env.accel_max == 2.0
    assert nd.trpo.gamma == 0.995 and nd.goals.label_source == "rollouts"
    assert nd.run.outer_iterations == 100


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
