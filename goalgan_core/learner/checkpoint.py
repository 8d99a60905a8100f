"""Policy checkpoints of a run directory, loaded as a policy a user can step an env with.

Next to the learner because it builds torch modules; the run store (``results``) stays readable
without torch.
"""

from __future__ import annotations

from pathlib import Path

from goalgan_core.errors import ResultsError
from goalgan_core.learner.policy import GaussianMLPPolicy, NumpyPolicy
from goalgan_core.results import RunStore


def load_policy(run_dir: str | Path, iteration: int | None = None) -> NumpyPolicy:
    """The policy of a run (its last stored iteration's, or the checkpoint of ``iteration``), with
    its task: ``act(observation, goal)`` takes the gymnasium env's observation and goal."""
    import torch

    from goalgan_core.tasks import make_task

    store = RunStore(run_dir)
    cfg = store.read_config()
    latest = [store.policy_path] if store.policy_path.exists() else store.policy_checkpoints()[-1:]
    if iteration is None:
        candidates = latest
    else:
        candidates = [p for p in store.policy_checkpoints() if p.stem == f"policy_iter_{iteration:04d}"] + latest
    for path in candidates:
        try:
            saved = torch.load(path, weights_only=False)
        except Exception as err:
            raise ResultsError(f"{path} is corrupt ({err.__class__.__name__})") from None
        if iteration is None or saved["iteration"] == iteration:
            policy = GaussianMLPPolicy(**saved["spec"])
            policy.load_state_dict(saved["weights"])
            return NumpyPolicy(policy, make_task(cfg.env, cfg.eval), cfg)
    raise ResultsError(f"{store.dir} has no policy checkpoint{'' if iteration is None else f' for iteration {iteration}'}")
