"""A policy with its value baseline and TRPO update, as one object a teacher can be handed.

Teachers with a policy of their own (asymmetric self-play's Alice) get one from the loop through
``TeacherContext.make_learner``, so the goal generators never import the learner.
"""

from __future__ import annotations

from goalgan_core.config import TRPOConfig
from goalgan_core.learner.baseline import LinearFeatureBaseline
from goalgan_core.learner.policy import GaussianMLPPolicy
from goalgan_core.learner.update import policy_update


class PolicyLearner:
    def __init__(self, input_dim: int, action_dim: int, hidden_sizes: tuple[int, ...], init_std: float,
                 learn_std: bool, trpo: TRPOConfig) -> None:
        self.policy = GaussianMLPPolicy(input_dim, action_dim, hidden_sizes, init_std, learn_std=learn_std)
        self.baseline = LinearFeatureBaseline()
        self.trpo = trpo

    def actor(self):
        """The current policy as ``act(inputs, rng)`` (``GaussianMLPPolicy.numpy_actor``)."""
        return self.policy.numpy_actor()

    def update(self, batch, rewards=None) -> dict[str, float]:
        """Baseline, GAE and one TRPO step on a batch (``learner.update.policy_update``)."""
        return policy_update(self.policy, self.baseline, batch, self.trpo, rewards=rewards)
