"""One policy-gradient step on a collected batch: baseline fit, GAE, TRPO.

Shared by the goal-reaching policy and by any teacher that trains a policy of its own
(asymmetric self-play's Alice), so there is one copy of the update.
"""

from __future__ import annotations

import numpy as np
import torch

from goalgan_core.config import TRPOConfig
from goalgan_core.learner.baseline import LinearFeatureBaseline, linear_features
from goalgan_core.learner.gae import gae_advantages
from goalgan_core.learner.policy import GaussianMLPPolicy
from goalgan_core.learner.trpo import trpo_update
from goalgan_core.threads import run_threads


def policy_update(policy: GaussianMLPPolicy, baseline: LinearFeatureBaseline, batch, trpo: TRPOConfig,
                  rewards: np.ndarray | None = None) -> dict[str, float]:
    """Baseline, GAE and one TRPO step on a batch of complete episodes (``rollouts.Batch``).

    ``rewards`` replaces ``batch.rewards`` (same (time, slot) layout) when a teacher computes its
    own reward after the episodes ended. Returns scalars to log under 'train/...'.
    """
    rewards = batch.rewards if rewards is None else rewards
    mask = batch.active
    inputs, t = batch.inputs[mask], batch.t[mask]
    features = linear_features(inputs, t)  # once for the prediction and the refit
    values = np.zeros(mask.shape)
    values[mask] = baseline.predict_features(features)
    adv, returns = gae_advantages(rewards, values, batch.dones, trpo.gamma, trpo.gae_lambda)
    baseline.fit_features(features, returns[mask])
    stats = trpo_update(policy, torch.as_tensor(inputs, dtype=torch.float32),
                        torch.as_tensor(batch.actions[mask], dtype=torch.float32),
                        torch.as_tensor(adv[mask], dtype=torch.float32), trpo, threads=run_threads())
    ret_var = returns[mask].var()
    explained = float(1 - (returns[mask] - values[mask]).var() / ret_var) if ret_var > 0 else float("nan")
    return {"train/mean_kl": stats.mean_kl, "train/linesearch_success": float(stats.linesearch_success),
            "train/surrogate_improvement": stats.loss_before - stats.loss_after,
            "train/explained_variance": explained}
