"""Any gymnasium goal env as a batched ``GoalTask``, so the training loop runs on it unchanged.

A gymnasium goal env (the Gymnasium-Robotics ``GoalEnv`` contract) has Dict observations with
``observation``, ``achieved_goal`` and ``desired_goal``, and a vectorised
``compute_reward(achieved_goal, desired_goal, info)``. ``GymGoalTask`` keeps a pool of copies of
the env; a row of the task state is [copy id, observation, achieved goal], so the collector can
restart, subset and step rows as it does for the built-in tasks. Copies are reused: one is free
once its episode ended (``end_episodes``) or when a step no longer includes it.

* Success, in this order: within ``epsilon`` where one is given; else the env's own success
  test, ``is_success(achieved_goal, desired_goal)`` (an argument, or a method of the unwrapped env;
  Gymnasium-Robotics' robot envs have it as ``_is_success``, the function behind their
  ``info["is_success"]``); else the env's ``compute_reward`` where it is sparse: a goal is reached
  where the reward equals its value at the goal itself (``compute_reward(g, g)``). The
  ``info["is_success"]`` of a step cannot be read directly: it reports on the env's own desired
  goal, not the curriculum's. A dense ``compute_reward`` (more than two values over random goal
  pairs, e.g. minus the distance) with none of these would never count a success: a one-line error.
* The env's own goal is not ours: the curriculum's goal enters the policy input and the success
  test, and an episode ends on success, at the horizon, or where the env says ``terminated`` (a
  robot that fell, as the built-in Ant's episodes end). An env that terminates on reaching its
  own desired goal should run with that off (Gymnasium-Robotics' ``continuing_task=True``, the
  PointMaze default).
* Optional hooks, as arguments or as methods of the unwrapped env: ``goal_box() -> (low, high)``,
  ``is_feasible(goals) -> bool array``, ``is_success(achieved, desired) -> bool array``,
  ``test_goals() -> array``. Defaults: the desired-goal
  space's bounds (an unbounded space is a one-line error asking for a box), every goal in the
  box feasible, and a uniform grid over the box (``eval.n_goals`` points, feasible ones only).

``goalgan run --env gym:ENV_ID`` uses the defaults; a factory of one's own
(``--env module:factory``) passes the hooks. Stepping goes through the env copies one at a time
in Python, so a step costs what the env costs (``benchmarks/run.py`` measures it).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Optional

import gymnasium
import numpy as np

from goalgan_core.envs.base import GoalTask
from goalgan_core.errors import ConfigError

MAX_SLOTS = 64
"""Episodes stepped side by side (env copies in use at once): each copy is a full env."""


def _make_env(env_id: str, kwargs: dict[str, Any]):
    try:
        return gymnasium.make(env_id, **kwargs).unwrapped
    except gymnasium.error.Error as err:
        raise ConfigError(f"gymnasium cannot make {env_id!r}: {err}") from None


class GymGoalTask(GoalTask):
    """A gymnasium goal env (by id, or a callable returning a new env) as a batched task."""

    def __init__(self, env: str | Callable[[], Any], horizon: int, eval_horizon: int | None = None,
                 goal_low: Optional[np.ndarray] = None, goal_high: Optional[np.ndarray] = None,
                 is_feasible: Optional[Callable[[np.ndarray], np.ndarray]] = None,
                 test_goals: Optional[np.ndarray] = None, epsilon: Optional[float] = None,
                 is_success: Optional[Callable[[np.ndarray, np.ndarray], np.ndarray]] = None,
                 eval_n_goals: int = 100, env_kwargs: Optional[dict[str, Any]] = None, name: str | None = None,
                 max_slots: int = MAX_SLOTS) -> None:
        self._make = (lambda: _make_env(env, dict(env_kwargs or {}))) if isinstance(env, str) else env
        self.name = name or (f"gym:{env}" if isinstance(env, str) else getattr(env, "__name__", "gym-env"))
        first = self._make()
        space = getattr(first, "observation_space", None)
        keys = ("observation", "achieved_goal", "desired_goal")
        if not isinstance(space, gymnasium.spaces.Dict) or any(k not in space.spaces for k in keys):
            raise ConfigError(f"{self.name}: not a goal env: its observations must be a Dict with "
                              f"{', '.join(keys)}")
        self._is_success = None if epsilon is not None else (
            is_success or _method(first, "is_success") or _method(first, "_is_success"))
        if not callable(getattr(first, "compute_reward", None)) and epsilon is None and self._is_success is None:
            raise ConfigError(f"{self.name}: the env has no compute_reward(achieved_goal, desired_goal, info); "
                              f"give epsilon (a success radius) or is_success(achieved, desired) instead")
        self._envs = [first]
        self._live: set[int] = set()
        self.obs_dim = int(np.prod(space["observation"].shape))
        self.goal_dim = int(np.prod(space["desired_goal"].shape))
        self.action_dim = int(np.prod(first.action_space.shape))
        self._action_low, self._action_high = first.action_space.low, first.action_space.high
        self.horizon, self.eval_horizon = int(horizon), int(eval_horizon or horizon)
        self.max_slots = max_slots
        low, high = goal_low, goal_high
        if low is None and callable(getattr(first, "goal_box", None)):
            low, high = first.goal_box()
        if low is None:
            low, high = space["desired_goal"].low, space["desired_goal"].high
        self.goal_low = np.asarray(low, dtype=np.float64).reshape(self.goal_dim)
        self.goal_high = np.asarray(high, dtype=np.float64).reshape(self.goal_dim)
        if not (np.isfinite(self.goal_low).all() and np.isfinite(self.goal_high).all()):
            raise ConfigError(f"{self.name}: its desired-goal space is unbounded; give the goal box (goal_low, "
                              f"goal_high) through a factory (--env module:factory) or a goal_box() method")
        self._feasible = is_feasible or getattr(first, "is_feasible", None)
        self.epsilon = float(epsilon) if epsilon is not None else math.nan
        self._epsilon_given = epsilon is not None
        if not self._epsilon_given and self._is_success is None:
            self._check_sparse(first)
        self._test_goals = test_goals if test_goals is not None else (
            first.test_goals() if callable(getattr(first, "test_goals", None)) else None)
        self.eval_n_goals = eval_n_goals

    # ------------------------------------------------------------------ env copies
    def _take(self, n: int) -> list[int]:
        free = [i for i in range(len(self._envs)) if i not in self._live]
        while len(free) < n:
            self._envs.append(self._make())
            free.append(len(self._envs) - 1)
        taken = free[:n]
        self._live.update(taken)
        return taken

    def end_episodes(self, state: np.ndarray) -> None:
        self._live.difference_update(int(i) for i in state[:, 0])

    def _row(self, copy: int, obs: dict) -> np.ndarray:
        return np.concatenate([[copy], np.ravel(obs["observation"]), np.ravel(obs["achieved_goal"])])

    def reset_batch(self, n: int, rng: np.random.Generator) -> np.ndarray:
        rng = rng if rng is not None else np.random.default_rng(0)
        rows = []
        for copy in self._take(n):
            obs, _ = self._envs[copy].reset(seed=int(rng.integers(2**31 - 1)))
            rows.append(self._row(copy, obs))
        return np.array(rows, dtype=np.float64).reshape(n, 1 + self.obs_dim + self.goal_dim)

    def step_batch(self, state: np.ndarray, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        action = np.clip(action, -1.0, 1.0)
        scale = (self._action_high - self._action_low) / 2
        action = self._action_low + (action + 1.0) * scale  # [-1, 1] to the env's action box
        out = np.empty_like(state)
        copies = state[:, 0].astype(np.int64)
        alive = np.ones(len(state), dtype=bool)
        for k, copy in enumerate(copies):
            obs, _, terminated, _, _ = self._envs[copy].step(action[k].reshape(self._envs[copy].action_space.shape))
            out[k] = self._row(copy, obs)
            alive[k] = not terminated  # the env ended its episode: the collector ends the row there
        self._live = set(copies.tolist())
        return out, alive

    # ------------------------------------------------------------------ the GoalTask surface
    def observe(self, state: np.ndarray) -> np.ndarray:
        return state[:, 1:1 + self.obs_dim]

    def achieved_goal(self, state: np.ndarray) -> np.ndarray:
        return state[:, 1 + self.obs_dim:]

    def within_epsilon(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        if self._epsilon_given:
            return super().within_epsilon(achieved, desired)
        achieved = np.asarray(achieved, dtype=np.float64)
        desired = np.broadcast_to(np.asarray(desired, dtype=np.float64), achieved.shape)
        env = self._envs[0]
        flat_a, flat_d = achieved.reshape(-1, self.goal_dim), desired.reshape(-1, self.goal_dim)
        if self._is_success is not None:
            return np.asarray(self._is_success(flat_a, flat_d), dtype=bool).reshape(achieved.shape[:-1])
        reward = np.asarray(env.compute_reward(flat_a, flat_d, {}), dtype=np.float64)
        at_goal = np.asarray(env.compute_reward(flat_d, flat_d, {}), dtype=np.float64)
        return (reward >= at_goal).reshape(achieved.shape[:-1])

    def _check_sparse(self, env, pairs: int = 64) -> None:
        """Success from ``compute_reward`` needs a sparse reward (two values: at the goal and not).
        A dense one (e.g. minus the distance, Gymnasium-Robotics' ``*Dense`` envs) equals its value at
        the goal only at distance 0, so nothing would ever count as reached: refuse it in one line."""
        rng = np.random.default_rng(0)
        goals = rng.uniform(self.goal_low, self.goal_high, size=(2 * pairs, self.goal_dim))
        rewards = np.asarray(env.compute_reward(goals[:pairs], goals[pairs:], {}), dtype=np.float64)
        if len(np.unique(np.round(rewards, 12))) > 2:
            raise ConfigError(f"{self.name}: compute_reward is dense ({len(np.unique(rewards))} different values over "
                              f"{pairs} goal pairs), so success cannot be read off it; give epsilon (a success "
                              "radius: GymGoalTask(epsilon=...) or --set env.epsilon=...) or the env's "
                              "is_success(achieved, desired)")

    def is_feasible(self, goals: np.ndarray) -> np.ndarray:
        goals = np.asarray(goals, dtype=np.float64)
        inside = np.all((goals >= self.goal_low) & (goals <= self.goal_high), axis=-1)
        if self._feasible is None:
            return inside
        return inside & np.asarray(self._feasible(goals), dtype=bool)

    def test_goals(self) -> np.ndarray:
        if self._test_goals is not None:
            return np.asarray(self._test_goals, dtype=np.float64)
        per_axis = max(2, round(self.eval_n_goals ** (1 / self.goal_dim)))
        axes = [np.linspace(lo, hi, 2 * per_axis + 1)[1::2] for lo, hi in zip(self.goal_low, self.goal_high)]
        grid = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
        return grid[self.is_feasible(grid)]


def _method(env, name: str):
    found = getattr(env, name, None)
    return found if callable(found) else None


def resolve_gym_id(env_id: str) -> str:
    """``module:ENV_ID`` imports ``module`` (which registers its envs) and gives ``ENV_ID``."""
    if ":" not in env_id:
        return env_id
    import importlib

    module, _, env_id = env_id.partition(":")
    try:
        importlib.import_module(module)
    except ImportError as err:
        raise ConfigError(f"env 'gym:{module}:{env_id}': cannot import {module!r} ({err})") from None
    return env_id


def gym_task_defaults(env_id: str) -> dict[str, Any]:
    """Config values a ``gym:ENV_ID`` task takes from its registration: the episode length."""
    try:
        spec = gymnasium.spec(resolve_gym_id(env_id))
    except gymnasium.error.Error as err:
        raise ConfigError(f"env 'gym:{env_id}': {err}") from None
    steps = spec.max_episode_steps
    return {"env.horizon": steps, "env.eval_horizon": steps} if steps else {}


def make_gym_task(env_id: str, env, evaluation) -> GymGoalTask:
    """The task of ``--env gym:ENV_ID`` with the defaults above."""
    return GymGoalTask(resolve_gym_id(env_id), horizon=env.horizon, eval_horizon=env.eval_horizon, epsilon=env.epsilon,
                       eval_n_goals=evaluation.n_goals, name=f"gym:{env_id}")
