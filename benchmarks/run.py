"""Benchmarks: our hot paths against well-kept libraries, measured in the same run.

(a) rollout collection, policy in the loop, env-steps/s:
    ours   - the batched numpy point-mass U-maze collector (goalgan_core.rollouts.collect), 4000
             episodes side by side (and 128, the training setting)
    gymrob - gymnasium-robotics PointMaze_UMaze-v3 stepped one env at a time through gymnasium
    adapter - the same env through our collector via the goal-env adapter (64 copies side by
             side): what a user's own gymnasium env costs per step next to our U-maze
    plus the policy forward alone, numpy float32 vs torch, at 128 and 2000 rows: why
    ``numpy_actor`` uses numpy for small batches and torch for large ones
(b) TRPO training on the point-mass U-maze for the same env steps and network sizes:
    ours   - goalgan_core's learner (batched collector, closed-form Fisher product)
    sb3    - sb3-contrib TRPO on our single gymnasium env (observation + goal flattened)

Run: ``make bench`` (installs the bench extra) or ``python benchmarks/run.py [--quick]``.
Prints one line per measurement and the ratios; writes benchmarks/results.json (not with
--quick, a check that it runs, which leaves out the sb3-contrib baseline where it is not installed).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import goalgan_core  # noqa: F401  (registers the gymnasium ids)
import gymnasium
import numpy as np
import torch

from goalgan_core.numerics import cpu_kind
from goalgan_core.threads import pin_blas
from goalgan_core.config import EnvConfig
from goalgan_core.profiles import build_config
from goalgan_core.tasks import make_task
from goalgan_core.experiment import Experiment
from goalgan_core.learner.policy import GaussianMLPPolicy
from goalgan_core.rollouts import GoalSchedule, collect

HIDDEN = (64, 64)


def collection_ours(n_episodes: int, n_slots: int) -> float:
    task = make_task(EnvConfig(name="point-maze"))
    policy = GaussianMLPPolicy(task.obs_dim + task.goal_dim, task.action_dim, HIDDEN)
    rng = np.random.default_rng(0)
    goals = task.sample_feasible(n_episodes, rng)
    start = time.perf_counter()
    batch = collect(task, policy.numpy_actor(), goals, GoalSchedule(len(goals), rng), rng, budget=n_episodes,
                    unit="episodes", n_slots=n_slots)
    return batch.n_steps / (time.perf_counter() - start)


def policy_forward_us(rows: int, backend: str, calls: int = 200) -> float:
    """Microseconds per mean-action evaluation of the 64-64 policy on ``rows`` inputs."""
    policy = GaussianMLPPolicy(6, 2, HIDDEN)
    x = np.random.default_rng(0).normal(size=(rows, 6)).astype(np.float32)
    if backend == "torch":
        def forward():
            with torch.no_grad():
                return policy.mean_net(torch.from_numpy(x)).numpy()
    else:
        weights = [(m.weight.detach().numpy().T.copy(), m.bias.detach().numpy().copy())
                   for m in policy.mean_net if isinstance(m, torch.nn.Linear)]

        def forward():
            h = x
            for w, b in weights[:-1]:
                h = np.tanh(h @ w + b)
            return h @ weights[-1][0] + weights[-1][1]
    forward()
    start = time.perf_counter()
    for _ in range(calls):
        forward()
    return (time.perf_counter() - start) / calls * 1e6


def collection_gymnasium_robotics(n_steps: int) -> float:
    import gymnasium_robotics

    gymnasium.register_envs(gymnasium_robotics)
    env = gymnasium.make("PointMaze_UMaze-v3")
    policy = GaussianMLPPolicy(6, 2, HIDDEN)
    act = policy.numpy_actor()
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(n_steps):
        x = np.concatenate([obs["observation"][:2], obs["observation"][2:], obs["desired_goal"]])[None]
        obs, _, terminated, truncated, _ = env.step(np.clip(act(x, rng)[0], -1, 1))
        if terminated or truncated:
            obs, _ = env.reset()
    return n_steps / (time.perf_counter() - start)


def collection_gym_adapter(n_steps: int) -> float:
    """The same PointMaze through our training collector, via the gymnasium goal-env adapter
    (``envs.gym_adapter``, 64 env copies side by side, the worked example's task)."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from examples.pointmaze_umaze import make_task as make_pointmaze

    task = make_pointmaze(EnvConfig(horizon=300, eval_horizon=300), None)
    policy = GaussianMLPPolicy(task.policy_input_dim, task.action_dim, HIDDEN)
    rng = np.random.default_rng(0)
    goals = task.sample_feasible(300, rng)
    collect(task, policy.numpy_actor(), goals, GoalSchedule(300, rng), rng, budget=64 * 300, unit="steps",
            n_slots=64)  # warm-up: makes the 64 env copies
    start = time.perf_counter()
    batch = collect(task, policy.numpy_actor(), goals, GoalSchedule(300, rng), rng, budget=n_steps, unit="steps",
                    n_slots=64)
    return batch.n_steps / (time.perf_counter() - start)


def trpo_ours(iterations: int, steps: int) -> float:
    cfg = build_config("point-maze", "uniform", seed=0, scale="paper", profile="code",
                       overrides={"trpo.batch_size": str(steps), "policy.hidden_sizes": "64,64",
                                  "policy.learn_std": "true"})
    exp = Experiment(cfg)
    start = time.perf_counter()
    for _ in range(iterations):
        goals = exp.task.sample_feasible(300, exp.rng)
        batch = collect(exp.task, exp.policy.numpy_actor(), goals, GoalSchedule(300, exp.rng), exp.rng,
                        budget=steps, unit="steps", n_slots=cfg.trpo.n_envs)
        exp.policy_update(batch)
    return time.perf_counter() - start


class _FlatGoalObs(gymnasium.ObservationWrapper):
    """Observation + desired goal as one Box, the policy input our learner uses."""

    def __init__(self, env):
        super().__init__(env)
        task = env.unwrapped.task
        n = task.obs_dim + task.goal_dim
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)

    def observation(self, obs):
        return np.concatenate([obs["observation"], obs["desired_goal"]]).astype(np.float32)


def sb3_installed() -> bool:
    import importlib.util

    return importlib.util.find_spec("sb3_contrib") is not None


def trpo_sb3(iterations: int, steps: int) -> float:
    from sb3_contrib import TRPO

    env = _FlatGoalObs(gymnasium.make("goalgan/PointMaze-v0"))
    model = TRPO("MlpPolicy", env, n_steps=steps, batch_size=steps, gamma=0.99, gae_lambda=1.0, target_kl=0.01,
                 cg_max_steps=10, n_critic_updates=1, seed=0, device="cpu",
                 policy_kwargs={"net_arch": list(HIDDEN), "activation_fn": torch.nn.Tanh})
    start = time.perf_counter()
    model.learn(total_timesteps=iterations * steps)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes (about a minute)")
    args = parser.parse_args()
    pin_blas()  # as inside every run (goalgan_core.threads.one_blas_thread)
    torch.set_num_threads(1)
    episodes, gym_steps = (4000, 5000) if args.quick else (8000, 20000)
    trpo_iters, trpo_steps = (2, 10000) if args.quick else (5, 20000)
    results: dict[str, float] = {}
    slots = 4000
    results["collect_ours_steps_per_s"] = collection_ours(episodes, n_slots=slots)
    results["collect_ours_128_slots_steps_per_s"] = collection_ours(episodes // 4, n_slots=128)
    results["collect_gymnasium_robotics_steps_per_s"] = collection_gymnasium_robotics(gym_steps)
    results["collect_gym_adapter_pointmaze_steps_per_s"] = collection_gym_adapter(gym_steps)
    for rows in (128, 2000):
        for backend in ("numpy", "torch"):
            results[f"policy_forward_{backend}_{rows}_rows_us"] = policy_forward_us(rows, backend)
    results["trpo_ours_s"] = trpo_ours(trpo_iters, trpo_steps)
    if sb3_installed():
        results["trpo_sb3_contrib_s"] = trpo_sb3(trpo_iters, trpo_steps)
    elif args.quick:
        print("sb3-contrib is not installed: the TRPO baseline is left out of this check (make bench installs it)")
    else:
        raise SystemExit("benchmarks/run.py: sb3-contrib is not installed; install the bench extra (make bench)")
    ratios = {
        "collect_ours_vs_gymnasium_robotics": results["collect_ours_steps_per_s"] / results["collect_gymnasium_robotics_steps_per_s"],
        "collect_ours_128_slots_vs_gymnasium_robotics": results["collect_ours_128_slots_steps_per_s"] / results["collect_gymnasium_robotics_steps_per_s"],
        "collect_ours_128_slots_vs_gym_adapter_pointmaze": results["collect_ours_128_slots_steps_per_s"] / results["collect_gym_adapter_pointmaze_steps_per_s"],
        "gym_adapter_pointmaze_vs_gymnasium_robotics": results["collect_gym_adapter_pointmaze_steps_per_s"] / results["collect_gymnasium_robotics_steps_per_s"],
        "forward_128_rows_torch_over_numpy": results["policy_forward_torch_128_rows_us"] / results["policy_forward_numpy_128_rows_us"],
        "forward_2000_rows_numpy_over_torch": results["policy_forward_numpy_2000_rows_us"] / results["policy_forward_torch_2000_rows_us"],
    }
    if "trpo_sb3_contrib_s" in results:
        ratios["trpo_sb3_contrib_time_over_ours"] = results["trpo_sb3_contrib_s"] / results["trpo_ours_s"]
    for key, value in results.items():
        print(f"{key:45s} {value:14.1f}")
    for key, value in ratios.items():
        print(f"ratio {key:39s} {value:14.1f}x")
    out = {"results": results, "ratios": ratios, "sizes": {"episodes": episodes, "slots": slots, "gym_steps": gym_steps,
           "trpo_iterations": trpo_iters, "trpo_steps": trpo_steps, "hidden": HIDDEN},
           "cpu": cpu_kind(), "machine": platform.platform(), "python": platform.python_version(),
           "torch": torch.__version__}
    if not args.quick:
        Path(__file__).with_name("results.json").write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
