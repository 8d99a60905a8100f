"""The rliable aggregates (study/aggregate.py) on hand-computed cases."""

import numpy as np
import pandas as pd
import pytest

from goalgan_core.study import aggregate


def _run(task, method, seed, env_steps, coverage, finished=True):
    return pd.DataFrame({"task": task, "method": method, "seed": seed, "outer_iteration": range(len(coverage)),
                         "env_steps": env_steps, "coverage": coverage, "finished": finished})


def test_the_aggregates_of_eight_evenly_spread_runs():
    # final coverage 0.0, 0.1, ..., 0.7 on one task: the IQM drops the two lowest and the two highest
    scores = {"m": np.arange(8).reshape(8, 1) / 10}
    row = aggregate.aggregate_table(scores).iloc[0]
    assert row["IQM"] == pytest.approx(np.mean([0.2, 0.3, 0.4, 0.5]))
    assert row["mean"] == pytest.approx(0.35) and row["median"] == pytest.approx(0.35)
    assert row["optimality gap"] == pytest.approx(1 - 0.35)
    assert row["IQM_lo"] <= row["IQM"] <= row["IQM_hi"]


def test_probability_of_improvement_counts_pairs_of_runs_with_ties_as_half():
    x, y = np.array([[0.5], [0.7], [0.9]]), np.array([[0.6], [0.6], [0.7]])
    # x's runs against y's: 0.5 beats none; 0.7 beats two and ties one; 0.9 beats three -> 5.5 / 9
    table = aggregate.improvement_table({"x": x, "y": y}, [("x", "y")])
    assert table["P(X > Y)"].iloc[0] == pytest.approx(5.5 / 9)


def test_score_matrices_keep_the_tasks_every_method_finished_and_the_fewest_runs():
    finals = pd.DataFrame({"task": ["t1", "t1", "t1", "t2"], "method": ["a", "a", "b", "a"], "seed": [1, 0, 0, 0],
                           "coverage": [0.4, 0.3, 0.5, 0.9]})
    matrices, tasks, n = aggregate.score_matrices(finals, ["a", "b"])
    assert tasks == ["t1"] and n == 1  # t2 has no run of b; b has one run on t1
    assert matrices["a"].tolist() == [[0.3]] and matrices["b"].tolist() == [[0.5]]  # seed order


def test_sample_efficiency_against_env_steps_reads_each_run_at_the_tasks_fewest_steps():
    metrics = pd.concat([
        _run("t", "a", 0, [0, 100, 200], [0.1, 0.5, 0.9]),
        _run("t", "b", 0, [0, 50, 100], [0.2, 0.3, 0.4]),  # b's last iteration took the task's fewest steps: 100
    ])
    fractions = np.array([0.0, 0.5, 1.0])
    points, _ = aggregate.budget_curves(metrics, ["a", "b"], ["t"], 1, fractions, x="env_steps")
    # at 0, 50 and 100 steps: a's last iteration at or below them is 0, 0, 1; b's 0, 1, 2
    assert points["a"].tolist() == pytest.approx([0.1, 0.1, 0.5])
    assert points["b"].tolist() == pytest.approx([0.2, 0.3, 0.4])
    points, _ = aggregate.budget_curves(metrics, ["a", "b"], ["t"], 1, fractions)  # outer iterations 0, 1, 2
    assert points["a"].tolist() == pytest.approx([0.1, 0.5, 0.9])
    with pytest.raises(ValueError, match="choose one of"):
        aggregate.budget_curves(metrics, ["a"], ["t"], 1, fractions, x="seconds")


def test_intervals_do_not_depend_on_what_the_process_drew_before_and_leave_its_generator_alone():
    # rliable resamples from numpy's global generator; every interval here seeds it for the call
    from goalgan_core.study.stats import bootstrap_ci

    scores = np.array([[0.902], [0.979], [0.863], [0.799], [0.968]])
    results = []
    for seed in (1, 2):
        np.random.seed(seed)
        before = np.random.get_state()[1].copy()
        results.append((bootstrap_ci(scores)[1:], aggregate.aggregate_table({"m": scores}).iloc[0].to_dict(),
                        aggregate.performance_profiles({"m": scores}, np.linspace(0, 1, 5))[1]["m"]))
        assert np.array_equal(np.random.get_state()[1], before)
    (ci_1, table_1, profile_1), (ci_2, table_2, profile_2) = results
    assert np.array_equal(ci_1[0], ci_2[0]) and np.array_equal(ci_1[1], ci_2[1])
    assert table_1 == table_2 and np.array_equal(profile_1, profile_2)


def test_summary_aggregates_each_method_over_its_own_runs():
    """A teacher with one seed so far is listed with its point estimate and does not cut Goal
    GAN's five seeds to one (whose IQM over coverage 0.0-0.4, five runs each, is 0.2 by symmetry)."""
    tasks = [f"point-nd-{d}" for d in range(2, 7)]
    steps = list(range(0, 110, 10))  # 11 outer iterations: the final score is the mean of the last 10
    runs = [_run(t, "goal-gan", s, steps, [0.0] + [s / 10] * 10) for t in tasks for s in range(5)]
    runs += [_run(t, "alp-gmm", 0, steps, [0.0] + [0.5] * 10) for t in tasks]
    text = aggregate.aggregate_markdown(pd.concat(runs, ignore_index=True))
    section = text.split("## N-dim point mass, N = 2-6")[1].split("##")[0]
    assert "| goal-gan | 5 | 0.200 [" in section
    assert "| alp-gmm | 1 | 0.500 | 0.500 | 0.500 | 0.500 |" in section


def test_probability_of_improvement_counts_as_rliables_bit_for_bit():
    from rliable import metrics

    from goalgan_core.study.aggregate import probability_of_improvement

    x, y = np.array([[0.2, 0.5], [0.8, 0.5]]), np.array([[0.5, 0.5], [0.1, 0.5], [0.9, 0.5]])
    # task 0 by hand: 0.2 beats 0.1; 0.8 beats 0.5 and 0.1: 3 of 6; task 1: all tied, 1/2
    assert probability_of_improvement(x, y) == (3 / 6 + 0.5) / 2
    rng = np.random.default_rng(1)
    for runs_x, runs_y in ((5, 5), (3, 4), (1, 2)):
        a, b = (np.round(rng.uniform(0, 1, size=(n, 7)), 1) for n in (runs_x, runs_y))
        if runs_x == runs_y:
            b[:, 2] = a[:, 2]  # a task with equal columns: rliable's 0.5
        assert probability_of_improvement(a, b) == metrics.probability_of_improvement(a, b)


def test_a_runs_final_score_is_the_mean_of_its_last_ten_evaluations():
    coverage = [0.0] * 5 + [0.2, 0.4] * 5  # 15 iterations; the last 10 alternate 0.2 and 0.4
    finals = aggregate.final_scores(_run("t", "m", 0, list(range(15)), coverage))
    assert aggregate.FINAL_WINDOW == 10 and finals["coverage"].tolist() == pytest.approx([0.3])
    unfinished = _run("t", "m", 1, [0, 1], [0.5, 0.6], finished=False)
    assert aggregate.final_scores(unfinished).empty


def test_a_verdict_says_no_reliable_difference_where_the_interval_holds_one_half():
    row = pd.Series({"X": "a", "Y": "b", "P(X > Y)": 0.6, "lo": 0.45, "hi": 0.74})
    assert aggregate.verdict(row, 5) == "no reliable difference"
    assert aggregate.verdict(row.replace(0.45, 0.52), 5) == "a > b"
    assert aggregate.verdict(pd.Series({"X": "a", "Y": "b", "P(X > Y)": 0.2, "lo": 0.1, "hi": 0.3}), 5) == "b > a"
    assert aggregate.verdict(row, 3).startswith("point estimate")


def test_the_comparison_judges_goal_gan_uniform_and_each_variant_against_its_teacher():
    pairs = aggregate.comparison_pairs(["goal-gan", "alp-gmm", "alp-gmm-informed", "uniform"])
    assert ("goal-gan", "alp-gmm") in pairs and ("alp-gmm", "uniform") in pairs
    assert ("alp-gmm-informed", "alp-gmm") in pairs and ("goal-gan", "alp-gmm-informed") in pairs
    assert set(aggregate.TASK_GROUPS["point-mass tasks (U-maze, multi-path maze, N-dim N = 2-6)"]) == \
        set(aggregate.MAZES) | set(aggregate.N_DIM)


def test_the_trimmed_mean_is_rliables_iqm_and_scipys_trim_mean_bit_for_bit():
    from rliable import metrics
    from scipy.stats import trim_mean

    from goalgan_core.study.aggregate import trimmed_mean

    # 8 runs: the middle half by hand (0.3, 0.4, 0.5, 0.6) -> 0.45
    assert trimmed_mean(np.array([[0.1, 0.3], [0.2, 0.4], [0.5, 0.7], [0.6, 0.9]])) == pytest.approx(0.45)
    rng = np.random.default_rng(2)
    for shape in ((5, 7), (3, 2), (1, 7), (50, 7)):
        for rounded in (True, False):  # coverage is often a multiple of 1/50: many ties
            scores = rng.uniform(0, 1, size=shape)
            scores = np.round(scores * 50) / 50 if rounded else scores
            assert trimmed_mean(scores) == metrics.aggregate_iqm(scores) == trim_mean(scores, 0.25, axis=None)
    curves = rng.uniform(0, 1, size=(35, 11))  # the sample-efficiency curves: runs x points, over axis 0
    assert np.array_equal(trimmed_mean(curves, axis=0), trim_mean(curves, 0.25, axis=0))


def _same_estimates(ours, theirs):
    (p_ours, i_ours), (p_theirs, i_theirs) = ours, theirs
    assert list(p_ours) == list(p_theirs)
    for key in p_theirs:
        assert np.asarray(p_ours[key]).tobytes() == np.asarray(p_theirs[key]).tobytes(), key
        assert np.asarray(i_ours[key]).shape == np.asarray(i_theirs[key]).shape, key
        assert np.asarray(i_ours[key]).tobytes() == np.asarray(i_theirs[key]).tobytes(), key


@pytest.mark.parametrize("runs,tasks", [(5, 7), (3, 2), (12, 5), (2, 1)])
def test_every_bootstrap_is_rliables_bit_for_bit(runs, tasks):
    """stats.interval_estimates evaluates each statistic over all resamples at once; its points and
    intervals must be those of rliable's own loop (get_interval_estimates, create_performance_profile)
    on the same scores: several methods in one call (the generator runs on from key to key), ties,
    unequal runs in P(X > Y), 3-dim curves, and the per-column intervals of bootstrap_ci."""
    from rliable import library

    from goalgan_core.study.stats import bootstrap_ci, global_seed, interval_estimates

    reps, rng = 300, np.random.default_rng(runs * 10 + tasks)

    def rliable(data, statistic, seed=0):
        with global_seed(seed):
            return library.get_interval_estimates(data, statistic, reps=reps, random_state=np.random.RandomState(seed))

    scores = {f"m{i}": np.round(rng.uniform(0, 1, (runs, tasks)) * 50) / 50 for i in range(3)}
    scores["m1"][:, 0] = scores["m0"][:, 0]
    _same_estimates(interval_estimates(scores, aggregate._aggregates, aggregate._aggregates_batched, reps=reps),
                    rliable(scores, aggregate._aggregates))
    pairs = {"equal runs": (scores["m0"], scores["m1"]), "same scores": (scores["m2"], scores["m2"].copy()),
             "unequal runs": (scores["m1"], np.round(rng.uniform(0, 1, (runs + 2, tasks)), 1))}
    _same_estimates(interval_estimates(pairs, aggregate.probability_of_improvement, aggregate._improvement_batched,
                                       reps=reps), rliable(pairs, aggregate.probability_of_improvement))
    taus = np.linspace(0, 1, 21)
    with global_seed(0):
        theirs = library.create_performance_profile(scores, taus, reps=reps)
    _same_estimates(aggregate.performance_profiles(scores, taus, reps=reps), theirs)
    curves = {k: np.round(rng.uniform(0, 1, (runs, tasks, 11)), 2) for k in scores}
    iqm_per_point = lambda s: aggregate.trimmed_mean(s.reshape(-1, s.shape[-1]), axis=0)  # noqa: E731
    batched = lambda s: aggregate.trimmed_mean(s.reshape(len(s), -1, s.shape[-1]), axis=1)  # noqa: E731
    _same_estimates(interval_estimates(curves, iqm_per_point, batched, reps=reps), rliable(curves, iqm_per_point))
    seeds = rng.uniform(0, 1, (max(runs, 2), 40))
    for statistic in (np.mean, np.median):
        _, lower, upper = bootstrap_ci(seeds, statistic=statistic, reps=reps, random_state=3)
        want = rliable({"scores": seeds}, lambda x: statistic(x, axis=0), seed=3)[1]["scores"]
        assert lower.tobytes() == want[0].tobytes() and upper.tobytes() == want[1].tobytes()
