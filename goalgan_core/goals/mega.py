"""A density-based goal selector in the style of MEGA (Pitis, Chan, Zhao, Stadie & Ba, ICML 2020,
"Maximum Entropy Gain Exploration"; reference code spitis/mrl, its density-based achieved-goal
curriculum).

The policy is sent to the sparsest part of what it has already achieved: a kernel density estimate
(scikit-learn, Gaussian kernel) is fitted on achieved goals, standardised per axis, and each goal
of the list is the least dense of ``mega_candidates`` achieved goals drawn from the buffer. Where
it differs from MEGA: MEGA also discards candidates whose goal-conditioned value is below a cutoff
(an off-policy critic estimates it); the TRPO learner here has no goal-conditioned critic, so every
achieved goal is a candidate. The buffer holds ``mega_per_iteration`` states drawn each outer
iteration from those the policy visited (the initial policy's first), first in, first out.
"""

from __future__ import annotations

import numpy as np

from goalgan_core.config import TeacherConfig
from goalgan_core.goals.base import GoalGenerator, GoalOutcomes


KDE_RTOL = 1e-3
"""Relative tolerance of scikit-learn's tree-based density (0 is exact): a fourth of the exact
evaluation's time, and densities to 0.1%, far finer than the differences the argmin acts on."""


def least_dense(candidates: np.ndarray, fitted_on: np.ndarray, bandwidth: float) -> np.ndarray:
    """For candidates of shape (n, c, d): per row, the candidate of lowest Gaussian-kernel density
    under a KDE of ``fitted_on`` (points standardised by their own mean and std, as mrl's)."""
    from sklearn.neighbors import KernelDensity

    mean, std = fitted_on.mean(axis=0), fitted_on.std(axis=0) + 1e-8
    kde = KernelDensity(kernel="gaussian", bandwidth=bandwidth, rtol=KDE_RTOL).fit((fitted_on - mean) / std)
    n, c, d = candidates.shape
    log_density = kde.score_samples(((candidates - mean) / std).reshape(n * c, d)).reshape(n, c)
    return candidates[np.arange(n), np.argmin(log_density, axis=1)]


class AchievedGoals:
    """The achieved-goal pool: ``mega_per_iteration`` states drawn each outer iteration from those
    the policy visited (the initial policy's first), first in, first out up to ``mega_buffer``.
    MEGA draws its candidates from it, and the informed teachers (``teacher.random_source =
    "achieved"``) their random share."""

    def __init__(self, cfg: TeacherConfig, dim: int) -> None:
        self.cfg = cfg
        self.achieved = np.zeros((0, dim))

    def __len__(self) -> int:
        return len(self.achieved)

    def remember(self, visited: np.ndarray, rng: np.random.Generator) -> None:
        visited = np.asarray(visited, dtype=np.float64).reshape(-1, self.achieved.shape[1])
        if len(visited) > self.cfg.mega_per_iteration:
            visited = visited[np.sort(rng.choice(len(visited), self.cfg.mega_per_iteration, replace=False))]
        self.achieved = np.concatenate([self.achieved, visited])[-self.cfg.mega_buffer:]

    def draw(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` achieved goals, uniformly with replacement."""
        return self.achieved[rng.integers(len(self.achieved), size=n)]

    def state_dict(self) -> dict:
        return {"achieved": self.achieved}

    def load_state_dict(self, state: dict) -> None:
        self.achieved = np.asarray(state["achieved"])


class MegaGoals(GoalGenerator):
    def __init__(self, low: np.ndarray, high: np.ndarray, n_goals: int, cfg: TeacherConfig) -> None:
        self.low, self.high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        self.n_goals, self.cfg = n_goals, cfg
        self.pool = AchievedGoals(cfg, len(self.low))

    @property
    def achieved(self) -> np.ndarray:
        return self.pool.achieved

    def initialize(self, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        self.pool.remember(visited, rng)
        return {}

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        cfg, d = self.cfg, len(self.low)
        if len(self.achieved) < 2:
            return rng.uniform(self.low, self.high, size=(self.n_goals, d))
        fit = self.achieved
        if len(fit) > cfg.mega_fit_samples:
            fit = fit[np.sort(rng.choice(len(fit), cfg.mega_fit_samples, replace=False))]
        candidates = self.achieved[rng.integers(len(self.achieved), size=(self.n_goals, cfg.mega_candidates))]
        return least_dense(candidates, fit, cfg.mega_bandwidth)

    def update(self, outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        self.pool.remember(visited, rng)
        return {"goals/achieved_buffer": float(len(self.achieved))}

    def state_dict(self) -> dict:
        return self.pool.state_dict()

    def load_state_dict(self, state: dict) -> None:
        self.pool.load_state_dict(state)
