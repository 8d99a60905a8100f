"""gymnasium views of a ``GoalTask``: a single env with Dict observations and a vector env.

Both follow the Gymnasium-Robotics ``GoalEnv`` contract: observations are dicts with
``observation``, ``achieved_goal`` and ``desired_goal``; ``compute_reward`` is vectorised over the
last axis; a goal is set with ``reset(options={"goal": g})``; ``info["is_success"]`` reports
success. The episode terminates on success (sparse reward 1) and is truncated at the horizon.
Training does not go through these wrappers: the collector steps the batched task directly.
They sit above the task registry (``tasks``), which builds the task that ``gymnasium.make``
names; ``envs.builtins`` registers them by their entry points.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from goalgan_core.config import EnvConfig
from goalgan_core.envs.base import GoalTask
from goalgan_core.tasks import make_task


def _task_from_kwargs(task: GoalTask | None, kwargs: dict[str, Any]) -> GoalTask:
    if task is not None:
        return task
    return make_task(EnvConfig(**kwargs))


def _observation_space(task: GoalTask) -> spaces.Dict:
    inf = np.full(task.obs_dim, np.inf)
    ginf = np.full(task.goal_dim, np.inf)
    return spaces.Dict({
        "observation": spaces.Box(-inf, inf, dtype=np.float64),
        "achieved_goal": spaces.Box(-ginf, ginf, dtype=np.float64),
        "desired_goal": spaces.Box(task.goal_low, task.goal_high, dtype=np.float64),
    })


def _check_goals(goals: Any, n: int, task: GoalTask) -> np.ndarray:
    goals = np.asarray(goals, dtype=np.float64).reshape(-1, task.goal_dim) if np.size(goals) else None
    if goals is None or goals.shape[0] not in (1, n):
        raise ValueError(f"options['goal'] must have {task.goal_dim} values per episode "
                         f"({n} episodes), got shape {np.shape(goals)}")
    return np.broadcast_to(goals, (n, task.goal_dim)).copy()


class _GoalSurface:
    """What both envs expose about the goal space: the box, feasibility and the reward."""

    task: GoalTask

    def is_feasible(self, goals: np.ndarray) -> np.ndarray:
        return self.task.is_feasible(goals)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        return self.task.compute_success(achieved_goal, desired_goal).astype(np.float64)

    @property
    def goal_space(self) -> spaces.Box:
        return spaces.Box(self.task.goal_low, self.task.goal_high, dtype=np.float64)


class GoalGANEnv(_GoalSurface, gymnasium.Env):
    """One episode of a goal task as a gymnasium env."""

    metadata = {"render_modes": []}

    def __init__(self, task: GoalTask | None = None, **env_kwargs: Any) -> None:
        self.task = _task_from_kwargs(task, env_kwargs)
        self.observation_space = _observation_space(self.task)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.task.action_dim,), dtype=np.float32)
        self._state = self.task.reset_batch(1, np.random.default_rng(0))
        self._goal = np.zeros((1, self.task.goal_dim))
        self._t = 0

    def _obs(self) -> dict[str, np.ndarray]:
        return {"observation": self.task.observe(self._state)[0].copy(),
                "achieved_goal": self.task.achieved_goal(self._state)[0].copy(),
                "desired_goal": self._goal[0].copy()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options and options.get("goal") is not None:
            self._goal = _check_goals(options["goal"], 1, self.task)
        else:
            self._goal = self.task.sample_feasible(1, self.np_random)
        self._state = self.task.reset_batch(1, self.np_random)
        self._t = 0
        return self._obs(), {"is_success": False}

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(1, self.task.action_dim)
        self._state, alive = self.task.step_batch(self._state, action)
        self._t += 1
        success = bool(self.task.compute_success(self.task.achieved_goal(self._state), self._goal)[0])
        terminated = success or not bool(alive[0])
        truncated = (not terminated) and self._t >= self.task.horizon
        return self._obs(), float(success), terminated, truncated, {"is_success": success}


class GoalGANVectorEnv(_GoalSurface, VectorEnv):
    """``num_envs`` episodes stepped as one batch; same-step autoreset with uniform feasible goals
    (or the goals last passed to ``reset(options={"goal": ...})``, one per env, kept across resets)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 1, task: GoalTask | None = None, **env_kwargs: Any) -> None:
        env_kwargs.pop("max_episode_steps", None)
        self.task = _task_from_kwargs(task, env_kwargs)
        self.num_envs = num_envs
        self.single_observation_space = _observation_space(self.task)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(self.task.action_dim,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._fixed_goals: np.ndarray | None = None
        self._np_random = np.random.default_rng()
        self._state = self.task.reset_batch(num_envs, self._np_random)
        self._goal = np.zeros((num_envs, self.task.goal_dim))
        self._t = np.zeros(num_envs, dtype=np.int64)

    def _obs(self) -> dict[str, np.ndarray]:
        return {"observation": self.task.observe(self._state).copy(),
                "achieved_goal": self.task.achieved_goal(self._state).copy(),
                "desired_goal": self._goal.copy()}

    def _new_goals(self, n: int, idx: np.ndarray | None = None) -> np.ndarray:
        if self._fixed_goals is not None:
            return self._fixed_goals if idx is None else self._fixed_goals[idx]
        return self.task.sample_feasible(n, self._np_random)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._np_random = np.random.default_rng(seed)
        if options and options.get("goal") is not None:
            self._fixed_goals = _check_goals(options["goal"], self.num_envs, self.task)
        self._goal = self._new_goals(self.num_envs)
        self._state = self.task.reset_batch(self.num_envs, self._np_random)
        self._t[:] = 0
        return self._obs(), {}

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, self.task.action_dim)
        self._state, alive = self.task.step_batch(self._state, actions)
        self._t += 1
        success = self.task.compute_success(self.task.achieved_goal(self._state), self._goal)
        terminated = success | ~alive
        truncated = ~terminated & (self._t >= self.task.horizon)
        done = terminated | truncated
        infos: dict[str, Any] = {"is_success": success.copy()}
        if done.any():
            final = self._obs()
            idx = np.nonzero(done)[0]
            final_obs = np.empty(self.num_envs, dtype=object)
            for i in idx:
                final_obs[i] = {k: v[i] for k, v in final.items()}
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            self._goal[idx] = self._new_goals(len(idx), idx)
            self._state[idx] = self.task.reset_batch(len(idx), self._np_random)
            self._t[idx] = 0
        return self._obs(), success.astype(np.float64), terminated, truncated, infos
