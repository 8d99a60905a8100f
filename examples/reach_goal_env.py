"""A goal env of one's own, trained with Goal GAN through the gymnasium adapter.

``ReachGoalEnv`` is a plain gymnasium goal env (Dict observations, ``compute_reward``): a point
in the square [-1, 1]^2 that moves by its action times 0.05 per step; a goal is reached within
0.1. ``make_task`` turns it into the batched task the training loop steps.

    PYTHONPATH=. goalgan run --env examples.reach_goal_env:make_task --scale smoke --out runs/reach
"""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from goalgan_core.envs.gym_adapter import GymGoalTask


class ReachGoalEnv(gymnasium.Env):
    def __init__(self):
        box = spaces.Box(-1.0, 1.0, (2,), dtype=np.float64)
        self.observation_space = spaces.Dict({"observation": box, "achieved_goal": box, "desired_goal": box})
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.position = np.zeros(2)
        self.goal = self.np_random.uniform(-1, 1, size=2)
        return self._obs(), {}

    def step(self, action):
        self.position = np.clip(self.position + 0.05 * np.clip(action, -1, 1), -1, 1)
        reward = float(self.compute_reward(self.position, self.goal, {}))  # continuing: the episode goes on
        return self._obs(), reward, False, False, {"is_success": reward > 0}

    def compute_reward(self, achieved_goal, desired_goal, info):
        return (np.linalg.norm(achieved_goal - desired_goal, axis=-1) < 0.1).astype(np.float64)

    def _obs(self):
        return {"observation": self.position.copy(), "achieved_goal": self.position.copy(),
                "desired_goal": self.goal.copy()}


def make_task(env_cfg, eval_cfg) -> GymGoalTask:
    return GymGoalTask(ReachGoalEnv, horizon=env_cfg.horizon, eval_horizon=env_cfg.eval_horizon,
                       eval_n_goals=eval_cfg.n_goals, name="reach-goal")
