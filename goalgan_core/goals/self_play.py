"""Asymmetric self-play (Sukhbaatar et al. 2017) adapted to goal reaching, as in the authors'
code (docs/methods.md, the "repeat" variant).

Alice is a policy of her own with one extra action component, STOP (she stops when
tanh(a_stop) > stop_threshold), and a horizon of ``horizon_factor * T``. Where she stops, mapped
to goal space, is a goal for Bob, the goal-reaching policy being trained. Alice's reward, given
at her last step, is ``gamma * max(0, t_B - t_A)`` with t_B the length of a Bob rollout towards
her point with what is left of the shared budget (``max(min_bob_horizon, 2T - t_A)``): Alice
prefers points that are quick for her and slow for Bob. Bob is not trained on those rollouts; he
trains, like every method, on the sparse goal reward, here towards ``n_goals`` of Alice's final
points drawn with replacement. Alice's steps and Bob's in-reward rollouts are teacher steps.
"""

from __future__ import annotations

import numpy as np

from goalgan_core.config import SelfPlayConfig, TRPOConfig
from goalgan_core.goals.base import GoalGenerator, TeacherContext
from goalgan_core.rollouts import Batch, EpisodeRules, FixedGoalOrder, collect, run_episodes


def alice_rewards(t_alice: np.ndarray, t_bob: np.ndarray, scale: float) -> np.ndarray:
    """R_A = scale * max(0, t_B - t_A) per self-play episode."""
    return scale * np.maximum(0.0, np.asarray(t_bob, dtype=np.float64) - np.asarray(t_alice, dtype=np.float64))


def bob_rewards(t_bob: np.ndarray, scale: float) -> np.ndarray:
    """R_B = -scale * t_B of the original method (not used for training here: Bob learns from
    the sparse goal reward, as in the authors' adaptation)."""
    return -scale * np.asarray(t_bob, dtype=np.float64)


def terminal_rewards(batch: Batch, per_episode: np.ndarray) -> np.ndarray:
    """A (time, slot) reward array with each episode's reward on its last step. Episodes in
    ``batch.episodes`` are ordered as their last steps appear in row-major (time, slot) order."""
    rewards = np.zeros(batch.rewards.shape)
    t_end, slot = np.nonzero(batch.dones & batch.active)
    rewards[t_end, slot] = per_episode
    return rewards


class SelfPlayGoals(GoalGenerator):
    def __init__(self, cfg: SelfPlayConfig, trpo: TRPOConfig) -> None:
        self.cfg, self.trpo = cfg, trpo
        self.alice = None  # her learner (policy, baseline, TRPO), from the context
        self._logs: dict[str, float] = {}

    def bind(self, context: TeacherContext) -> None:
        super().bind(context)
        task = context.task
        # Alice's input is her observation and a zero goal slot (she has no goal; the code feeds
        # her the wrapped env's stale goal); her output has the STOP component last.
        self.alice = context.make_learner(task.policy_input_dim, task.action_dim + 1, self.cfg.alice_hidden,
                                          self.cfg.alice_init_std, True)

    def _stop(self, action: np.ndarray) -> np.ndarray:
        return np.tanh(action[:, -1]) > self.cfg.stop_threshold

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        ctx, cfg = self.context, self.cfg
        task = ctx.task
        alice_horizon = cfg.horizon_factor * task.horizon
        no_goal = np.zeros((1, task.goal_dim))
        for _ in range(cfg.alice_iterations):
            batch = collect(task, self.alice.actor(), no_goal, lambda k: np.zeros(k, dtype=np.int64), rng,
                            budget=self.trpo.batch_size, unit=self.trpo.batch_unit, horizon=alice_horizon,
                            n_slots=ctx.n_slots, rules=EpisodeRules(stop=self._stop, goal_success=False))
            t_alice, points = batch.episodes.length, batch.episodes.final_achieved
            bob_horizon = np.maximum(cfg.min_bob_horizon, alice_horizon - t_alice)
            bob = run_episodes(task, ctx.actor(), points, FixedGoalOrder(np.arange(len(points))), rng,
                               n_episodes=len(points), n_slots=ctx.n_slots,
                               rules=EpisodeRules(goal_horizons=bob_horizon))
            t_bob = np.empty(len(points))
            t_bob[bob.goal_index] = bob.length
            r_alice = alice_rewards(t_alice, t_bob, cfg.reward_scale)
            stats = self.alice.update(batch, rewards=terminal_rewards(batch, r_alice))
            ctx.steps += batch.n_steps + int(bob.length.sum())
        stopped = float(np.mean(t_alice < alice_horizon))
        self._logs = {"goals/alice_reward": float(r_alice.mean()), "goals/alice_length": float(t_alice.mean()),
                      "goals/alice_stopped": stopped, "goals/bob_success": float(bob.success.mean()),
                      "goals/alice_mean_kl": stats["train/mean_kl"]}
        return points[rng.integers(len(points), size=cfg.n_goals)]

    def update(self, outcomes, visited, rng) -> dict[str, float]:
        return dict(self._logs)

    def state_dict(self) -> dict:
        return {"alice": self.alice.policy.state_dict(), "alice_baseline": self.alice.baseline.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.alice.policy.load_state_dict(state["alice"])
        self.alice.baseline.load_state_dict(state["alice_baseline"])
