"""goalgan_core: Goal GAN (Florensa et al., ICML 2018) and its baselines, batched and reproducible."""

import os

# The hot path is many tiny matrix products (batched policy forwards); multi-threaded BLAS only
# adds synchronisation there, and fights with parallel runs for the cores. Pin it to one thread
# unless the user chose otherwise; this must happen before numpy is first imported.
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__version__ = "0.1.0"

from goalgan_core import envs  # noqa: F401  (registers the gymnasium ids)
from goalgan_core.config import ExperimentConfig
from goalgan_core.profiles import build_config


def load_policy(run_dir):
    """The trained policy of a run directory, with a numpy ``act(observation, goal)``."""
    from goalgan_core.learner.checkpoint import load_policy as _load

    return _load(run_dir)


__all__ = ["ExperimentConfig", "build_config", "load_policy", "__version__"]
