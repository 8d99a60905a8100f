"""ALP-GMM and Covar-GMM (Portelas, Colas, Hofmann & Oudeyer, CoRL 2019) as goal generators.

Both fit Gaussian mixtures (scikit-learn) to what the policy did with recent goals and draw new
goals from the mixture's components in proportion to each component's learning progress, 20% of
them uniformly over the goal box (the informed variant ``alp-gmm-informed``: from the goals the
policy achieved, so that its random share starts where the agent has been, as MEGA's and Goal
GAN's goals do):

* ALP-GMM fits [goal, ALP], where a goal's absolute learning progress is |R̄^g - R̄ of its nearest
  earlier goal|; a component's progress is its mean ALP.
* Covar-GMM fits [goal, time, R̄]; a component's progress is its positive covariance between time
  and return.

The reference (flowersteam/teachDeepRL, ``alp_gmm.py`` and ``covar_gmm.py``) sees one episode at a
time and refits every 250 episodes. The outer loop here trains on a list of goals at once, so a
goal's return is its success rate R̄^g, the loop's label signal (``goals.label_source``: over its
training episodes, 'trpo', the mazes' code profile; over new rollouts of the updated policy,
'rollouts', ``goals.label_rollouts`` of them, the N-dim code profile), a fit happens once per outer
iteration on the last ``alp_window`` / ``covar_window`` goals, and a goal's nearest earlier goal is
one of an earlier outer iteration (within one iteration every goal was trained with the same
policy, so their differences are noise, not progress). docs/methods.md lists the values taken.
"""

from __future__ import annotations

import warnings
from typing import Optional, Sequence

import numpy as np

from goalgan_core.config import TeacherConfig
from goalgan_core.goals.base import GoalGenerator, GoalOutcomes
from goalgan_core.goals.mega import AchievedGoals


def proportional_choice(weights: np.ndarray, size: int, rng: np.random.Generator) -> np.ndarray:
    """Indices drawn in proportion to the non-negative ``weights``; uniformly when they sum to 0
    (the reference's ``proportional_choice`` with eps = 0)."""
    w = np.maximum(np.asarray(weights, dtype=np.float64), 0.0)
    total = w.sum()
    if not total > 0:
        return rng.integers(len(w), size=size)
    return rng.choice(len(w), size=size, p=w / total)


def fit_mixture(data: np.ndarray, sizes: Sequence[int], seed: int) -> dict[str, np.ndarray]:
    """The full-covariance Gaussian mixture of lowest AIC among ``sizes`` components (sizes above
    the number of points are skipped), as arrays ``weights``, ``means``, ``covariances``.

    Fitted at one thread: scikit-learn's k-means initialisation sums per OpenMP thread, so a
    thread count would otherwise change the numbers."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture
    from threadpoolctl import threadpool_limits

    best, best_aic = None, np.inf
    with threadpool_limits(1), warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        for k in sizes:
            if k > len(data):
                continue
            gmm = GaussianMixture(n_components=k, covariance_type="full", random_state=seed).fit(data)
            aic = gmm.aic(data)
            if aic < best_aic:
                best, best_aic = gmm, aic
    if best is None:
        raise ValueError(f"no mixture size in {tuple(sizes)} fits {len(data)} points")
    return {"weights": best.weights_.copy(), "means": best.means_.copy(), "covariances": best.covariances_.copy()}


def sample_mixture_goals(mixture: dict[str, np.ndarray], components: np.ndarray, goal_dim: int,
                         rng: np.random.Generator) -> np.ndarray:
    """One goal per entry of ``components``: drawn from that component's Gaussian over the goal
    dimensions (the first ``goal_dim``; the marginal of the reference's draw of the whole vector)."""
    goals = np.empty((len(components), goal_dim))
    for c in np.unique(components):
        rows = components == c
        mean = mixture["means"][c, :goal_dim]
        cov = mixture["covariances"][c, :goal_dim, :goal_dim]
        goals[rows] = rng.multivariate_normal(mean, cov, size=int(rows.sum()), method="cholesky")
    return goals


def absolute_learning_progress(goals: np.ndarray, returns: np.ndarray, past_goals: np.ndarray,
                               past_returns: np.ndarray) -> np.ndarray:
    """|R̄^g - R̄ of the nearest past goal| per goal (Euclidean, scikit-learn's exact search); 0
    while at most 5 past goals are known (the reference's threshold)."""
    if len(past_goals) <= 5 or len(goals) == 0:
        return np.zeros(len(goals))
    from sklearn.neighbors import NearestNeighbors

    nearest = NearestNeighbors(n_neighbors=1).fit(past_goals).kneighbors(goals, return_distance=False)[:, 0]
    return np.abs(np.asarray(returns, dtype=np.float64) - past_returns[nearest])


def _known(outcomes: GoalOutcomes) -> tuple[np.ndarray, np.ndarray]:
    """The goals that were attempted, with their success rates R̄^g."""
    tried = np.asarray(outcomes.attempts) > 0
    return np.asarray(outcomes.goals, dtype=np.float64)[tried], np.asarray(outcomes.mean_return, dtype=np.float64)[tried]


class _MixtureTeacher(GoalGenerator):
    """What ALP-GMM and Covar-GMM share: uniform goals until ``window`` outer iterations are known,
    then ``random_ratio`` uniform goals and the rest from components drawn by ``progress``.
    ``rows`` holds one row per attempted goal of the last ``window`` iterations: its outer
    iteration, then the teacher's features."""

    def __init__(self, low: np.ndarray, high: np.ndarray, n_goals: int, cfg: TeacherConfig, window: int,
                 sizes: Sequence[int]) -> None:
        self.low, self.high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        self.n_goals, self.cfg, self.window, self.sizes = n_goals, cfg, window, tuple(sizes)
        self.mixture: Optional[dict[str, np.ndarray]] = None
        self.rows = np.zeros((0, 1 + self.n_features()))
        self.iteration = 0
        self.pool = AchievedGoals(cfg, len(self.low)) if cfg.random_source == "achieved" else None

    def random_goals(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """The random share: uniform over the goal box, or (the informed variants,
        ``teacher.random_source = "achieved"``) goals the policy achieved, the pool MEGA draws from."""
        if self.pool is not None and len(self.pool):
            return self.pool.draw(n, rng)
        return rng.uniform(self.low, self.high, size=(n, len(self.low)))

    def initialize(self, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        if self.pool is not None:
            self.pool.remember(visited, rng)
        return {}

    def n_features(self) -> int:
        raise NotImplementedError

    def features(self, rows: np.ndarray) -> np.ndarray:
        """What the mixture is fitted on, from ``rows``."""
        return rows[:, 1:]

    def progress(self) -> np.ndarray:
        """Each component's learning progress (non-negative)."""
        raise NotImplementedError

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        d = len(self.low)
        if self.mixture is None:
            return self.random_goals(self.n_goals, rng)
        uniform = rng.random(self.n_goals) < self.cfg.random_ratio
        goals = np.empty((self.n_goals, d))
        goals[uniform] = self.random_goals(int(uniform.sum()), rng)
        components = proportional_choice(self.progress(), int((~uniform).sum()), rng)
        goals[~uniform] = np.clip(sample_mixture_goals(self.mixture, components, d, rng), self.low, self.high)
        return goals

    def _add_and_fit(self, features: np.ndarray, rng: np.random.Generator,
                     visited: Optional[np.ndarray] = None) -> dict[str, float]:
        """Append this iteration's rows, forget those older than the window, and refit once a
        whole window is known (before that the goals stay random: the reference's bootstrap)."""
        if self.pool is not None and visited is not None:
            self.pool.remember(visited, rng)
        stored = np.column_stack([np.full(len(features), float(self.iteration)), features])
        self.rows = np.concatenate([self.rows, stored])
        self.rows = self.rows[self.rows[:, 0] > self.iteration - self.window]
        self.iteration += 1
        if self.iteration < self.window or len(self.rows) < 2:
            return {"goals/n_components": 0.0}
        self.mixture = fit_mixture(self.features(self.rows), self.sizes, int(rng.integers(2**31 - 1)))
        return {"goals/n_components": float(len(self.mixture["weights"])),
                "goals/max_progress": float(self.progress().max())}

    def state_dict(self) -> dict:
        pool = None if self.pool is None else self.pool.state_dict()
        return {"mixture": self.mixture, "rows": self.rows, "iteration": self.iteration, "pool": pool}

    def load_state_dict(self, state: dict) -> None:
        self.mixture = state["mixture"]
        self.rows = np.asarray(state["rows"])
        self.iteration = int(state["iteration"])
        if self.pool is not None and state.get("pool") is not None:
            self.pool.load_state_dict(state["pool"])


class AlpGmmGoals(_MixtureTeacher):
    """ALP-GMM: a mixture on [goal, ALP]; components drawn in proportion to their mean ALP."""

    def __init__(self, low: np.ndarray, high: np.ndarray, n_goals: int, cfg: TeacherConfig) -> None:
        super().__init__(low, high, n_goals, cfg, cfg.alp_window, cfg.alp_components)
        self.past_goals = np.zeros((0, len(self.low)))
        self.past_returns = np.zeros(0)

    def n_features(self) -> int:
        return len(self.low) + 1

    def progress(self) -> np.ndarray:
        return self.mixture["means"][:, -1]

    def update(self, outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        goals, returns = _known(outcomes)
        alp = absolute_learning_progress(goals, returns, self.past_goals, self.past_returns)
        self.past_goals = np.concatenate([self.past_goals, goals])
        self.past_returns = np.concatenate([self.past_returns, returns])
        logs = self._add_and_fit(np.column_stack([goals, alp]), rng, visited)
        logs["goals/mean_alp"] = float(alp.mean()) if len(alp) else float("nan")
        return logs

    def state_dict(self) -> dict:
        return {**super().state_dict(), "past_goals": self.past_goals, "past_returns": self.past_returns}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.past_goals = np.asarray(state["past_goals"])
        self.past_returns = np.asarray(state["past_returns"])


class CovarGmmGoals(_MixtureTeacher):
    """Covar-GMM: a mixture on [goal, time, R̄]; components drawn in proportion to their positive
    time-return covariance. A goal's time is its outer iteration, scaled to [0, 1) within the
    window (the reference's position among the fit's episodes, over 0..1)."""

    def __init__(self, low: np.ndarray, high: np.ndarray, n_goals: int, cfg: TeacherConfig) -> None:
        super().__init__(low, high, n_goals, cfg, cfg.covar_window, cfg.covar_components)

    def n_features(self) -> int:
        return len(self.low) + 1  # goal, return; the time comes from the row's iteration

    def features(self, rows: np.ndarray) -> np.ndarray:
        d = len(self.low)
        goals, iteration, returns = rows[:, 1:1 + d], rows[:, 0], rows[:, -1]
        time = (iteration - (self.iteration - self.window)) / self.window
        return np.column_stack([goals, time, returns])

    def progress(self) -> np.ndarray:
        return np.maximum(self.mixture["covariances"][:, -2, -1], 0.0)

    def update(self, outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        goals, returns = _known(outcomes)
        return self._add_and_fit(np.column_stack([goals, returns]), rng, visited)
