"""goalgan_core: Goal GAN (Florensa et al., ICML 2018) and its baselines, batched and reproducible."""

__version__ = "0.1.0"

from goalgan_core import numerics as _numerics

_numerics.apply()  # before numpy and torch load: every process that computes uses the same kernels

from goalgan_core import envs  # noqa: F401  (registers the gymnasium ids)
from goalgan_core.config import ExperimentConfig
from goalgan_core.profiles import build_config
from goalgan_core.tasks import register_task


def register_method(name, factory, legend=None, colour=None):
    """Register a goal generator of your own, ``factory(cfg, task) -> GoalGenerator``; see
    ``goalgan_core.goals.register_method``."""
    from goalgan_core.goals import register_method as _register

    return _register(name, factory, legend, colour)


def run_experiment(cfg, out_dir=None, task=None, callbacks=(), **kwargs):
    """Run (or resume) one experiment, on ``task`` (a GoalTask object) or the task ``cfg.env``
    names; see ``goalgan_core.experiment.run_experiment``."""
    from goalgan_core.experiment import run_experiment as _run

    return _run(cfg, out_dir, task=task, callbacks=callbacks, **kwargs)


def load_runs(results_dir, scale=None, profile=None, finished_only=False):
    """Every run of a results tree as one metrics table; see ``goalgan_core.study.results_tree.load_runs``."""
    from goalgan_core.study.results_tree import load_runs as _load

    return _load(results_dir, scale, profile, finished_only)


def load_policy(run_dir, iteration=None):
    """The trained policy of a run directory, with a numpy ``act(observation, goal)``."""
    from goalgan_core.learner.checkpoint import load_policy as _load

    return _load(run_dir, iteration)


__all__ = ["ExperimentConfig", "build_config", "register_task", "register_method", "run_experiment", "load_runs", "load_policy",
           "__version__"]
