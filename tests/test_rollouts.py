"""The batched collector: budgets, the (time, slot) layout, and stepping only running episodes."""

import numpy as np
import pytest

from goalgan_core.config import EnvConfig
from goalgan_core.tasks import make_task
from goalgan_core.rollouts import GoalSchedule, collect


def random_actor(inputs, rng):
    return rng.uniform(-1, 1, size=(len(inputs), 2)) if rng is not None else np.zeros((len(inputs), 2))


@pytest.fixture
def task():
    return make_task(EnvConfig(name="point-maze", horizon=50, eval_horizon=50))


def _collect(task, budget, unit, overshoot="slots", n_slots=16, seed=0, goals=None):
    rng = np.random.default_rng(seed)
    goals = task.sample_feasible(40, rng) if goals is None else goals
    return collect(task, random_actor, goals, GoalSchedule(len(goals), rng), rng, budget=budget, unit=unit,
                   n_slots=n_slots, overshoot=overshoot)


@pytest.mark.parametrize("budget", [100, 777, 2000])
def test_an_episode_overshoot_batch_ends_within_one_episode_of_the_budget(task, budget):
    batch = _collect(task, budget, "steps", overshoot="episode")
    assert budget <= batch.n_steps < budget + task.horizon
    assert batch.episodes.length.sum() == batch.n_steps  # whole episodes only


def test_a_slots_overshoot_batch_may_end_a_partial_episode_per_slot_over(task):
    budget, slots = 777, 16
    batch = _collect(task, budget, "steps", overshoot="slots", n_slots=slots)
    assert budget <= batch.n_steps < budget + slots * task.horizon
    assert batch.n_steps >= _collect(task, budget, "steps", overshoot="episode", n_slots=slots).n_steps - task.horizon


def test_an_episodes_budget_runs_exactly_that_many_episodes(task):
    batch = _collect(task, 37, "episodes")
    assert len(batch.episodes.length) == 37 and batch.episodes.length.sum() == batch.n_steps


def test_the_layout_marks_each_episode_end_once_and_nothing_after_a_slot_ran_dry(task):
    batch = _collect(task, 500, "steps")
    assert (batch.dones & batch.active).sum() == len(batch.episodes.length)
    assert not batch.rewards[~batch.active].any()
    # t counts 0, 1, ... within an episode: every episode's first step has t == 0
    assert (batch.t[batch.active] == 0).sum() == len(batch.episodes.length)


class StepSpy:
    """The same task, recording how many rows each step was given."""

    def __init__(self, task, n_slots):
        self.task, self.n_slots, self.sizes = task, n_slots, []

    def step_batch(self, state, action):
        self.sizes.append(len(state))
        return self.task.step_batch(state, action)

    def __getattr__(self, name):
        return getattr(self.task, name)


def test_only_running_episodes_are_stepped_and_they_get_a_full_steps_numbers(task):
    spy = StepSpy(task, 16)
    rng = np.random.default_rng(3)
    goals = task.sample_feasible(40, rng)
    batch = collect(spy, random_actor, goals, GoalSchedule(40, rng), rng, budget=700, unit="steps", n_slots=16)
    assert min(spy.sizes) < 16  # the tail stepped fewer rows
    # reference: step every row every time (what the collector did before), same random streams
    rng = np.random.default_rng(3)
    goals2 = task.sample_feasible(40, rng)
    full = _collect_every_row(task, goals2, rng)
    np.testing.assert_array_equal(batch.achieved[batch.active], full.achieved[full.active])
    np.testing.assert_array_equal(batch.episodes.success, full.episodes.success)


def _collect_every_row(task, goals, rng):
    import goalgan_core.rollouts as rollouts

    original = rollouts._step_active
    rollouts._step_active = lambda task, state, action, active: task.step_batch(state, action)
    try:
        return collect(task, random_actor, goals, GoalSchedule(len(goals), rng), rng, budget=700, unit="steps",
                       n_slots=16)
    finally:
        rollouts._step_active = original
