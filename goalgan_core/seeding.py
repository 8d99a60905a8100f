"""One place that seeds every source of randomness.

Environments and goal samplers draw only from the ``np.random.Generator`` handed to them; torch
draws (network initialisation) are seeded here. CPU torch is deterministic for the ops we use,
and we pin it to one thread both for speed on small networks and for bitwise reproducibility.
"""

from __future__ import annotations

import random

import numpy as np
import torch


def seed_everything(seed: int) -> np.random.Generator:
    """Seed python, numpy and torch; return the run's numpy generator."""
    random.seed(seed)
    np.random.seed(seed % (2**32))
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    return np.random.default_rng(seed)


def derived_rng(seed: int, *stream: int) -> np.random.Generator:
    """An independent generator for a named sub-stream (e.g. evaluation at iteration i).

    Evaluation draws from its own stream so that measuring coverage never changes training.
    """
    return np.random.default_rng([seed, *stream])
