"""The interface every goal generator implements, so the experiment loop never changes.

Per outer iteration the loop calls ``sample(rng)`` for the goal list, trains the policy on it,
then ``update(outcomes, visited, rng)`` with what happened. A generator that needs rollouts of
its own (the oracle's rejection sampling, learning-progress labels, self-play's Alice) gets them
from the ``TeacherContext`` the loop binds to it, which counts those steps apart from the
policy's training steps (docs/methods.md: ``teacher_env_steps`` vs ``env_steps``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Callable, NamedTuple, Optional

import numpy as np

from goalgan_core.envs.base import GoalTask
from goalgan_core.rollouts import Actor, Episodes, FixedGoalOrder, run_episodes, success_counts


class GoalOutcomes(NamedTuple):
    """What the policy did with this iteration's goal list."""

    goals: np.ndarray  # (n, goal_dim)
    attempts: np.ndarray  # (n,) episodes run towards each goal
    mean_return: np.ndarray  # (n,) estimated success probability R̄^g (nan where attempts == 0)
    labelled: np.ndarray  # (n,) bool: attempted often enough to be labelled
    goid: np.ndarray  # (n,) bool: label y_g = 1 (goal of intermediate difficulty)
    episodes: Optional[Episodes] = None  # the training episodes, in the order they ended


class TeacherContext:
    """What a teacher may use besides its own state: the task, the current goal-reaching policy,
    rollouts of it whose steps are counted as teacher-only (``steps``), and ``make_learner`` for
    a policy of its own: ``make_learner(input_dim, action_dim, hidden_sizes, init_std, learn_std)``
    returns an object with ``actor()``, ``update(batch, rewards)``, ``policy`` and ``baseline``
    (the loop passes ``learner.agent.PolicyLearner``)."""

    def __init__(self, task: GoalTask, actor: Callable[[], Actor], n_slots: int,
                 make_learner: Optional[Callable[..., object]] = None) -> None:
        self.task, self._actor, self.n_slots = task, actor, n_slots
        self._make_learner = make_learner
        self.steps = 0

    def make_learner(self, input_dim: int, action_dim: int, hidden_sizes: tuple[int, ...], init_std: float,
                     learn_std: bool):
        if self._make_learner is None:
            raise RuntimeError("this teacher trains a policy of its own; build its TeacherContext with make_learner")
        return self._make_learner(input_dim, action_dim, hidden_sizes, init_std, learn_std)

    def actor(self) -> Actor:
        """The current goal-reaching policy (Bob, in self-play)."""
        return self._actor()

    def rollout_successes(self, goals: np.ndarray, n_rollouts: int,
                          rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """(attempts, successes) per goal from ``n_rollouts`` new episodes each."""
        order = np.repeat(np.arange(len(goals)), n_rollouts)
        eps = run_episodes(self.task, self.actor(), goals, FixedGoalOrder(order), rng, n_episodes=len(order),
                           n_slots=self.n_slots)
        self.steps += int(eps.length.sum())
        return success_counts(eps, len(goals))

    def success_rates(self, goals: np.ndarray, n_rollouts: int, rng: np.random.Generator) -> np.ndarray:
        """Estimated success probability R̄^g of each goal from new rollouts."""
        attempts, successes = self.rollout_successes(goals, n_rollouts, rng)
        return successes / np.maximum(attempts, 1)


class GoalGenerator(ABC):
    """Chooses the goals the policy trains on."""

    context: Optional[TeacherContext] = None

    def bind(self, context: TeacherContext) -> None:
        """Called once by the loop, before ``initialize``."""
        self.context = context

    def initialize(self, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        """Called once before training with goal-space states visited by the initial policy."""
        return {}

    @abstractmethod
    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """The goal list for this outer iteration, shape (n, goal_dim)."""

    def update(self, outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        """Learn from the labelled outcomes; ``visited`` are goal-space states of the current policy.
        Returns scalars to log (namespaced 'goals/...')."""
        return {}

    def snapshot(self) -> dict[str, np.ndarray]:
        """Arrays describing the teacher's state after ``update``, stored per outer iteration
        (``teacher/iter_XXXX.npz``; e.g. SAGG-RIAC's regions). Empty: nothing stored."""
        return {}

    @property
    def replay_size(self) -> int:
        return 0

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass
