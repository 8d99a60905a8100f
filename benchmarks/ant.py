"""Ant benchmark: our batched Ant against gymnasium's Ant-v5 and against raw MuJoCo, one run.

Env-steps per second, every number measured in this process:

* ``ours``        Free Ant through ``goalgan_core.rollouts.collect``: 128 episodes side by side,
                  the 64-64 policy in the loop, steps via ``mujoco.rollout`` on a thread pool
                  (the training path); also with 1 physics thread, and with the rllab contact
                  forces observed (``env.contact_forces``: a forward pass per episode and step)
* ``ours_loop``   the alternative we did not choose: the same batch stepped by a Python loop of
                  ``mj_setState`` / ``mj_step`` / ``mj_getState`` over one MjData (policy in the loop)
* ``gym_ant_v5``  gymnasium's ``Ant-v5`` through ``gymnasium.make``, one env at a time, the same
                  size policy in the loop (and with random actions: no policy)
* ``raw_mj_step`` the physics floor on one core: ``mj_step`` on one MjData in as tight a Python
                  loop as it gets (no observation, no policy), 500-step episodes from the reset
                  pose with the untrained policy's control distribution
* ``raw_rollout`` the physics floor on every core: ``mujoco.rollout`` of 128 open-loop ants x
                  500 steps in one call, same controls
``ours`` is the mean of a measurement at the start and one at the end (both are listed).

An env step is one RK4 step of 0.02 s for our ant (supplement B.1; the rllab ant model); Ant-v5 does 5 Euler steps of
0.01 s per env step, so the table also gives simulated seconds per wall second.
Run: ``python benchmarks/ant.py [--quick]``; writes benchmarks/ant_results.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import goalgan_core  # noqa: F401  (registers the gymnasium ids)
import gymnasium
import mujoco
import mujoco.rollout
import numpy as np
import torch

from goalgan_core.numerics import cpu_kind
from goalgan_core.config import EnvConfig
from goalgan_core.tasks import make_task
from goalgan_core.envs.ant import CTRL_LIMIT
from goalgan_core.threads import THREADS_VAR, pin_blas, run_threads
from goalgan_core.learner.policy import GaussianMLPPolicy
from goalgan_core.rollouts import GoalSchedule, collect

HIDDEN = (64, 64)
SLOTS = 128
STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


def free_ant(threads: int | None = None, contact_forces: bool = False):
    if threads is not None:
        os.environ[THREADS_VAR] = str(threads)
    try:
        return make_task(EnvConfig(name="free-ant", horizon=500, eval_horizon=400, contact_forces=contact_forces))
    finally:
        os.environ.pop(THREADS_VAR, None)


def ours(steps: int, threads: int | None = None, contact_forces: bool = False) -> float:
    task = free_ant(threads, contact_forces)
    policy = GaussianMLPPolicy(task.policy_input_dim, task.action_dim, HIDDEN)
    rng = np.random.default_rng(0)
    goals = task.sample_goal_box(300, rng)
    collect(task, policy.numpy_actor(), goals, GoalSchedule(300, rng), rng, budget=SLOTS * 20, unit="steps",
            n_slots=SLOTS)  # warm-up: thread pool, caches
    start = time.perf_counter()
    batch = collect(task, policy.numpy_actor(), goals, GoalSchedule(300, rng), rng, budget=steps, unit="steps",
                    n_slots=SLOTS)
    return batch.n_steps / (time.perf_counter() - start)


class _LoopAnt:
    """The per-episode alternative: the same task, each row stepped by a Python loop over one MjData."""

    def __init__(self, task):
        self.task, self.data = task, mujoco.MjData(task.model)
        self.n = mujoco.mj_stateSize(task.model, STATE)

    def step_batch(self, state, action):
        m, d, out = self.task.model, self.data, state.copy()
        ctrl = np.clip(action, -1, 1) * CTRL_LIMIT
        for i in range(len(state)):
            mujoco.mj_setState(m, d, state[i, :self.n], STATE)
            d.ctrl[:] = ctrl[i]
            mujoco.mj_step(m, d)
            mujoco.mj_getState(m, d, out[i, :self.n], STATE)
            out[i, self.n:] = d.subtree_com[1]  # of the pre-step state: fine for a timing
        z = out[:, 3]
        return out, (z >= 0.3) & (z <= 1.0)

    def __getattr__(self, name):
        return getattr(self.task, name)


def ours_loop(steps: int) -> float:
    task = _LoopAnt(free_ant())
    policy = GaussianMLPPolicy(task.policy_input_dim, task.action_dim, HIDDEN)
    rng = np.random.default_rng(0)
    goals = task.sample_goal_box(300, rng)
    start = time.perf_counter()
    batch = collect(task, policy.numpy_actor(), goals, GoalSchedule(300, rng), rng, budget=steps, unit="steps",
                    n_slots=SLOTS)
    return batch.n_steps / (time.perf_counter() - start)


def gym_ant_v5(steps: int, with_policy: bool) -> float:
    env = gymnasium.make("Ant-v5")
    obs, _ = env.reset(seed=0)
    policy = GaussianMLPPolicy(obs.size + 2, env.action_space.shape[0], HIDDEN)
    actor = policy.numpy_actor()
    rng = np.random.default_rng(0)
    goal = np.zeros(2)
    start = time.perf_counter()
    for _ in range(steps):
        if with_policy:
            action = actor(np.concatenate([obs, goal])[None], rng)[0]
        else:
            action = env.action_space.sample()
        obs, _, terminated, truncated, _ = env.step(np.clip(action, -1, 1))
        if terminated or truncated:
            obs, _ = env.reset()
    return steps / (time.perf_counter() - start)


def _random_controls(shape) -> np.ndarray:
    """Controls as the untrained policy gives them: N(0, 1) clipped to [-1, 1], times 150."""
    return np.clip(np.random.default_rng(0).normal(size=shape), -1, 1) * CTRL_LIMIT


def raw_mj_step(steps: int, horizon: int = 500) -> float:
    """Episodes of ``horizon`` steps from the reset pose, as the collector's, with ``mj_step``."""
    task = free_ant()
    data = mujoco.MjData(task.model)
    init = task.qpos(task.reset_batch(1, None))[0]
    ctrl = _random_controls((steps, task.action_dim))
    model, step = task.model, mujoco.mj_step
    start = time.perf_counter()
    for i in range(steps):
        if i % horizon == 0:
            mujoco.mj_resetData(model, data)
            data.qpos[:] = init
        data.ctrl[:] = ctrl[i]
        step(model, data)
    return steps / (time.perf_counter() - start)


def raw_rollout(nstep: int = 500) -> float:
    """128 open-loop episodes of ``nstep`` steps in one ``mujoco.rollout`` call on every core."""
    task = free_ant()
    threads = run_threads()
    pool = mujoco.rollout.Rollout(nthread=threads)
    datas = [mujoco.MjData(task.model) for _ in range(threads)]
    state0 = task.reset_batch(SLOTS, None)[:, :mujoco.mj_stateSize(task.model, STATE)]
    ctrl = _random_controls((SLOTS, nstep, task.action_dim))
    pool.rollout(task.model, datas, state0, ctrl[:, :5])  # warm-up
    start = time.perf_counter()
    pool.rollout(task.model, datas, state0, ctrl)
    elapsed = time.perf_counter() - start
    pool.close()
    return SLOTS * nstep / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps (a check that it runs)")
    args = parser.parse_args()
    pin_blas()  # as inside every run (goalgan_core.threads.one_blas_thread)
    torch.set_num_threads(1)
    n = 4000 if args.quick else 60000
    first = ours(n)  # measured again at the end: the two bracket the machine's drift
    rows = {
        "ours_1_thread": ours(n, threads=1),
        "ours_contact_forces": ours(n, contact_forces=True),
        "ours_loop": ours_loop(n),
        "gym_ant_v5": gym_ant_v5(n // 10, with_policy=True),
        "gym_ant_v5_no_policy": gym_ant_v5(n // 10, with_policy=False),
        "raw_mj_step": raw_mj_step(n // 2),
        "raw_rollout": raw_rollout(50 if args.quick else 500),
    }
    last = ours(n)
    rows = {"ours": (first + last) / 2, **rows, "ours_first": first, "ours_last": last}
    sim_seconds = {"gym_ant_v5": 0.05, "gym_ant_v5_no_policy": 0.05}
    print(f"Ant benchmark ({platform.machine()}, {run_threads()} physics threads, mujoco {mujoco.__version__}, "
          f"gymnasium {gymnasium.__version__}); env-steps/s, policy {HIDDEN} in the loop unless noted")
    for name, rate in rows.items():
        print(f"  {name:22s} {rate:10.0f} steps/s   {rate * sim_seconds.get(name, 0.02):8.0f} simulated s per s")
    ratios = {
        "ours / gym_ant_v5": rows["ours"] / rows["gym_ant_v5"],
        "ours / gym_ant_v5 (simulated time)": rows["ours"] * 0.02 / (rows["gym_ant_v5"] * 0.05),
        "ours / ours_loop": rows["ours"] / rows["ours_loop"],
        "ours_contact_forces / gym_ant_v5": rows["ours_contact_forces"] / rows["gym_ant_v5"],
        "ours / raw_mj_step": rows["ours"] / rows["raw_mj_step"],
        "ours / raw_rollout": rows["ours"] / rows["raw_rollout"],
        "ours_1_thread / raw_mj_step": rows["ours_1_thread"] / rows["raw_mj_step"],
    }
    for name, value in ratios.items():
        print(f"  {name:36s} {value:6.2f}x")
    out = {"steps_per_s": rows, "ratios": ratios, "quick": args.quick, "physics_threads": run_threads(),
           "cpu": cpu_kind(), "machine": platform.platform(), "cpu_count": os.cpu_count()}
    if not args.quick:
        Path(__file__).with_name("ant_results.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
