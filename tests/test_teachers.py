"""The teachers after Goal GAN (ALP-GMM, Covar-GMM, RIAC, MEGA): hand-checked pieces, and on a
synthetic goal space each must send its goals where its rule says."""

import numpy as np
import pytest

from goalgan_core.cli import main
from goalgan_core.config import TeacherConfig
from goalgan_core.goals import AlpGmmGoals, CovarGmmGoals, MegaGoals, RiacGoals
from goalgan_core.goals.base import GoalOutcomes
from goalgan_core.goals.gmm_teachers import absolute_learning_progress, proportional_choice
from goalgan_core.goals.mega import least_dense
from goalgan_core.goals.riac import region_alp, region_alp_across_iterations
from goalgan_core.methods import BEYOND_METHODS, BEYOND_VARIANTS

LOW, HIGH = np.array([0.0, 0.0]), np.array([10.0, 10.0])


def outcomes(goals: np.ndarray, returns: np.ndarray) -> GoalOutcomes:
    n = len(goals)
    return GoalOutcomes(goals, np.full(n, 4), returns, np.ones(n, bool), np.zeros(n, bool))


def left_learns(goals: np.ndarray, iteration: int) -> np.ndarray:
    """Returns of a policy that improves only on the left half (x < 5), by 0.2 an iteration;
    the right half stays at 0.5."""
    return np.where(goals[:, 0] < 5, min(1.0, 0.2 * iteration), 0.5)


def drive(teacher, iterations: int, rng: np.random.Generator) -> np.ndarray:
    for t in range(iterations):
        goals = teacher.sample(rng)
        teacher.update(outcomes(goals, left_learns(goals, t)), np.zeros((0, 2)), rng)
    return teacher.sample(rng)


# ---------------------------------------------------------------- pieces, by hand
def test_absolute_learning_progress_is_the_return_change_from_the_nearest_earlier_goal():
    past = np.array([[0.0, 0.0], [1, 0], [2, 0], [3, 0], [4, 0], [5, 0]])
    past_r = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    new = np.array([[0.9, 0.2], [4.8, 3.0]])  # nearest: (1, 0) and (5, 0)
    np.testing.assert_allclose(absolute_learning_progress(new, np.array([0.6, 0.0]), past, past_r), [0.5, 0.5])
    # with 5 or fewer earlier goals the reference gives 0
    assert absolute_learning_progress(new, np.array([0.6, 0.0]), past[:5], past_r[:5]).tolist() == [0, 0]


def test_region_alp_compares_the_older_and_newer_half_of_the_window():
    assert region_alp(np.array([0.0, 0.0, 1.0, 1.0]), 4) == 1.0
    assert region_alp(np.array([1.0, 0.0, 0.0, 1.0, 1.0]), 4) == 1.0  # only the last 4 count
    assert region_alp(np.array([0.0, 1.0]), 4) == 0.0  # 2 or fewer pairs: no progress yet


def test_riacs_progress_is_measured_across_outer_iterations_never_within_one():
    one_iteration = np.array([0.0, 0.0, 1.0, 1.0])  # halves differ by 1, but one policy made them all
    assert region_alp(one_iteration, 4) == 1.0
    assert region_alp_across_iterations(one_iteration, np.zeros(4, int), 4) == 0.0
    # two iterations of 1 and 3 pairs: the cut goes to their boundary, not the halves
    returns, iterations = np.array([0.2, 0.6, 0.6, 0.9]), np.array([3, 4, 4, 4])
    assert region_alp_across_iterations(returns, iterations, 4) == pytest.approx(0.7 - 0.2)
    # of two boundaries the one nearer the halves' (after 2 of 4)
    assert region_alp_across_iterations(np.array([0.0, 0.0, 1.0, 1.0]), np.array([1, 2, 3, 3]), 4) == 1.0


def test_riacs_first_split_waits_for_a_second_iteration_when_one_iteration_fills_the_root():
    """300 pairs of one outer iteration fill the root (200): by the reference's halves its ALP is
    that iteration's noise; across iterations it is 0 until a second iteration arrives."""
    rng = np.random.default_rng(0)
    for progress, alp_after_one in (("pairs", lambda a: a > 0), ("iterations", lambda a: a == 0)):
        teacher = RiacGoals(LOW, HIGH, 300, TeacherConfig(riac_progress=progress))
        goals = teacher.sample(rng)
        teacher.update(outcomes(goals, rng.binomial(4, 0.5, size=300) / 4), np.zeros((0, 2)), rng)
        assert alp_after_one(teacher.nodes[0].alp)


def test_riacs_mutation_of_an_empty_region_stays_in_the_region():
    rng = np.random.default_rng(0)
    teacher = RiacGoals(LOW, HIGH, 2000, TeacherConfig(riac_p_modes=(0.0, 0.0, 1.0)))
    teacher.nodes[0].children = [1, 2]
    teacher.nodes += [RiacGoals(LOW, np.array([1.0, 10.0]), 1, TeacherConfig()).nodes[0],
                      RiacGoals(np.array([1.0, 0.0]), HIGH, 1, TeacherConfig()).nodes[0]]
    for node, alp in zip(teacher.nodes, (0.0, 1.0, 0.0)):  # all mutations drawn in the empty left strip
        node.alp = alp
    assert (teacher.sample(rng)[:, 0] <= 1.0).all()
    teacher.cfg = TeacherConfig(riac_p_modes=(0.0, 0.0, 1.0), riac_empty_mutation="box")
    assert (teacher.sample(rng)[:, 0] > 1.0).mean() > 0.8  # the rule of the runs before: the whole box


@pytest.mark.parametrize("cls", [AlpGmmGoals, RiacGoals])
def test_the_informed_variants_draw_their_random_share_from_the_achieved_goals(cls):
    rng = np.random.default_rng(0)
    uniform_mode = {"riac_p_modes": (0.0, 1.0, 0.0)} if cls is RiacGoals else {"random_ratio": 1.0}
    teacher = cls(LOW, HIGH, 500, TeacherConfig(random_source="achieved", **uniform_mode))
    achieved = rng.uniform(0, 1, size=(300, 2))  # where the agent has been: one corner
    teacher.initialize(achieved, rng)
    goals = drive(teacher, 3, rng) if cls is AlpGmmGoals else teacher.sample(rng)
    assert np.isin(goals[:, 0], achieved[:, 0]).all()
    box = cls(LOW, HIGH, 500, TeacherConfig(**uniform_mode))
    box.initialize(achieved, rng)
    assert (box.sample(rng)[:, 0] > 1).mean() > 0.8  # the references' random share: the whole box


def test_covar_gmm_tries_the_references_mixture_sizes():
    """teachDeepRL's and TeachMyAgent's covar_gmm.py: potential_ks = arange(2, 11)."""
    assert TeacherConfig().covar_components == tuple(range(2, 11))


def test_proportional_choice_follows_the_weights_and_is_uniform_when_they_are_zero():
    rng = np.random.default_rng(0)
    picks = proportional_choice(np.array([0.0, 3.0, 1.0]), 4000, rng)
    assert not (picks == 0).any() and abs((picks == 1).mean() - 0.75) < 0.03
    picks = proportional_choice(np.zeros(4), 4000, rng)
    assert all(abs((picks == k).mean() - 0.25) < 0.03 for k in range(4))


def test_least_dense_picks_the_isolated_candidate():
    rng = np.random.default_rng(0)
    crowd = rng.normal(0.0, 0.1, size=(2000, 2))
    fitted_on = np.concatenate([crowd, [[3.0, 3.0]]])
    candidates = np.array([[[0.0, 0.0], [3.0, 3.0], [0.05, 0.0]]])
    np.testing.assert_array_equal(least_dense(candidates, fitted_on, 0.1), [[3.0, 3.0]])


# ---------------------------------------------------------------- where each teacher sends its goals
@pytest.mark.parametrize("cls", [AlpGmmGoals, CovarGmmGoals, RiacGoals])
def test_progress_teachers_move_their_goals_to_the_only_region_that_changes(cls):
    """Uniform sampling puts half of the goals on the left; a learning-progress teacher must put
    most of them there (ALP-GMM and Covar-GMM: 80% from components, 20% uniform)."""
    rng = np.random.default_rng(3)
    teacher = cls(LOW, HIGH, 300, TeacherConfig())
    goals = drive(teacher, 5, rng)
    assert goals.shape == (300, 2) and (goals >= LOW).all() and (goals <= HIGH).all()
    assert (goals[:, 0] < 5).mean() > 0.7


def test_mega_sends_goals_to_the_sparse_part_of_what_was_achieved():
    rng = np.random.default_rng(0)
    teacher = MegaGoals(LOW, HIGH, 300, TeacherConfig(mega_per_iteration=5000))
    crowd = rng.uniform(0, 1, size=(4500, 2))  # most achieved goals near the start, a few far out
    frontier = rng.uniform(0, 10, size=(500, 2))
    teacher.initialize(np.concatenate([crowd, frontier]), rng)
    goals = teacher.sample(rng)
    in_crowd = np.all(goals <= 1, axis=1).mean()
    # a goal lands in the crowd only when all 10 of its candidates do: 0.9 ** 10 = 0.35 of the
    # goals (an achieved goal drawn at random would be there 90% of the time); 3 sigma is 0.08
    assert abs(in_crowd - 0.9 ** 10) < 0.09
    assert np.isin(goals[:, 0], np.concatenate([crowd, frontier])[:, 0]).all()  # goals are achieved points


def test_the_teachers_wait_for_a_window_before_leaving_uniform_sampling():
    rng = np.random.default_rng(0)
    covar = CovarGmmGoals(LOW, HIGH, 100, TeacherConfig(covar_window=3))
    for t in range(2):
        covar.update(outcomes(covar.sample(rng), np.full(100, 0.5)), np.zeros((0, 2)), rng)
        assert covar.mixture is None
    covar.update(outcomes(covar.sample(rng), np.full(100, 0.5)), np.zeros((0, 2)), rng)
    assert covar.mixture is not None and len(covar.rows) == 300


# ---------------------------------------------------------------- through the CLI
@pytest.mark.slow
@pytest.mark.parametrize("method", BEYOND_METHODS + BEYOND_VARIANTS)
def test_each_teacher_runs_through_the_cli(method, capsys, tmp_path):
    out = tmp_path / method
    assert main(["run", "--env", "point-maze", "--method", method, "--scale", "smoke", "--set",
                 "run.outer_iterations=3", "--out", str(out), "--no-progress"]) == 0
    assert f"{out}: 3 outer iterations" in capsys.readouterr().out


# ---------------------------------------------------------------- the comparison's grid
def test_the_teacher_grid_is_seed_major_and_compares_every_teacher_with_goal_gan_and_uniform(tmp_path):
    from goalgan_core.study import teacher_grid

    rows = teacher_grid.status(tmp_path)
    tasks = ["point-maze", "multi-path-maze"] + [f"point-nd-{d}" for d in range(2, 7)]
    variants = {t: BEYOND_VARIANTS if t.startswith("point-nd") else () for t in tasks}  # the prior's control: N-dim
    assert [r["run"] for r in rows] == [f"quick/code/{t}/{m}/seed_{s}" for s in range(5) for t in tasks
                                        for m in (*BEYOND_METHODS, *variants[t], "goal-gan", "uniform")]
    totals = {r["run"].split("/")[2]: r["total"] for r in rows}
    # the archive's budgets of these tasks: the U-maze's quick 60, the paper's 100 elsewhere
    assert totals == {"point-maze": 60, "multi-path-maze": 100, **{f"point-nd-{d}": 100 for d in range(2, 7)}}
    assert all(r["done"] == 0 for r in rows)


def test_the_teacher_grid_command_prints_its_standing_and_past_its_deadline_starts_nothing(tmp_path, capsys):
    import time

    from goalgan_core.study import teacher_grid

    reports = teacher_grid.advance(tmp_path, deadline=time.time() - 1, log=lambda _: None, progress=False)
    assert len(reports) == 1 and not reports[0].done and len(reports[0].stopped) == len(teacher_grid.specs())
    assert not any(tmp_path.rglob("config.json"))
    assert main(["grid", "teacher-grid", "--out", str(tmp_path), "--status"]) == 0
    assert "quick/code/point-maze/alp-gmm/seed_0" in capsys.readouterr().out
    assert main(["grid", "teacher-grid", "--out", str(tmp_path), "--jobs", "0"]) == 2


def test_the_teachers_ant_grid_runs_every_teacher_and_both_baselines_on_the_ant_maze_seed_major(tmp_path):
    from goalgan_core.study.grids import grid

    rows = grid("teacher-ant-grid").status(tmp_path)
    runs = [r["run"].split("/") for r in rows]
    assert {t for t, _, _ in runs} == {"ant-maze"} and {r["total"] for r in rows} == {40}  # the quick Ant scale
    assert {m for _, m, _ in runs} == {*BEYOND_METHODS, "goal-gan", "uniform"}
    seeds = [int(s.split("_")[1]) for _, _, s in runs]
    assert seeds == sorted(seeds) and set(seeds) == {0, 1, 2}  # seed-major: whole seeds first
