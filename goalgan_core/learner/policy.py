"""Gaussian MLP policy pi(a | s, g) with a state-independent learned log-std (rllab style).

The policy input is the agent observation with the goal appended. Hidden units are tanh, the
mean output is linear, weights are Glorot-uniform, biases zero, log-std starts at log(init_std).
Rollouts use ``numpy_actor()``: the same network evaluated in numpy, which for the small batches
of the collector is several times faster than a torch forward (benchmarks/ measures it).
"""

from __future__ import annotations

import copy
import math
from typing import Callable

import numpy as np
import torch
from torch import nn


TORCH_BATCH_THRESHOLD = 512
"""Rows from which ``numpy_actor`` evaluates the network with torch instead of numpy."""


class GaussianMLPPolicy(nn.Module):
    def __init__(self, input_dim: int, action_dim: int, hidden_sizes: tuple[int, ...],
                 init_std: float = 1.0, learn_std: bool = True) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        last = input_dim
        for width in hidden_sizes:
            layers += [nn.Linear(last, width), nn.Tanh()]
            last = width
        layers.append(nn.Linear(last, action_dim))
        self.mean_net = nn.Sequential(*layers)
        for module in self.mean_net:
            if isinstance(module, nn.Linear):
                nn.init.xavier_uniform_(module.weight)
                nn.init.zeros_(module.bias)
        self.log_std = nn.Parameter(torch.full((action_dim,), math.log(init_std)), requires_grad=learn_std)
        self.input_dim, self.action_dim = input_dim, action_dim

    def trainable_parameters(self) -> list[nn.Parameter]:
        """Mean-network parameters, then the log-std if it is learned: the flat-vector order of TRPO."""
        params = list(self.mean_net.parameters())
        return params + [self.log_std] if self.log_std.requires_grad else params

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and log-std of the action distribution (log-std broadcast to the batch)."""
        mean = self.mean_net(obs)
        return mean, self.log_std.expand_as(mean)

    def log_prob(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        mean, log_std = self(obs)
        return gaussian_log_prob(actions, mean, log_std)

    def numpy_actor(self) -> Callable[[np.ndarray, np.random.Generator | None], np.ndarray]:
        """A snapshot of the current weights as ``act(inputs, rng)`` on numpy arrays: samples
        actions (``rng=None`` returns the mean). Take a new snapshot after every update.

        Small batches run the network in numpy float32 (no torch dispatch overhead: about 3x
        faster at 128 rows); large ones in torch, whose vectorised tanh wins from about a
        thousand rows (benchmarks/run.py measures both). Noise always comes from ``rng``.
        """
        weights = [(m.weight.detach().numpy().T.astype(np.float32), m.bias.detach().numpy().astype(np.float32))
                   for m in self.mean_net if isinstance(m, nn.Linear)]
        std = np.exp(self.log_std.detach().numpy().astype(np.float64))
        net = copy.deepcopy(self.mean_net).requires_grad_(False)

        def act(inputs: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
            h = np.asarray(inputs, dtype=np.float32)
            if len(h) >= TORCH_BATCH_THRESHOLD:
                with torch.no_grad():
                    mean = net(torch.from_numpy(h)).numpy().astype(np.float64)
            else:
                for w, b in weights[:-1]:
                    h = np.tanh(h @ w + b)
                mean = (h @ weights[-1][0] + weights[-1][1]).astype(np.float64)
            if rng is None:
                return mean
            return mean + std * rng.standard_normal(mean.shape)

        return act


def gaussian_log_prob(actions: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """Log density of a diagonal Gaussian, summed over the action dimensions."""
    z = (actions - mean) / log_std.exp()
    return (-0.5 * z.pow(2) - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)


def gaussian_kl(mean0: torch.Tensor, log_std0: torch.Tensor, mean1: torch.Tensor, log_std1: torch.Tensor) -> torch.Tensor:
    """KL(N0 || N1) of diagonal Gaussians, summed over action dimensions (one value per row)."""
    var0, var1 = (2 * log_std0).exp(), (2 * log_std1).exp()
    return (log_std1 - log_std0 + (var0 + (mean0 - mean1).pow(2)) / (2 * var1) - 0.5).sum(-1)


class NumpyPolicy:
    """A trained policy for users: ``act(observation, goal, deterministic=True)`` in numpy.

    Takes one observation (1-D) or a batch (2-D), as the gymnasium env's
    ``observation["observation"]``, and returns actions of the same rank. The task builds the
    policy input from them (``GoalTask.observation_input``: the goal and any task extras).
    """

    def __init__(self, policy: GaussianMLPPolicy, task, config=None) -> None:
        self.policy, self.task, self.config = policy, task, config
        self._act = policy.numpy_actor()

    def make_env(self, num_envs: int | None = None, episode: str = "training"):
        """The gymnasium env this policy trained in: the run's own task and dynamics.

        ``gymnasium.make("goalgan/PointMaze-v0")`` builds the env from the ``EnvConfig``
        defaults, which are not a run's (the code profile's mazes train at ``accel_max`` 4.8, the
        N-dim point mass at 2.0), so a policy replayed there sees other dynamics and covers less
        without any error. This env is built from the run's ``config.json`` instead (any task:
        built-in, registered, ``module:factory`` or ``gym:``). ``num_envs`` gives the batched
        ``GoalGANVectorEnv``; ``episode="evaluation"`` truncates at the coverage evaluation's
        episode length (``env.eval_horizon``) rather than the training one.
        """
        from dataclasses import replace

        from goalgan_core.gym_envs import GoalGANEnv, GoalGANVectorEnv
        from goalgan_core.tasks import make_task

        if self.config is None:
            raise ValueError("this policy does not know its run's config; load it with goalgan_core.load_policy(run_dir)")
        if episode not in ("training", "evaluation"):
            raise ValueError(f"episode={episode!r}: use 'training' or 'evaluation'")
        env = self.config.env
        if episode == "evaluation":
            env = replace(env, horizon=env.eval_horizon)
        task = make_task(env, self.config.eval)
        return GoalGANEnv(task=task) if num_envs is None else GoalGANVectorEnv(num_envs, task=task)

    def act(self, observation: np.ndarray, goal: np.ndarray, deterministic: bool = True,
            rng: np.random.Generator | None = None) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs2 = np.atleast_2d(obs)
        goal2 = np.broadcast_to(np.atleast_2d(np.asarray(goal, dtype=np.float64)), (len(obs2), self.task.goal_dim))
        inputs = self.task.observation_input(obs2, goal2)
        if inputs.shape[1] != self.policy.input_dim:
            raise ValueError(f"observation of width {obs2.shape[1]} gives a policy input of {inputs.shape[1]} values; "
                             f"this policy takes {self.policy.input_dim} (an observation of the run's task: "
                             f"{self.task.obs_dim} values)")
        action = self._act(inputs, None if deterministic else (rng or np.random.default_rng()))
        return action[0] if single else action
