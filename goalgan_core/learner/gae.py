"""Generalised advantage estimation over a (time, slot) layout of complete episodes.

A slot holds consecutive episodes; ``dones[t, k]`` marks the last step of an episode. Nothing is
bootstrapped past an episode's end (episodes end on success, failure or the horizon, as rllab
treats its paths).
"""

from __future__ import annotations

import numpy as np


def gae_advantages(rewards: np.ndarray, values: np.ndarray, dones: np.ndarray,
                   gamma: float, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (advantages, discounted returns), both shaped like ``rewards`` (T, K).

    delta_t = r_t + gamma * V_{t+1} * (1 - done_t) - V_t
    A_t     = delta_t + gamma * lam * (1 - done_t) * A_{t+1}
    R_t     = r_t + gamma * (1 - done_t) * R_{t+1}
    """
    T = rewards.shape[0]
    adv = np.zeros_like(rewards, dtype=np.float64)
    ret = np.zeros_like(rewards, dtype=np.float64)
    next_adv = np.zeros(rewards.shape[1:])
    next_ret = np.zeros(rewards.shape[1:])
    next_value = np.zeros(rewards.shape[1:])
    for t in reversed(range(T)):
        live = 1.0 - dones[t]
        delta = rewards[t] + gamma * next_value * live - values[t]
        next_adv = delta + gamma * lam * live * next_adv
        next_ret = rewards[t] + gamma * live * next_ret
        adv[t], ret[t] = next_adv, next_ret
        next_value = values[t]
    return adv, ret
