"""Linear feature value baseline of rllab (supplement B.5, rllab), fitted by ridge regression.

Features per step: observation clipped to +-10, its square, t/100 and its square and cube, and a
constant. As in rllab, advantages of a batch use the baseline fitted on the *previous* batch, then
the baseline is refitted on this batch's discounted returns.
"""

from __future__ import annotations

import numpy as np


def linear_features(obs: np.ndarray, t: np.ndarray) -> np.ndarray:
    """[clip(o, -10, 10), its square, t/100, (t/100)^2, (t/100)^3, 1] per row, written in place
    into one array (100 000-row Ant batches: a tenth of the time of concatenating copies)."""
    n, d = obs.shape
    out = np.empty((n, 2 * d + 4))
    o = np.minimum(np.maximum(obs, -10.0, out=out[:, :d]), 10.0, out=out[:, :d])  # np.clip's values, faster
    np.multiply(o, o, out=out[:, d:2 * d])
    al = np.asarray(t, dtype=np.float64) / 100.0
    out[:, 2 * d], out[:, 2 * d + 1], out[:, 2 * d + 2], out[:, 2 * d + 3] = al, al**2, al**3, 1.0
    return out


class LinearFeatureBaseline:
    def __init__(self, reg_coeff: float = 1e-5) -> None:
        self.reg_coeff = reg_coeff
        self.coeffs: np.ndarray | None = None

    def predict(self, obs: np.ndarray, t: np.ndarray) -> np.ndarray:
        return self.predict_features(linear_features(obs, t))

    def fit(self, obs: np.ndarray, t: np.ndarray, returns: np.ndarray) -> None:
        self.fit_features(linear_features(obs, t), returns)

    def predict_features(self, feats: np.ndarray) -> np.ndarray:
        if self.coeffs is None:
            return np.zeros(len(feats))
        return feats @ self.coeffs

    def fit_features(self, feats: np.ndarray, returns: np.ndarray) -> None:
        reg = self.reg_coeff
        gram, rhs = feats.T @ feats, feats.T @ returns
        for _ in range(5):  # rllab: raise the ridge until the solution is finite
            coeffs = np.linalg.lstsq(gram + reg * np.eye(len(gram)), rhs, rcond=-1)[0]
            if np.all(np.isfinite(coeffs)):
                break
            reg *= 10
        self.coeffs = coeffs

    def state_dict(self) -> dict:
        return {"coeffs": None if self.coeffs is None else self.coeffs.copy()}

    def load_state_dict(self, state: dict) -> None:
        self.coeffs = None if state["coeffs"] is None else np.asarray(state["coeffs"])
