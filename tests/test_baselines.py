"""Known-answer tests for the baselines and variants (docs/methods.md)."""

import numpy as np
import pandas as pd
import pytest

from goalgan_core.config import METHODS, SaggRiacConfig
from goalgan_core.tasks import make_task
from goalgan_core.errors import ConfigError
from goalgan_core.experiment import run_experiment
from goalgan_core.goals.base import GoalOutcomes
from goalgan_core.goals.goal_gan import GoalGANGenerator, progress_labels
from goalgan_core.goals.oracle import OracleGoals
from goalgan_core.goals.sagg_riac import (RegionTree, SaggRiacGoals, competence, interest, midpoint_cuts,
                                          mode1_probabilities, mode_counts)
from goalgan_core.goals.self_play import alice_rewards, bob_rewards, terminal_rewards
from goalgan_core.config import GoalsConfig, OracleConfig
from goalgan_core.profiles import build_config
from goalgan_core.results import RunStore
from goalgan_core.rollouts import EpisodeRules, Episodes, FixedGoalOrder, collect, run_episodes


# ---------------------------------------------------------------- SAGG-RIAC
def test_interest_known_answers():
    assert interest([0, 0, 1, 1], zeta=4) == pytest.approx(0.5)
    assert interest([1, 0, 1], zeta=100) == pytest.approx(0.25)
    assert interest([1], zeta=100) == 0.0
    # the authors' slicing gives a competence level here, not progress (Baranes & Oudeyer 2013, competence progress)
    assert interest([1, 0, 1], zeta=100, rule="rllab_compat") == pytest.approx(2 / 3)
    # n >= zeta: both rules measure progress over the last zeta entries
    gam = [0.0] * 50 + [1.0] * 50
    assert interest(gam, 100) == pytest.approx(0.5)
    assert interest(gam, 100, "rllab_compat") == pytest.approx(50 / 100)


def test_split_known_answer():
    tree = RegionTree(np.array([0.0]), np.array([1.0]), zeta=4, gmax=3, candidates=midpoint_cuts)
    rng = np.random.default_rng(0)
    entries = [(0.1, 0.0), (0.8, 1.0), (0.2, 1.0)]
    for y, g in entries:
        assert not tree.insert(np.array([y]), g, rng)
    assert tree.insert(np.array([0.9]), 1.0, rng)  # the 4th entry overfills the region
    low, high = tree.leaves
    assert low.hi[0] == pytest.approx(0.5) and high.lo[0] == pytest.approx(0.5)
    assert [p[0] for p in low.points] == [0.1, 0.2] and [p[0] for p in high.points] == [0.8, 0.9]
    assert list(tree.interests()) == pytest.approx([0.5, 0.0])
    assert list(tree.counts()) == [2, 2]
    # a new point goes to the first leaf that holds it; a point on the cut goes low
    assert tree.find(np.array([0.5])) == 0 and tree.find(np.array([0.7])) == 1


def test_split_when_score_zero_rule():
    def fill(always):
        tree = RegionTree(np.array([0.0]), np.array([1.0]), zeta=4, gmax=3, candidates=midpoint_cuts,
                          split_when_score_zero=always)
        for y in (0.1, 0.4, 0.6, 0.9):
            tree.insert(np.array([y]), 1.0, np.random.default_rng(0))  # equal competences: all scores 0
        return len(tree.leaves)

    assert fill(True) == 2 and fill(False) == 1


def test_mode1_probabilities_and_mode3_base_goal():
    assert mode1_probabilities(np.array([0.1, 0.3, 0.6])) == pytest.approx([0, 2 / 7, 5 / 7])
    assert mode1_probabilities(np.array([0.2, 0.2])) is None
    cfg = SaggRiacConfig(n_goals=4, p_modes=(0.0, 0.0, 1.0), mode3_sigma=0.0, gmax=10)
    gen = SaggRiacGoals(np.zeros(2), np.full(2, 4.0), cfg)
    for p, g in (((1, 1), -0.2), ((2, 2), -0.9), ((3, 3), 0.0)):
        gen.tree.insert(np.array(p, dtype=float), g, np.random.default_rng(0))
    goals = gen.sample(np.random.default_rng(0))
    assert np.allclose(goals, [[2, 2]] * 4) and list(gen.last_modes) == [3, 3, 3, 3]


def test_modes_fired_under_a_seeded_rng():
    assert list(mode_counts(300, (0.7, 0.2, 0.1), "fixed_counts", np.random.default_rng(0))) == [210, 60, 30]
    assert list(mode_counts(7, (0.7, 0.2, 0.1), "fixed_counts", np.random.default_rng(0))) == [4, 1, 0]
    drawn = mode_counts(1000, (0.7, 0.2, 0.1), "per_goal", np.random.default_rng(5))
    expected = np.bincount(np.random.default_rng(5).choice(3, size=1000, p=[0.7, 0.2, 0.1]), minlength=3)
    assert list(drawn) == list(expected) and drawn.sum() == 1000
    gen = SaggRiacGoals(np.zeros(2), np.ones(2), SaggRiacConfig(n_goals=50))
    goals = gen.sample(np.random.default_rng(1))
    assert goals.shape == (50, 2) and ((goals >= 0) & (goals <= 1)).all()
    assert list(np.bincount(gen.last_modes, minlength=4)[1:]) == list(
        mode_counts(50, (0.7, 0.2, 0.1), "per_goal", np.random.default_rng(1)))


def test_competence_known_answers():
    goal, start = np.array([[1.0, 0.0]] * 3), np.zeros((3, 2))
    final = np.array([[0.5, 0.0], [2.5, 0.0], [0.9, 0.0]])
    success = np.array([False, False, True])
    assert competence(goal, start, final, success) == pytest.approx([-0.5, -1.0, 0.0])
    assert competence(goal, start, final, success, "success") == pytest.approx([0, 0, 1])


def test_sagg_update_inserts_reached_points_and_goals_in_episode_order():
    cfg = SaggRiacConfig(n_goals=10, gmax=1000)
    gen = SaggRiacGoals(np.zeros(2), np.full(2, 4.0), cfg)
    goals = np.array([[1.0, 1.0], [3.0, 3.0]])
    eps = Episodes(goal_index=np.array([1, 0]), success=np.array([False, True]), length=np.array([5, 3]),
                   start_achieved=np.zeros((2, 2)), final_achieved=np.array([[1.5, 1.5], [1.0, 1.1]]))
    out = GoalOutcomes(goals, np.array([1, 1]), np.array([1.0, 0.0]), np.array([False, False]),
                       np.array([False, False]), eps)
    logs = gen.update(out, np.zeros((0, 2)), np.random.default_rng(0))
    region = gen.tree.leaves[0]
    assert [tuple(p) for p in region.points] == [(1.5, 1.5), (3.0, 3.0), (1.0, 1.1), (1.0, 1.0)]
    assert region.competences == pytest.approx([0.0, -(1.5 * np.sqrt(2)) / (3 * np.sqrt(2)), 0.0, 0.0])
    assert logs["goals/n_regions"] == 1
    snap = gen.snapshot()
    assert snap["region_lo"].shape == (1, 2) and list(snap["region_count"]) == [4]


@pytest.mark.slow
def test_sagg_riac_splits_during_a_run_and_stores_regions(tmp_path):
    cfg = build_config("point-nd", "sagg-riac", seed=0, scale="smoke", profile="supplement", dim=2)
    df = run_experiment(cfg, tmp_path / "run")
    assert df["goals/n_regions"].iloc[-1] > 1
    regions = RunStore(tmp_path / "run").read_arrays("teacher", cfg.run.outer_iterations)
    assert len(regions["region_lo"]) == df["goals/n_regions"].iloc[-1]
    assert (regions["region_lo"] <= regions["region_hi"]).all()
    store = RunStore(tmp_path / "run")
    episodes = sum(store.read_arrays("goals", i)["attempts"].sum() for i in range(1, cfg.run.outer_iterations + 1))
    assert regions["region_count"].sum() == 2 * episodes  # every reached point and every attempted goal


# ---------------------------------------------------------------- self-play
def test_self_play_rewards_known_answers():
    assert alice_rewards(np.array([10]), np.array([25]), 0.1) == pytest.approx([1.5])
    assert bob_rewards(np.array([25]), 0.1) == pytest.approx([-2.5])
    t_max, t_alice = 100, 10
    assert alice_rewards(np.array([t_alice]), np.array([t_max - t_alice]), 0.1) == pytest.approx([8.0])
    assert alice_rewards(np.array([30]), np.array([5]), 1.0) == pytest.approx([0.0])


def test_alice_stop_action_goal_horizons_and_terminal_rewards():
    task = make_task(build_config("point-nd", "goal-gan", scale="smoke", dim=2).env)

    def stop_at_step_3(inputs, rng):
        return np.zeros((len(inputs), task.action_dim + 1))

    calls = {"n": 0}

    def stop(action):
        calls["n"] += 1
        return np.full(len(action), calls["n"] >= 3)

    batch = collect(task, stop_at_step_3, np.zeros((1, 2)), lambda k: np.zeros(k, dtype=np.int64),
                    np.random.default_rng(0), budget=4, unit="episodes", n_slots=4,
                    rules=EpisodeRules(stop=stop, goal_success=False))
    assert list(batch.episodes.length) == [3, 3, 3, 3] and not batch.episodes.success.any()
    rewards = terminal_rewards(batch, np.array([1.0, 2.0, 3.0, 4.0]))
    assert rewards[2].tolist() == [1.0, 2.0, 3.0, 4.0] and rewards[:2].sum() == 0
    far = np.array([[3.0, 3.0], [-3.0, 3.0]])
    eps = run_episodes(task, lambda x, rng: np.zeros((len(x), 2)), far, FixedGoalOrder(np.array([0, 1])),
                       np.random.default_rng(0), n_episodes=2, rules=EpisodeRules(goal_horizons=np.array([7, 12])))
    assert sorted(zip(eps.goal_index, eps.length)) == [(0, 7), (1, 12)]


@pytest.mark.slow
def test_self_play_counts_alice_and_bob_steps_as_teacher_steps():
    df = run_experiment(build_config("point-nd", "self-play", seed=0, scale="smoke", dim=2))
    assert (df["teacher_env_steps_iter"].iloc[1:] > 0).all()
    assert df["teacher_env_steps"].iloc[-1] == df["teacher_env_steps_iter"].iloc[1:].sum()
    assert df["goals/alice_length"].iloc[1:].between(1, 400).all()


# ---------------------------------------------------------------- GAN variants, oracle, L2
def test_progress_labels_known_answer():
    assert list(progress_labels(np.array([0, 1 / 3, 1]), np.array([1 / 3, 1 / 3, 0]), 0.1)) == [True, False, True]
    assert list(progress_labels(np.array([0.0]), np.array([1 / 3]), 1 / 3)) == [True]


def test_gan_fit_all_labels_every_attempted_goal_and_replays_it():
    cfg = GoalsConfig(gan_iterations=2, n_new_goals=4, n_old_goals=2)
    gen = GoalGANGenerator(np.zeros(2), np.full(2, 10.0), cfg, replay_radius=0.5, label_rule="all")
    goals = np.array([[1.0, 1.0], [5.0, 5.0], [9.0, 9.0]])
    out = GoalOutcomes(goals, np.array([1, 0, 3]), np.array([0.0, np.nan, 1.0]), np.array([False, False, True]),
                       np.array([False, False, False]))
    g, y = gen.labels(out, np.random.default_rng(0))
    assert np.array_equal(g, goals[[0, 2]]) and list(y) == [1.0, 1.0]
    gen.update(out, np.zeros((0, 2)), np.random.default_rng(0))
    assert gen.replay_size == 2


def test_gan_fit_all_rules_choose_what_the_replay_receives():
    goals = np.array([[1.0, 1.0], [5.0, 5.0], [9.0, 9.0]])
    out = GoalOutcomes(goals, np.array([2, 2, 2]), np.array([0.5, 0.0, 1.0]), np.array([True, True, True]),
                       np.array([True, False, False]))
    visited = np.array([[2.0, 2.0], [4.0, 4.0], [6.0, 6.0], [8.0, 8.0]])

    def replayed(rule):
        cfg = GoalsConfig(gan_iterations=1, n_new_goals=2, n_old_goals=1, fit_all_rule=rule)
        gen = GoalGANGenerator(np.zeros(2), np.full(2, 10.0), cfg, replay_radius=0.5, label_rule="all")
        gen.update(out, visited, np.random.default_rng(0))
        return {tuple(g) for g in gen.replay.sample(gen.replay_size, np.random.default_rng(0))}

    assert replayed("attempted") == {tuple(g) for g in goals}
    assert replayed("attempted-goid-replay") == {(1.0, 1.0)}  # only the one goal of intermediate difficulty
    as_visited = replayed("visited")  # as many visited states as there were goals, none of the goals
    assert len(as_visited) == 3 and as_visited <= {tuple(v) for v in visited}


class _ScriptedContext:
    """Success probability = x-coordinate of the goal (clipped to [0, 1])."""

    def __init__(self, task):
        self.task, self.steps = task, 0

    def success_rates(self, goals, n, rng):
        self.steps += len(goals) * n
        return np.clip(goals[:, 0], 0, 1)


def test_oracle_keeps_only_goid_goals():
    task = make_task(build_config("point-nd", "goal-gan", scale="smoke", dim=2).env)
    oracle = OracleGoals(OracleConfig(candidates=50, keep=30, max_rounds=10), r_min=0.1, r_max=0.9)
    oracle.bind(_ScriptedContext(task))
    goals = oracle.sample(np.random.default_rng(0))
    assert len(goals) >= 30 and ((goals[:, 0] >= 0.1) & (goals[:, 0] <= 0.9)).all()
    assert task.is_feasible(goals).all() and oracle.context.steps == oracle.last_rounds * 50 * 3
    assert oracle.update(None, None, None)["goals/oracle_shortfall"] == 0


def test_l2_reward_values():
    task = make_task(build_config("point-nd", "goal-gan", scale="smoke", dim=2).env)
    goal = np.array([[3.0, 4.0]])  # the point mass starts at rest at the origin: 5 m away
    batch = collect(task, lambda x, rng: np.zeros((len(x), 2)), goal, lambda k: np.zeros(k, dtype=np.int64),
                    np.random.default_rng(0), budget=1, unit="episodes", horizon=3,
                    rules=EpisodeRules(dist_reward_weight=0.5))
    assert batch.rewards[:, 0] == pytest.approx([-2.5, -2.5, -2.5])
    plain = collect(task, lambda x, rng: np.zeros((len(x), 2)), goal, lambda k: np.zeros(k, dtype=np.int64),
                    np.random.default_rng(0), budget=1, unit="episodes", horizon=3)
    assert plain.rewards.sum() == 0


def test_method_switches_are_in_the_config_and_conflicts_fail():
    assert build_config("point-maze", "uniform-l2", scale="smoke").env.dist_reward_weight == 1.0
    assert build_config("point-maze", "goal-gan-true-label", scale="smoke").goals.label_source == "rollouts"
    code = build_config("point-maze", "sagg-riac", scale="quick", profile="code").sagg
    assert (code.gmax, code.competence, code.interest, code.mode3_sigma) == (500, "success", "rllab_compat", 0.1)
    supp = build_config("point-maze", "sagg-riac", scale="quick", profile="supplement").sagg
    assert (supp.gmax, supp.competence, supp.interest) == (100, "distance_ratio", "window")
    with pytest.raises(ConfigError, match="goal-gan-true-label"):
        build_config("point-maze", "goal-gan-true-label", overrides={"goals.label_source": "trpo"})
    with pytest.raises(ConfigError, match="dist_reward_weight"):
        build_config("point-maze", "uniform-l2", overrides={"env.dist_reward_weight": "0"})
    with pytest.raises(ConfigError, match="p_modes"):
        build_config("point-maze", "sagg-riac", overrides={"sagg.p_modes": "0.5,0.5,0.5"})


# ---------------------------------------------------------------- every method through the one loop
@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
def test_every_method_runs_on_the_n_dim_point_mass(method):
    df = run_experiment(build_config("point-nd", method, seed=0, scale="smoke", profile="supplement", dim=2))
    assert len(df) == 5 and df["coverage"].between(0, 1).all() and (df["env_steps"].diff().iloc[1:] > 0).all()
    teacher = df["teacher_env_steps_iter"].iloc[1:]
    if method in ("oracle", "goal-gan-true-label", "goal-gan-progress", "self-play"):
        assert (teacher > 0).all()
    else:
        assert (teacher == 0).all()


@pytest.mark.slow
@pytest.mark.parametrize("method", ["sagg-riac", "self-play", "goal-gan-progress", "oracle", "alp-gmm", "covar-gmm",
                                    "riac", "mega"])
def test_teachers_with_state_resume_to_the_same_result(method, tmp_path):
    cfg = build_config("point-nd", method, seed=1, scale="smoke", dim=2)
    full = run_experiment(cfg, tmp_path / "full").drop(columns=["wall_time_s"])
    run_experiment(cfg, tmp_path / "cut", until_iteration=2)
    resumed = run_experiment(cfg, tmp_path / "cut", resume=True).drop(columns=["wall_time_s"])
    pd.testing.assert_frame_equal(full, resumed)
