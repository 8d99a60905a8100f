"""A stored policy replays in the env it trained in: ``load_policy(run).make_env()``.

For a run of every task family, the run's final policy is rolled through its gymnasium env on the
run's own test goals, drawing its action noise from the evaluation's random stream, and the
coverage is compared with the one the run stored for that iteration. The built-in tasks start
every episode from a fixed state, so the replay draws the same numbers as the evaluation and the
coverage must come out exactly. The gymnasium-adapter task seeds each env copy from the stream at
reset, which the replay does not, so there the comparison is within a binomial tolerance.
"""

import numpy as np
import pandas as pd
import pytest

import goalgan_core
from goalgan_core.experiment import EVAL_STREAM
from goalgan_core.seeding import derived_rng

REACH = "examples.reach_goal_env:make_task"
RUNS = {  # task family -> build_config arguments (smoke scale, code profile)
    "u-maze": dict(env="point-maze"),
    "multi-path-maze": dict(env="multi-path-maze"),
    "point-nd": dict(env="point-nd", dim=3),
    "free-ant": dict(env="free-ant", overrides={"env.epsilon": "1.5"}),  # so that a smoke policy reaches some
    "ant-maze": dict(env="ant-maze"),
    "module-factory": dict(env=REACH),
}
EXACT = {"u-maze", "multi-path-maze", "point-nd", "free-ant", "ant-maze"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("policy_env")
    out = {}
    for family, kwargs in RUNS.items():
        kwargs = dict(kwargs)
        cfg = goalgan_core.build_config(kwargs.pop("env"), scale="smoke", profile="code", method="goal-gan", **kwargs)
        goalgan_core.run_experiment(cfg, root / family)
        out[family] = root / family
    return out


def replay_coverage(run_dir, iteration):
    """Coverage of the run's policy of ``iteration``, rolled through ``policy.make_env``: every test
    goal ``n_rollouts`` times, all episodes side by side, as the evaluation steps them."""
    policy = goalgan_core.load_policy(run_dir, iteration)
    goals = np.load(run_dir / "coverage" / f"iter_{iteration:04d}.npz")["test_goals"]  # the run's own
    n_rollouts = policy.config.eval.n_rollouts
    episode_goals = np.repeat(goals, n_rollouts, axis=0)
    env = policy.make_env(num_envs=len(episode_goals), episode="evaluation")
    rng = derived_rng(policy.config.run.seed, EVAL_STREAM, iteration)
    if policy.config.eval.fresh_goals:  # the N-dim evaluation draws its goals from the stream first
        np.testing.assert_array_equal(policy.task.sample_feasible(len(goals), rng), goals)
    obs, _ = env.reset(options={"goal": episode_goals})
    running = np.ones(len(episode_goals), dtype=bool)
    success = np.zeros(len(episode_goals), dtype=bool)
    while running.any():
        action = policy.act(obs["observation"], obs["desired_goal"], deterministic=False, rng=rng)
        obs, _, terminated, truncated, info = env.step(action)
        success |= running & info["is_success"]
        running &= ~(terminated | truncated)
    return success.reshape(len(goals), n_rollouts).mean(axis=1), len(episode_goals)


@pytest.mark.slow
@pytest.mark.parametrize("family", list(RUNS))
def test_a_policy_replays_its_stored_coverage_in_its_own_env(runs, family):
    run_dir = runs[family]
    metrics = pd.read_parquet(run_dir / "metrics.parquet")
    last = int(metrics["outer_iteration"].iloc[-1])
    stored = float(metrics["coverage"].iloc[-1])
    assert stored > 0  # a policy that reaches nothing would match in any dynamics
    rates, n = replay_coverage(run_dir, last)
    replayed = rates.mean()
    if family in EXACT:  # every test goal's success rate, and so the coverage
        np.testing.assert_array_equal(rates, np.load(run_dir / "coverage" / f"iter_{last:04d}.npz")["success_rate"])
        assert replayed == stored
    else:  # four binomial standard deviations of a mean over n episodes
        assert abs(replayed - stored) <= 4 * np.sqrt(max(stored * (1 - stored), 1 / n) / n)


@pytest.mark.slow
def test_the_registered_env_defaults_are_not_a_runs_dynamics(runs):
    """Why ``make_env``: the code profile's maze runs train at another acceleration than the
    registered id's default, so ``gymnasium.make`` alone would replay them in other dynamics."""
    import gymnasium

    policy = goalgan_core.load_policy(runs["u-maze"])
    own = policy.make_env().unwrapped.task
    default = gymnasium.make("goalgan/PointMaze-v0").unwrapped.task
    assert own.accel_max == policy.config.env.accel_max != default.accel_max


def test_make_env_needs_the_runs_config():
    from goalgan_core.learner.policy import GaussianMLPPolicy, NumpyPolicy

    policy = NumpyPolicy(GaussianMLPPolicy(6, 2, (4,)), task=None)
    with pytest.raises(ValueError, match="load_policy"):
        policy.make_env()
