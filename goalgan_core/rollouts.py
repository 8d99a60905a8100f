"""Batched rollout collection: many episodes stepped side by side, policy in the loop.

The collector keeps ``n_slots`` episodes running; when one ends (success, failure or horizon) it is
recorded and, while the budget is not met, a new episode starts in its slot with the next goal.
Everything is numpy; one policy evaluation and one env step per time step serve all slots.

Data comes back in a (time, slot) layout, ``active`` marking real steps, so GAE runs as one
reversed loop over time vectorised across slots (a slot holds consecutive episodes, ``dones``
separates them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple, Optional

import numpy as np

from goalgan_core.config import GOAL_DRAWS
from goalgan_core.envs.base import GoalTask

Actor = Callable[[np.ndarray, Optional[np.random.Generator]], np.ndarray]


class Episodes(NamedTuple):
    """One row per finished episode."""

    goal_index: np.ndarray  # (E,) index into the goal array the episodes were drawn from
    success: np.ndarray  # (E,) bool: reached the goal (R = 1) before the horizon
    length: np.ndarray  # (E,) steps taken
    start_achieved: np.ndarray  # (E, goal_dim) f(s_0), where the episode started
    final_achieved: np.ndarray  # (E, goal_dim) f(s_T), where it ended


class Batch(NamedTuple):
    """Steps of complete episodes in (time, slot) layout."""

    inputs: np.ndarray  # (T, K, task.policy_input_dim): policy inputs (observation, goal)
    actions: np.ndarray  # (T, K, action_dim): raw (unclipped) policy samples
    rewards: np.ndarray  # (T, K): sparse success reward
    dones: np.ndarray  # (T, K): last step of an episode
    active: np.ndarray  # (T, K): a real step (False after the slot ran out of episodes)
    t: np.ndarray  # (T, K): step index within the episode
    achieved: np.ndarray  # (T, K, goal_dim): goal-space state reached by the step
    episodes: Episodes

    @property
    def n_steps(self) -> int:
        return int(self.active.sum())


class GoalSchedule:
    """Goal per episode from a goal list, as rllab-curriculum's ``UniformListStateGenerator``:
    ``draw='first-pass'`` (its ``with_replacement=False``, the maze and Ant launchers) takes every
    goal once in random order, then uniformly with replacement; ``draw='iid'`` (its default
    ``with_replacement=True``, the N-dim launcher) draws uniformly with replacement from the
    start. One schedule is shared by the TRPO iterations of an outer iteration."""

    def __init__(self, n_goals: int, rng: np.random.Generator, draw: str = "first-pass") -> None:
        if draw not in GOAL_DRAWS:
            raise ValueError(f"goal draw {draw!r}: expected one of {', '.join(GOAL_DRAWS)}")
        self.n_goals, self.rng = n_goals, rng
        self._first_pass = rng.permutation(n_goals) if draw == "first-pass" else np.empty(0, dtype=np.int64)
        self._next = 0

    def __call__(self, k: int) -> np.ndarray:
        take = self._first_pass[self._next:self._next + k]
        self._next += len(take)
        if len(take) < k:
            take = np.concatenate([take, self.rng.integers(self.n_goals, size=k - len(take))])
        return take


class FixedGoalOrder:
    """Goals in a given order (evaluation: each test goal n_rollouts times)."""

    def __init__(self, goal_index: np.ndarray) -> None:
        self.goal_index, self._next = np.asarray(goal_index), 0

    def __call__(self, k: int) -> np.ndarray:
        take = self.goal_index[self._next:self._next + k]
        self._next += len(take)
        return take


@dataclass(frozen=True)
class EpisodeRules:
    """How episodes run beyond the task's own rules: the options some baselines need."""

    dist_reward_weight: float = 0.0
    """w > 0 adds -w * ||f(s) - g|| to every step's reward (Uniform Sampling with L2 loss)."""
    goal_horizons: Optional[np.ndarray] = None
    """A horizon per goal (self-play: Bob gets what Alice left of the budget)."""
    stop: Optional[Callable[[np.ndarray], np.ndarray]] = None
    """``stop(action)`` ends the episodes whose action asks to stop; only the first
    ``task.action_dim`` action components reach the task (self-play: Alice's STOP action)."""
    goal_success: bool = True
    """False: reaching the goal never ends an episode (Alice has none)."""


PLAIN = EpisodeRules()


def collect(task: GoalTask, act: Actor, goals: np.ndarray, next_goals: Callable[[int], np.ndarray],
            rng: np.random.Generator, *, budget: int, unit: str = "episodes", horizon: int | None = None,
            n_slots: int = 128, deterministic: bool = False, rules: EpisodeRules = PLAIN,
            overshoot: str = "slots") -> Batch:
    """A training batch: complete episodes until ``budget`` episodes (or at least ``budget``
    steps) are done, every step recorded for the policy update.

    In 'steps' mode, with ``overshoot='slots'`` a new episode starts while fewer than ``budget``
    steps were taken, so the batch may exceed the budget by the unfinished parts of the last
    episodes (at most one per slot); with ``overshoot='episode'`` one starts only while the steps
    taken plus what the running episodes may still take (their horizons) stay below the budget,
    so the batch holds at least ``budget`` and fewer than ``budget + horizon`` steps, as rllab's
    sampler, which runs whole episodes one after another until the budget is met.
    """
    return _step_episodes(task, act, goals, next_goals, rng, budget, unit, horizon, n_slots, True, deterministic,
                          rules, overshoot)


def run_episodes(task: GoalTask, act: Actor, goals: np.ndarray, next_goals: Callable[[int], np.ndarray],
                 rng: np.random.Generator, *, n_episodes: int, horizon: int | None = None, n_slots: int = 128,
                 deterministic: bool = False, rules: EpisodeRules = PLAIN) -> Episodes:
    """``n_episodes`` complete episodes and their outcomes only, nothing recorded for learning:
    coverage evaluation, a teacher's labelling rollouts, Bob's attempts."""
    return _step_episodes(task, act, goals, next_goals, rng, n_episodes, "episodes", horizon, n_slots, False,
                          deterministic, rules, "slots")


def _step_episodes(task: GoalTask, act: Actor, goals: np.ndarray, next_goals: Callable[[int], np.ndarray],
                   rng: np.random.Generator, budget: int, unit: str, horizon: int | None, n_slots: int,
                   record: bool, deterministic: bool, rules: EpisodeRules, overshoot: str) -> Batch | Episodes:
    """The stepping loop behind ``collect`` and ``run_episodes``: ``n_slots`` episodes side by
    side, a slot restarting with the next goal when its episode ends."""
    dist_reward_weight, goal_horizons, stop = rules.dist_reward_weight, rules.goal_horizons, rules.stop
    goal_success = rules.goal_success
    horizon = horizon or task.horizon
    goals = np.asarray(goals, dtype=np.float64)
    if goal_horizons is not None:
        goal_horizons = np.asarray(goal_horizons, dtype=np.int64)
        horizon = int(goal_horizons.max())
    n_slots = min(n_slots, getattr(task, "max_slots", None) or n_slots)  # e.g. a pool of gymnasium envs
    if unit == "episodes":
        n_slots = max(1, min(n_slots, budget))
    else:
        n_slots = max(1, min(n_slots, -(-budget // horizon)))
    state = task.reset_batch(n_slots, rng)
    goal = np.zeros((n_slots, task.goal_dim))
    reachable = np.zeros(n_slots, dtype=bool)  # can the slot's goal count as reached (task.reachable)
    gid = np.zeros(n_slots, dtype=np.int64)
    t = np.zeros(n_slots, dtype=np.int64)
    slot_horizon = np.full(n_slots, horizon, dtype=np.int64)
    active = np.zeros(n_slots, dtype=bool)
    start_point = np.zeros((n_slots, task.goal_dim))
    started = steps = 0
    ep_goal, ep_success, ep_length, ep_start, ep_final = [], [], [], [], []
    rec: dict[str, list] = {k: [] for k in ("inputs", "actions", "rewards", "dones", "active", "t", "achieved")}

    def start(slots: np.ndarray) -> None:
        nonlocal started
        if unit == "episodes":
            slots = slots[: max(0, budget - started)]
        elif steps >= budget:
            return
        elif overshoot == "episode":
            committed = steps + int((slot_horizon[active] - t[active]).sum())
            slots = slots[: max(0, -(-(budget - committed) // horizon))]
        ids = next_goals(len(slots))
        slots = slots[: len(ids)]
        if len(slots) == 0:
            return
        gid[slots], goal[slots] = ids, goals[ids]
        reachable[slots] = task.reachable(goals[ids]) & goal_success
        if goal_horizons is not None:
            slot_horizon[slots] = goal_horizons[ids]
        state[slots] = task.reset_batch(len(slots), rng)
        start_point[slots] = task.achieved_goal(state[slots])
        t[slots], active[slots] = 0, True
        started += len(slots)

    start(np.arange(n_slots))
    while active.any():
        inputs = task.policy_input(state, goal)
        action = act(inputs, None if deterministic else rng)
        state, alive = _step_active(task, state, action if stop is None else action[:, :task.action_dim], active)
        achieved = task.achieved_goal(state)
        success = task.within_epsilon(achieved, goal) & reachable & active
        t[active] += 1
        done = active & (success | ~alive | (t >= slot_horizon))
        if stop is not None:
            done |= active & stop(action)
        steps += int(active.sum())
        if record:
            reward = success.astype(np.float64)
            if dist_reward_weight:
                reward -= dist_reward_weight * np.linalg.norm(achieved - goal, axis=1) * active
            rec["inputs"].append(inputs)
            rec["actions"].append(action)
            rec["rewards"].append(reward)
            rec["dones"].append(done | ~active)
            rec["active"].append(active.copy())
            rec["t"].append(t - 1)
            rec["achieved"].append(achieved.copy())
        if done.any():
            ended = np.nonzero(done)[0]
            ep_goal.append(gid[ended].copy())
            ep_success.append(success[ended].copy())
            ep_length.append(t[ended].copy())
            ep_start.append(start_point[ended].copy())
            ep_final.append(achieved[ended].copy())
            active[ended] = False
            task.end_episodes(state[ended])
            start(ended)
    empty = np.zeros((0, task.goal_dim))
    episodes = Episodes(np.concatenate(ep_goal) if ep_goal else np.zeros(0, np.int64),
                        np.concatenate(ep_success) if ep_success else np.zeros(0, bool),
                        np.concatenate(ep_length) if ep_length else np.zeros(0, np.int64),
                        np.concatenate(ep_start) if ep_start else empty,
                        np.concatenate(ep_final) if ep_final else empty)
    if not record:
        return episodes
    arrays = {k: np.stack(v) for k, v in rec.items()}
    return Batch(episodes=episodes, **arrays)


def _step_active(task: GoalTask, state: np.ndarray, action: np.ndarray,
                 active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Step only the slots with a running episode (the rest are restarted before they are read);
    rows are independent, so the running ones get the numbers a full step would give them."""
    if active.all():
        return task.step_batch(state, action)
    rows = np.nonzero(active)[0]
    alive = np.ones(len(state), dtype=bool)
    state = state.copy()
    state[rows], alive[rows] = task.step_batch(state[rows], action[rows])
    return state, alive


def pool_episodes(parts: list[Episodes]) -> Episodes:
    """Concatenate the episodes of several batches (in order)."""
    return Episodes(*(np.concatenate(field) for field in zip(*parts)))


def success_counts(episodes: Episodes, n_goals: int) -> tuple[np.ndarray, np.ndarray]:
    """Attempts and successes per goal index."""
    attempts = np.bincount(episodes.goal_index, minlength=n_goals)
    successes = np.bincount(episodes.goal_index, weights=episodes.success.astype(np.float64), minlength=n_goals)
    return attempts, successes
