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
    """The policy of a run (the latest checkpoint, or the one of ``iteration``), with its task:
    ``act(observation, goal)`` takes the gymnasium env's observation and goal. A run kept without
    checkpoints (the stored runs of ``results/``) gives the policy of its last stored iteration,
    from ``state.pt``."""
    import torch

    from goalgan_core.tasks import make_task

    store = RunStore(run_dir)
    cfg = store.read_config()
    task = make_task(cfg.env, cfg.eval)
    checkpoints = store.policy_checkpoints()
    if iteration is not None:
        checkpoints = [p for p in checkpoints if p.stem == f"policy_iter_{iteration:04d}"]
    if checkpoints:
        try:
            saved = torch.load(checkpoints[-1], weights_only=False)
        except Exception as err:
            raise ResultsError(f"{checkpoints[-1]} is corrupt ({err.__class__.__name__})") from None
        spec, weights = saved["spec"], saved["weights"]
    else:
        state = store.load_state() if store.state_path.exists() else None
        if state is None or (iteration is not None and state["iteration"] != iteration):
            wanted = "" if iteration is None else f" for iteration {iteration}"
            held = "" if state is None else f" (state.pt holds iteration {state['iteration']})"
            raise ResultsError(f"{store.dir} has no policy checkpoint{wanted}{held}")
        p = cfg.policy
        spec = {"input_dim": task.policy_input_dim, "action_dim": task.action_dim,
                "hidden_sizes": tuple(p.hidden_sizes), "init_std": p.init_std, "learn_std": p.learn_std}
        weights = state["policy"]
    policy = GaussianMLPPolicy(**spec)
    policy.load_state_dict(weights)
    return NumpyPolicy(policy, task)
