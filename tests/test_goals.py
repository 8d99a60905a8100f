import numpy as np
import pytest
import torch

from goalgan_core.config import GoalsConfig
from goalgan_core.goals.goal_gan import GoalGAN, GoalGANGenerator, discriminator_loss, generator_loss
from goalgan_core.goals.labels import goid_labels, label_fractions
from goalgan_core.goals.replay import GoalReplay
from goalgan_core.goals.uniform import UniformGoals
from goalgan_core.rollouts import GoalSchedule


def test_lsgan_loss_values():
    d_real = torch.tensor([1.0, 0.0])
    labels = torch.tensor([1.0, 0.0])
    d_fake = torch.tensor([0.5, -1.0])
    # real: (1-1)^2 = 0 ; (0-(-1))^2 = 1 ; fake: (0.5+1)^2 = 2.25 ; (-1+1)^2 = 0  -> mean 3.25/4
    assert float(discriminator_loss(d_real, labels, d_fake, a=-1, b=1)) == pytest.approx(3.25 / 4)
    assert float(generator_loss(d_fake, c=1)) == pytest.approx((0.25 + 4) / 2)
    assert float(generator_loss(d_fake, c=0)) == pytest.approx((0.25 + 1) / 2)


def test_goid_labels_and_fractions():
    goals = np.arange(10.0).reshape(5, 2)
    attempts = np.array([2, 3, 4, 1, 0])
    successes = np.array([0, 1, 4, 1, 0])
    out = goid_labels(goals, attempts, successes, r_min=0.1, r_max=0.9, min_attempts=2)
    np.testing.assert_array_equal(out.labelled, [True, True, True, False, False])
    np.testing.assert_array_equal(out.goid, [False, True, False, False, False])
    assert out.mean_return[1] == pytest.approx(1 / 3) and np.isnan(out.mean_return[4])
    fr = label_fractions(out, 0.1, 0.9)
    assert fr == {"n_labelled": 3, "frac_low": pytest.approx(1 / 3), "frac_goid": pytest.approx(1 / 3),
                  "frac_high": pytest.approx(1 / 3)}


def test_replay_novelty_radius():
    replay = GoalReplay(goal_dim=2, radius=0.3)
    assert replay.add(np.array([[0.0, 0.0], [0.1, 0.0], [1.0, 0.0], [1.2, 0.1], [2.0, 2.0]])) == 3
    np.testing.assert_array_equal(replay.goals, [[0, 0], [1, 0], [2, 2]])  # greedy, in order
    assert replay.add(np.array([[0.29, 0.0], [0.31, 0.0]])) == 1  # only the one farther than 0.3
    assert len(replay) == 4
    rng = np.random.default_rng(0)
    sample = replay.sample(2, rng)
    assert sample.shape == (2, 2) and len({tuple(s) for s in sample}) == 2  # without replacement
    assert len(replay.sample(10, rng)) == 4


def test_goal_schedule_first_pass_covers_every_goal_once():
    schedule = GoalSchedule(5, np.random.default_rng(0))
    first = np.concatenate([schedule(2), schedule(3)])
    assert sorted(first) == [0, 1, 2, 3, 4]
    assert len(schedule(100)) == 100


def test_an_iid_goal_schedule_draws_with_replacement_from_the_start():
    # 300 draws from 300 goals all distinct has probability 300! / 300^300, about 1e-129
    first = GoalSchedule(300, np.random.default_rng(0), "iid")(300)
    assert len(set(first.tolist())) < 300
    counts = np.bincount(GoalSchedule(4, np.random.default_rng(1), "iid")(40_000), minlength=4)
    assert np.all(np.abs(counts / 40_000 - 0.25) < 0.01)  # uniform: 4.6 standard deviations


def test_gan_pretraining_fits_the_visited_states():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    cfg = GoalsConfig(gan_batch_size=64)
    gan = GoalGAN(2, centre=np.array([2.0, 2.0]), half_width=np.array([5.0, 5.0]), cfg=cfg)
    data = rng.normal([0.5, -0.5], 0.2, size=(1000, 2))
    before = np.abs(gan.generate(500, rng).mean(0) - [0.5, -0.5]).max()
    gan.train(data, np.ones(len(data)), 300, rng)
    samples = gan.generate(2000, rng)
    assert np.abs(samples.mean(0) - [0.5, -0.5]).max() < 0.5 < before
    assert samples.std(0).max() < 1.5  # concentrated near the data, not spread over the box


def test_discriminator_learns_goid_labels():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    gan = GoalGAN(2, centre=np.zeros(2), half_width=np.full(2, 5.0), cfg=GoalsConfig())
    goals = rng.uniform(-5, 5, size=(256, 2))
    labels = (goals[:, 0] > 0).astype(float)
    gan.train(goals, labels, 400, rng)
    d = gan.discriminate(np.array([[3.0, 0.0], [-3.0, 0.0]]))
    assert d[0] > d[1] + 0.5


def test_goal_gan_generator_mixes_gan_and_replay_goals_inside_the_box():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    cfg = GoalsConfig(n_new_goals=20, n_old_goals=10, goal_noise=0.5)
    gen = GoalGANGenerator(np.array([-3.0, -3.0]), np.array([7.0, 7.0]), cfg, replay_radius=0.3)
    assert gen.sample(rng).shape == (20, 2)  # empty replay at the start
    assert gen.replay.add(rng.uniform(0, 5, size=(200, 2))) >= 10
    goals = gen.sample(rng)
    assert goals.shape == (30, 2) and (goals >= -3).all() and (goals <= 7).all()


def test_uniform_goals_cover_the_box():
    gen = UniformGoals(np.array([-5.0, 0.0]), np.array([5.0, 1.0]), 300)
    goals = gen.sample(np.random.default_rng(0))
    assert goals.shape == (300, 2) and goals[:, 0].min() < -4 and goals[:, 1].max() > 0.9


PAPER_METHODS = {
    "goal-gan", "uniform", "uniform-l2", "sagg-riac", "self-play", "oracle",  # Fig. 2's curves
    "gan-fit-all", "goal-gan-true-label", "goal-gan-progress",  # supp. Fig. 8's ablations
    "oracle-feasible",  # Fig. 6's oracle: uniform over the feasible set
}
LATER_TEACHERS = {"alp-gmm", "covar-gmm", "riac", "mega"}  # beyond the paper (Portelas et al. 2019, Pitis et al. 2020)


def test_the_method_registry_holds_the_papers_methods_and_the_later_teachers_and_each_builds_a_generator():
    from goalgan_core.config import METHODS
    from goalgan_core.goals import GENERATORS
    from goalgan_core.methods import BEYOND_METHODS, BEYOND_VARIANTS, METHODS_BY_NAME
    from goalgan_core.study.plotting import METHOD_ORDER

    assert set(METHODS) - set(BEYOND_METHODS) - set(BEYOND_VARIANTS) == PAPER_METHODS
    assert set(BEYOND_METHODS) == LATER_TEACHERS
    assert {METHODS_BY_NAME[v].variant_of for v in BEYOND_VARIANTS} <= LATER_TEACHERS  # controls of teachers
    assert set(GENERATORS) == set(METHODS)  # the factories, kept apart from the specs
    assert METHOD_ORDER[0] == "goal-gan" and METHOD_ORDER[-1].startswith("oracle")  # the paper's legend order


def test_gan_scale_maps_the_goal_box_to_half_or_all_of_the_tanh_range():
    import numpy as np

    from goalgan_core.config import GoalsConfig
    from goalgan_core.goals.goal_gan import GoalGAN

    corner = np.array([[4.0, -1.0]])  # box centre (1, 1), half-widths (3, 2): the corner (4, -1)
    for scale, expected in (("2r", [0.5, -0.5]), ("r", [1.0, -1.0])):
        gan = GoalGAN(2, np.array([1.0, 1.0]), np.array([3.0, 2.0]), GoalsConfig(gan_scale=scale))
        np.testing.assert_allclose(gan._normalise(corner).numpy()[0], expected)


def test_rmsprop_accumulators_started_at_one_take_tf1_sized_first_steps():
    import torch

    from goalgan_core.config import GoalsConfig
    from goalgan_core.goals.goal_gan import GoalGAN

    for init in (0.0, 1.0):
        torch.manual_seed(0)
        gan = GoalGAN(2, np.zeros(2), np.ones(2), GoalsConfig(rmsprop_init=init, lr=1e-3))
        p = next(gan.discriminator.parameters())
        before = p.detach().clone()
        p.grad = torch.full_like(p, 0.5)
        gan.d_opt.step()
        step = (before - p.detach()).flatten()[0].item()
        # square_avg = 0.9 init + 0.1 g^2; step = lr g / (sqrt(square_avg) + eps)
        expected = 1e-3 * 0.5 / (np.sqrt(0.9 * init + 0.1 * 0.25) + 1e-10)
        assert step == pytest.approx(expected, rel=1e-5)


def test_every_fit_all_rule_has_its_training_set_and_replay_rule():
    from goalgan_core.config import FIT_ALL_RULES
    from goalgan_core.goals.goal_gan import REPLAY_GOALS, TRAINING_SETS

    assert set(TRAINING_SETS) == set(REPLAY_GOALS) == set(FIT_ALL_RULES)
