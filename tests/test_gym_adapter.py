"""Your own goal env: the task registry's plugins and the gymnasium goal-env adapter."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import goalgan_core
from goalgan_core.cli import main
from goalgan_core.envs.gym_adapter import GymGoalTask
from goalgan_core.errors import ConfigError
from goalgan_core.study.figures import repo_root
from goalgan_core.tasks import register_task

sys.path.insert(0, str(repo_root()))  # the examples/ of the checkout, as PYTHONPATH=. gives the CLI
from examples.reach_goal_env import ReachGoalEnv, make_task  # noqa: E402

REACH = "examples.reach_goal_env:make_task"
SHORT = {"env.horizon": "60", "env.eval_horizon": "60"}


def test_the_adapter_steps_a_pool_of_env_copies_as_batched_rows():
    task = GymGoalTask(ReachGoalEnv, horizon=60, eval_n_goals=16)
    rng = np.random.default_rng(0)
    state = task.reset_batch(5, rng)
    assert state.shape == (5, 1 + 2 + 2) and sorted(state[:, 0]) == [0, 1, 2, 3, 4]
    state, alive = task.step_batch(state, np.ones((5, 2)))
    np.testing.assert_allclose(task.achieved_goal(state), 0.05)  # one step of 0.05 along each axis
    assert alive.all()
    task.end_episodes(state[:2])  # two episodes end: their copies are reused, no new env is made
    again = task.reset_batch(2, rng)
    assert sorted(again[:, 0]) == [0, 1] and len(task._envs) == 5
    # success is the env's own compute_reward (within 0.1)
    assert task.within_epsilon(np.array([[0.0, 0.0], [0.5, 0.5]]), np.array([[0.05, 0.0], [0.0, 0.0]])).tolist() == \
        [True, False]
    assert task.test_goals().shape == (16, 2) and task.is_feasible(task.test_goals()).all()


@pytest.mark.slow
def test_register_task_and_module_factory_run_through_build_config_and_the_cli(tmp_path, capsys):
    register_task("reach-goal-test", make_task)
    cfg = goalgan_core.build_config("reach-goal-test", "goal-gan", scale="smoke", profile="code", overrides=SHORT)
    in_python = goalgan_core.run_experiment(cfg, tmp_path / "python")
    assert len(in_python) == 5
    args = ["run", "--env", REACH, "--scale", "smoke", "--profile", "code", "--no-progress", "--set",
            "env.horizon=60", "--set", "env.eval_horizon=60"]
    assert main(args + ["--out", str(tmp_path / "cli")]) == 0
    manifest = json.loads((tmp_path / "cli" / "config.json").read_text())
    assert manifest["config"]["env"]["name"] == REACH  # the task, precisely
    stored = pd.read_parquet(tmp_path / "cli" / "metrics.parquet")
    pd.testing.assert_series_equal(stored["coverage"], in_python["coverage"])  # same task, config and seed
    capsys.readouterr()
    other = ["run", "--env", "point-maze", "--scale", "smoke", "--profile", "code", "--no-progress",
             "--set", "env.horizon=60", "--set", "env.eval_horizon=60", "--out", str(tmp_path / "cli"), "--resume"]
    assert main(other) == 2  # resuming with another task is refused
    assert f"holds a run of env '{REACH}', not 'point-maze'" in capsys.readouterr().err


@pytest.mark.slow
def test_a_sweep_worker_builds_a_module_factory_task_in_its_own_process(tmp_path):
    env = {"PYTHONPATH": str(repo_root()), "PATH": "/usr/bin:/bin"}
    result = subprocess.run([sys.executable, "-m", "goalgan_core.cli", "sweep", "--envs", REACH, "--methods", "uniform",
                             "--seeds", "0", "--scale", "smoke", "--profile", "code", "--out", str(tmp_path),
                             "--jobs", "1", "--no-progress", "--set", "env.horizon=60", "--set", "env.eval_horizon=60"],
                            capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr
    runs = goalgan_core.load_runs(tmp_path)
    assert set(runs["task"]) == {REACH} and runs["finished"].all()


def test_what_the_adapter_cannot_use_is_a_one_line_error():
    import gymnasium
    from gymnasium import spaces

    class FlatEnv(gymnasium.Env):
        observation_space = spaces.Box(-1, 1, (2,))
        action_space = spaces.Box(-1, 1, (2,))

    with pytest.raises(ConfigError, match="not a goal env: its observations must be a Dict"):
        GymGoalTask(FlatEnv, horizon=10)

    class Unbounded(ReachGoalEnv):
        def __init__(self):
            super().__init__()
            box = spaces.Box(-np.inf, np.inf, (2,))
            self.observation_space = spaces.Dict({"observation": box, "achieved_goal": box, "desired_goal": box})

    with pytest.raises(ConfigError, match="desired-goal space is unbounded; give the goal box"):
        GymGoalTask(Unbounded, horizon=10)
    with pytest.raises(ConfigError, match="'no-such-env' is unknown"):
        goalgan_core.build_config("no-such-env")


@pytest.mark.slow
def test_goal_gan_on_gymnasium_robotics_point_maze_raises_coverage():
    pytest.importorskip("gymnasium_robotics")
    cfg = goalgan_core.build_config("examples.pointmaze_umaze:make_task", "goal-gan", seed=0, scale="quick",
                                    profile="code", overrides={"run.outer_iterations": "8", "trpo.batch_size": "5000",
                                                               "env.horizon": "300", "env.eval_horizon": "300"})
    metrics = goalgan_core.run_experiment(cfg)
    # single coverage values swing by ~0.1 between iterations here: compare the last three's mean
    assert metrics["coverage"].iloc[-3:].mean() > metrics["coverage"].iloc[0] + 0.1


@pytest.mark.slow
def test_the_docs_example_of_an_own_goal_env_runs(tmp_path, monkeypatch):
    text = (repo_root() / "docs" / "tasks.md").read_text()
    block = text.split("## Gymnasium goal envs of one's own")[1].split("```python")[1].split("```")[0]
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(block, "docs/tasks.md", "exec"), namespace)
    assert len(namespace["metrics"]) == 5 and (tmp_path / "runs" / "reach" / "config.json").exists()


@pytest.mark.slow
def test_a_task_object_is_recorded_and_a_resume_needs_the_same(tmp_path):
    cfg = goalgan_core.build_config("point-maze", "uniform", scale="smoke", profile="code")
    task = make_task(cfg.env, cfg.eval)  # the reach env, passed as an object under the point-maze config
    goalgan_core.run_experiment(cfg, tmp_path / "r", task=task, until_iteration=1)
    manifest = json.loads((tmp_path / "r" / "config.json").read_text())
    assert manifest["task_object"] == {"name": "reach-goal", "class": "goalgan_core.envs.gym_adapter.GymGoalTask"}
    with pytest.raises(Exception, match="holds a run of the task"):
        goalgan_core.run_experiment(cfg, tmp_path / "r", resume=True)  # without the object: refused
    resumed = goalgan_core.run_experiment(cfg, tmp_path / "r", resume=True, task=make_task(cfg.env, cfg.eval))
    assert list(resumed["outer_iteration"]) == [0, 1, 2, 3, 4]


class DenseReachEnv(ReachGoalEnv):
    """The example env with the reward of Gymnasium-Robotics' *Dense variants: minus the distance."""

    def compute_reward(self, achieved_goal, desired_goal, info):
        return -np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)


def test_a_dense_reward_without_a_success_radius_is_a_one_line_error_and_works_with_one():
    with pytest.raises(ConfigError, match=r"compute_reward is dense \(64 different values over 64 goal pairs\).*"
                                          r"give epsilon") as err:
        GymGoalTask(DenseReachEnv, horizon=10)
    assert "\n" not in str(err.value)
    task = GymGoalTask(DenseReachEnv, horizon=10, epsilon=0.1)
    assert task.within_epsilon(np.array([[0.0, 0.0], [0.5, 0.5]]), np.array([[0.05, 0.0], [0.0, 0.0]])).tolist() == \
        [True, False]


def test_an_episode_ends_where_the_env_terminates_it():
    class FallsOffTheEdge(ReachGoalEnv):  # terminated once x passes 0.1 (two steps of 0.05, then a third)
        def step(self, action):
            obs, reward, _, truncated, info = super().step(action)
            return obs, reward, bool(self.position[0] > 0.1), truncated, info

    task = GymGoalTask(FallsOffTheEdge, horizon=10)
    state = task.reset_batch(2, np.random.default_rng(0))
    pushes = np.array([[1.0, 0.0], [-1.0, 0.0]])  # row 0 walks right, row 1 left
    alive = []
    for _ in range(3):
        state, a = task.step_batch(state, pushes)
        alive.append(a.tolist())
    assert alive == [[True, True], [True, True], [False, True]]


class DenseReachWithSuccessTest(DenseReachEnv):
    """A dense reward plus the success test behind ``info["is_success"]``, named as Gymnasium-Robotics'
    robot envs name it (``_is_success``): success is within 0.2 here, not the README env's 0.1."""

    def _is_success(self, achieved_goal, desired_goal):
        return np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1) < 0.2


def test_the_envs_own_success_test_is_used_where_the_reward_is_dense():
    task = GymGoalTask(DenseReachWithSuccessTest, horizon=10)
    achieved = np.array([[0.15, 0.0], [0.25, 0.0], [0.0, 0.0]])
    assert task.within_epsilon(achieved, np.zeros((3, 2))).tolist() == [True, False, True]
    given = GymGoalTask(DenseReachEnv, horizon=10, is_success=lambda a, d: np.abs(a - d).max(axis=-1) < 0.3)
    assert given.within_epsilon(achieved, np.zeros((3, 2))).tolist() == [True, True, True]
    radius = GymGoalTask(DenseReachWithSuccessTest, horizon=10, epsilon=0.1)  # a given radius comes first
    assert radius.within_epsilon(achieved, np.zeros((3, 2))).tolist() == [False, False, True]


def _register(env_id, entry_point):
    import gymnasium

    if env_id not in gymnasium.registry:
        gymnasium.register(env_id, entry_point=entry_point, max_episode_steps=40)


@pytest.mark.slow
def test_a_registered_gymnasium_env_runs_through_gym_routes(tmp_path, capsys):
    """``--env gym:ENV_ID`` end to end on a registered goal env with a bounded goal space (our
    U-maze through the adapter), and ``gym:module:ENV_ID``, which imports the module that
    registers the id."""
    out = tmp_path / "gym"
    assert main(["run", "--env", "gym:goalgan/PointMaze-v0", "--method", "uniform", "--scale", "smoke",
                 "--set", "run.outer_iterations=1", "--out", str(out), "--no-progress"]) == 0
    config = json.loads((out / "config.json").read_text())["config"]
    assert config["env"]["name"] == "gym:goalgan/PointMaze-v0"
    assert config["env"]["horizon"] == 400  # the registration's max_episode_steps
    metrics = pd.read_parquet(out / "metrics.parquet")
    assert list(metrics["outer_iteration"]) == [0, 1] and metrics["env_steps"].iloc[-1] > 0
    # gym:module:ENV_ID: the id exists only once the module is imported
    import gymnasium

    gymnasium.registry.pop("ReachGoalRegistered-v0", None)
    sys.modules.pop("tests_reach_registration", None)
    module = tmp_path / "tests_reach_registration.py"
    module.write_text("import gymnasium\nfrom examples.reach_goal_env import ReachGoalEnv\n"
                      "gymnasium.register('ReachGoalRegistered-v0', entry_point=ReachGoalEnv, max_episode_steps=30)\n")
    sys.path.insert(0, str(tmp_path))
    try:
        cfg = goalgan_core.build_config("gym:tests_reach_registration:ReachGoalRegistered-v0", "uniform",
                                        scale="smoke", overrides={"run.outer_iterations": "1"})
        assert cfg.env.horizon == 30
        metrics = goalgan_core.run_experiment(cfg, tmp_path / "module")
        assert list(metrics["outer_iteration"]) == [0, 1]
    finally:
        sys.path.remove(str(tmp_path))


class NoRewardEnv(ReachGoalEnv):
    compute_reward = None


@pytest.mark.slow
@pytest.mark.parametrize("env, message", [
    ("gym:UnboundedReach-v0", "desired-goal space is unbounded; give the goal box"),
    ("gym:NoRewardReach-v0", "has no compute_reward(achieved_goal, desired_goal, info); give epsilon"),
    ("gym:no_such_module_here:Reach-v0", "cannot import 'no_such_module_here'"),
    ("gym:NotRegistered-v0", "env 'gym:NotRegistered-v0': Environment `NotRegistered` doesn't exist"),
    ("raising_factory:make_task", "its factory raised RuntimeError (the robot is not plugged in (second line))"),
])
def test_what_a_gym_route_cannot_use_is_a_one_line_error(env, message, tmp_path, capsys):
    from gymnasium import spaces

    class UnboundedReach(ReachGoalEnv):
        def __init__(self):
            super().__init__()
            box = spaces.Box(-np.inf, np.inf, (2,))
            self.observation_space = spaces.Dict({"observation": box, "achieved_goal": box, "desired_goal": box})

    _register("UnboundedReach-v0", UnboundedReach)
    _register("NoRewardReach-v0", NoRewardEnv)
    (tmp_path / "raising_factory.py").write_text(
        "def make_task(env_cfg, eval_cfg):\n    raise RuntimeError('the robot is not plugged in\\n(second line)')\n")
    sys.path.insert(0, str(tmp_path))
    try:
        code = main(["run", "--env", env, "--scale", "smoke", "--out", str(tmp_path / "r"), "--no-progress"])
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("raising_factory", None)
    err = capsys.readouterr().err.strip()
    assert code == 2 and message in err and "\n" not in err
