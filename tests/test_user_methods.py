"""Your own teacher: ``register_method`` and ``--method module:factory``, the example teacher of
examples/near_half_teacher.py through the CLI, its resume, a sweep of it, and the one-line
errors of a bad factory."""

import sys

import numpy as np
import pytest

import goalgan_core
from goalgan_core.cli import main
from goalgan_core.errors import ConfigError
from goalgan_core.goals import make_generator
from goalgan_core.goals.base import GoalOutcomes, TeacherContext
from goalgan_core.methods import method_spec
from goalgan_core.results import RunStore
from goalgan_core.study.figures import repo_root

sys.path.insert(0, str(repo_root()))  # the examples/ of the checkout, as PYTHONPATH=. gives the CLI
from examples.near_half_teacher import NearHalfGoals, build  # noqa: E402

PLUGIN = "examples.near_half_teacher:build"


def _config(method: str):
    return goalgan_core.build_config("point-nd", method, dim=2, scale="smoke", profile="code")


def _task(cfg):
    from goalgan_core.tasks import make_task

    return make_task(cfg.env, cfg.eval)


def test_the_example_teacher_proposes_goals_near_those_of_success_rate_one_half():
    teacher = NearHalfGoals(np.zeros(2), np.ones(2), n_goals=200, explore=0.0, step=0.01)
    rng = np.random.default_rng(0)
    first = teacher.sample(rng)
    assert first.shape == (200, 2) and (first >= 0).all() and (first <= 1).all()  # nothing known: uniform
    goals = np.array([[0.1, 0.1], [0.5, 0.5], [0.9, 0.9], [0.2, 0.8]])
    rates = np.array([1.0, 0.5, 0.0, 0.45])  # the two near one half: (0.5, 0.5) and (0.2, 0.8)
    teacher.update(GoalOutcomes(goals, np.ones(4), rates, np.ones(4, bool), np.zeros(4, bool)), goals, rng)
    near = teacher.sample(rng)
    distance = np.min(np.linalg.norm(near[:, None] - goals[[1, 3]][None], axis=-1), axis=1)
    assert (distance < 0.05).all()  # steps of 1% of the width around the two seeds, never the others


def test_a_plugin_builds_through_make_generator_and_gets_the_teacher_context():
    cfg = _config(PLUGIN)
    assert cfg.run.method == PLUGIN and method_spec(PLUGIN).group == "user"
    task = _task(cfg)
    generator = make_generator(cfg, task)
    assert isinstance(generator, NearHalfGoals)
    generator.bind(TeacherContext(task, lambda: None, 4))
    assert generator.context.task is task


def test_register_method_names_a_teacher_for_build_config_and_the_figures():
    spec = goalgan_core.register_method("near-half-test", build, legend="Near one half", colour="tab:olive")
    assert method_spec("near-half-test") == spec and spec.legend == "Near one half"
    assert isinstance(make_generator(_config("near-half-test"), _task(_config("near-half-test"))), NearHalfGoals)
    with pytest.raises(ConfigError, match="registered already"):
        goalgan_core.register_method("near-half-test", lambda cfg, task: None)
    with pytest.raises(ConfigError, match="taken"):
        goalgan_core.register_method("goal-gan", build)


class _SampleOnly:
    def sample(self, rng):
        return np.zeros((3, 2))


def _sample_only(cfg, task):
    return _SampleOnly()


def _raises(cfg, task):
    raise ValueError("no goals\nhere")


@pytest.mark.parametrize("factory, message", [
    ("examples.no_such_module:build", "cannot import 'build' from module 'examples.no_such_module'"),
    ("examples.near_half_teacher:NO_SUCH", "cannot import 'NO_SUCH'"),
    ("tests.test_user_methods:_sample_only", "returned a _SampleOnly, which has no update method"),
    ("tests.test_user_methods:_raises", "its factory raised ValueError (no goals here)"),
])
def test_a_bad_factory_is_a_one_line_error(factory, message):
    with pytest.raises(ConfigError, match="^method ") as err:  # a module that is not there: at build_config
        cfg = _config(factory)
        make_generator(cfg, _task(cfg))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_an_object_with_only_sample_and_update_is_adopted():
    class Minimal:
        def sample(self, rng):
            return np.zeros((3, 2))

        def update(self, outcomes, visited, rng):
            return None

    goalgan_core.register_method("minimal-test", lambda cfg, task: Minimal())
    generator = make_generator(_config("minimal-test"), _task(_config("minimal-test")))
    assert generator.sample(None).shape == (3, 2) and generator.update(None, None, None) == {}
    assert generator.state_dict() == {} and generator.snapshot() == {} and generator.replay_size == 0


def test_an_unknown_method_on_the_command_line_is_a_one_line_error(capsys, tmp_path):
    assert main(["run", "--env", "point-nd", "--method", "magic", "--scale", "smoke", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert "run.method='magic' is unknown" in err and "module:factory" in err and "\n" not in err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_the_example_teacher_trains_through_the_cli_resumes_and_sweeps(tmp_path):
    out = tmp_path / "run"
    argv = ["run", "--env", "point-nd", "--dim", "2", "--method", PLUGIN, "--scale", "smoke", "--out", str(out),
            "--no-progress"]
    assert main([*argv, "--until-iteration", "2"]) == 0
    assert RunStore(out).read_config().run.method == PLUGIN  # config.json records it, so --resume rebuilds it
    assert main([*argv, "--resume"]) == 0
    resumed = RunStore(out).read_metrics()
    assert main([*argv[:-3], "--out", str(tmp_path / "whole"), "--no-progress"]) == 0
    whole = RunStore(tmp_path / "whole").read_metrics()
    assert resumed.drop(columns="wall_time_s").equals(whole.drop(columns="wall_time_s"))  # its state came back
    assert "near_half" in whole  # what its update logs

    # a sweep's workers are processes of their own: they import it by its module:factory
    import os

    os.environ["PYTHONPATH"] = os.pathsep.join([str(repo_root()), os.environ.get("PYTHONPATH", "")])
    assert main(["sweep", "--envs", "point-nd", "--dims", "2", "--methods", PLUGIN, "--seeds", "0", "--scale",
                 "smoke", "--out", str(tmp_path / "sweep"), "--jobs", "1", "--no-progress"]) == 0
    swept = RunStore(next((tmp_path / "sweep").rglob("config.json")).parent).read_metrics()
    assert swept.drop(columns="wall_time_s").equals(whole.drop(columns="wall_time_s"))
