"""GOID labels: y_g = 1{R_min <= R̄^g(pi) <= R_max} over goals attempted often enough (paper §4.1)."""

from __future__ import annotations

import numpy as np

from goalgan_core.goals.base import GoalOutcomes


def goid_labels(goals: np.ndarray, attempts: np.ndarray, successes: np.ndarray,
                r_min: float, r_max: float, min_attempts: int) -> GoalOutcomes:
    """Estimate R̄^g as the success rate over the attempts and label the goals.

    Goals with fewer than ``min_attempts`` attempts are not labelled (``labelled`` False,
    ``goid`` False) and are left out of GAN training.
    """
    attempts = np.asarray(attempts)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_return = np.where(attempts > 0, np.asarray(successes, dtype=np.float64) / np.maximum(attempts, 1), np.nan)
    return label_returns(goals, attempts, mean_return, r_min, r_max, min_attempts)


def label_returns(goals: np.ndarray, attempts: np.ndarray, mean_return: np.ndarray,
                  r_min: float, r_max: float, min_attempts: int) -> GoalOutcomes:
    """The labels of goals whose R̄^g is known (e.g. read back from a run's goal snapshots):
    labelled when attempted at least ``min_attempts`` times, GOID when R_min <= R̄^g <= R_max."""
    attempts, mean_return = np.asarray(attempts), np.asarray(mean_return, dtype=np.float64)
    labelled = attempts >= min_attempts
    with np.errstate(invalid="ignore"):
        goid = labelled & (mean_return >= r_min) & (mean_return <= r_max)
    return GoalOutcomes(np.asarray(goals), attempts, mean_return, labelled, goid)


def label_fractions(outcomes: GoalOutcomes, r_min: float, r_max: float) -> dict[str, float]:
    """Fractions of low (R̄ < R_min), GOID and high (R̄ > R_max) goals among the labelled ones."""
    lab = outcomes.labelled
    n = int(lab.sum())
    if n == 0:
        return {"n_labelled": 0, "frac_low": float("nan"), "frac_goid": float("nan"), "frac_high": float("nan")}
    r = outcomes.mean_return[lab]
    return {"n_labelled": n,
            "frac_low": float(np.mean(r < r_min)),
            "frac_goid": float(np.mean(outcomes.goid[lab])),
            "frac_high": float(np.mean(r > r_max))}
