"""goalgan_core: Goal GAN (Florensa et al., ICML 2018) and its baselines, batched and reproducible."""

__version__ = "0.1.0"

from goalgan_core import envs  # noqa: F401  (registers the gymnasium ids)
from goalgan_core.config import ExperimentConfig, build_config


def load_policy(run_dir):
    """The trained policy of a run directory, with a numpy ``act(observation, goal)``."""
    from goalgan_core.results import load_policy as _load

    return _load(run_dir)


__all__ = ["ExperimentConfig", "build_config", "load_policy", "__version__"]
