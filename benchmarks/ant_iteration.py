"""One Ant outer iteration at the paper's budget against the physics floor, in one run.

Times one outer iteration of Goal GAN (code profile, paper scale: 5 TRPO iterations of 100 000
steps, labels, GAN, coverage of the test goals) after its iteration 0, split into

* ``physics``      time inside the task's batched MuJoCo step (centre of mass included)
* ``policy``       the policy's forward passes and action noise in the collector
* ``bookkeeping``  the rest of the collector (policy inputs, success tests, recording)
* ``trpo``         baseline fit, GAE and the TRPO updates
* ``gan``          labels and the generator's update (GAN training, replay)
* ``other``        what is left of the iteration
(coverage rollouts count towards physics, policy and bookkeeping like the training rollouts),

then measures two floors on the same threads:

* ``replay_all``: raw ``mujoco.rollout`` replaying every episode the iteration simulated (the five
  TRPO batches and the coverage rollouts), open loop from the reset pose with their own controls,
  128 at a time. The physics is deterministic, so this simulates the same trajectories; it is the
  floor the iteration is measured against (target: iteration <= 1.25x it). Each batch is
  replayed as soon as it is collected, before its TRPO update (the replay's seconds are taken out
  of the iteration's), so a batch's physics and its replay are timed seconds apart, not minutes:
  a host whose speed drifts moves both alike (``segments`` in the JSON: each batch's physics
  against its replay). The coverage episodes' controls come from evaluating the same policy
  again after the timed iteration (the evaluation's random stream is fixed per iteration, so it
  gives the same episodes), replayed right after that evaluation; recording them costs the timed
  iteration nothing.
* ``raw_rollout_s``: 128 open-loop ants with random controls (the untrained policy's control
  distribution) for as many env steps as the iteration took, in 500-step episodes.

Run: ``python benchmarks/ant_iteration.py [--env ant-maze|free-ant] [--quick] [--set KEY=VALUE]``; writes
benchmarks/ant_iteration_<env>.json (not with --quick, which only checks that it runs).
Only public names are patched, so the same script times an older checkout
(``PYTHONPATH=/path/to/checkout``).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from collections import defaultdict
from pathlib import Path

import mujoco
import mujoco.rollout
import numpy as np

import goalgan_core.experiment as experiment
from goalgan_core.envs.ant import CTRL_LIMIT
from goalgan_core.numerics import cpu_kind
from goalgan_core.profiles import build_config

try:
    from goalgan_core.threads import run_threads
except ImportError:  # an older checkout
    from goalgan_core.envs.ant import default_threads as run_threads
try:
    from goalgan_core.threads import pin_blas
except ImportError:  # an older checkout pins BLAS when goalgan_core is imported

    def pin_blas() -> None:
        pass

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


class Timers:
    """Accumulated seconds per phase, and wrappers that add to them."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.stepped = 0  # rows given to the physics (older checkouts also stepped ended episodes)

    def wrap(self, name: str, fn, count_rows: bool = False):
        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[name] += time.perf_counter() - start
                if count_rows:
                    self.stepped += len(args[0])

        return timed


def instrument(exp, timers: Timers) -> None:
    physics = exp.task.physics
    physics.step = timers.wrap("physics", physics.step, count_rows=True)
    for name in ("centre_of_mass", "contacts_and_com"):  # older checkouts computed the CoM apart
        if hasattr(physics, name):
            setattr(physics, name, timers.wrap("physics", getattr(physics, name)))
    policy = exp.policy
    make_actor = policy.numpy_actor

    def numpy_actor():
        return timers.wrap("policy", make_actor())

    policy.numpy_actor = numpy_actor
    experiment.collect = timers.wrap("collect", experiment.collect)
    import goalgan_core.evaluation as evaluation

    stepper = "run_episodes" if hasattr(evaluation, "run_episodes") else "collect"  # an older checkout: collect
    setattr(evaluation, stepper, timers.wrap("collect", getattr(evaluation, stepper)))
    exp.policy_update = timers.wrap("trpo", exp.policy_update)
    exp.label = timers.wrap("gan", exp.label)
    exp.generator.update = timers.wrap("gan", exp.generator.update)


def raw_rollout_seconds(model: mujoco.MjModel, init_state: np.ndarray, steps: int, threads: int) -> float:
    """Seconds raw mujoco.rollout needs for ``steps`` env steps: 128 ants x 500 steps per call."""
    ants, horizon = 128, 500
    pool = mujoco.rollout.Rollout(nthread=threads)
    datas = [mujoco.MjData(model) for _ in range(threads)]
    state0 = np.tile(init_state, (ants, 1))
    rng = np.random.default_rng(0)
    pool.rollout(model, datas, state0, np.zeros((ants, 5, model.nu)))  # warm-up
    elapsed, done = 0.0, 0
    while done < steps:
        n = min(horizon, -(-(steps - done) // ants))
        ctrl = np.clip(rng.normal(size=(ants, n, model.nu)), -1, 1) * CTRL_LIMIT
        start = time.perf_counter()
        pool.rollout(model, datas, state0, ctrl)
        elapsed += time.perf_counter() - start
        done += ants * n
    pool.close()
    return elapsed * steps / done


def episode_controls(batch) -> list[np.ndarray]:
    """The control sequence of every episode of a TRPO batch (slots hold consecutive episodes)."""
    controls = np.clip(batch.actions, -1, 1) * CTRL_LIMIT
    out = []
    for k in range(batch.active.shape[1]):
        rows = np.nonzero(batch.active[:, k])[0]
        ends = rows[batch.dones[rows, k]]
        start = 0 if len(rows) == 0 else rows[0]
        for end in ends:
            out.append(controls[start:end + 1, k])
            start = end + 1
    return out


def replay_seconds(model: mujoco.MjModel, init_state: np.ndarray, episodes: list[np.ndarray], threads: int) -> tuple[float, int]:
    """Raw mujoco.rollout of the same episodes, open loop from the reset pose with their controls
    (the physics is deterministic, so this simulates the same trajectories): 128 at a time."""
    pool = mujoco.rollout.Rollout(nthread=threads)
    datas = [mujoco.MjData(model) for _ in range(threads)]
    elapsed, steps = 0.0, 0
    episodes = sorted(episodes, key=len)
    for i in range(0, len(episodes), 128):
        group = episodes[i:i + 128]
        horizon = max(len(e) for e in group)
        ctrl = np.zeros((len(group), horizon, model.nu))
        for j, e in enumerate(group):
            ctrl[j, :len(e)] = e
        start = time.perf_counter()
        pool.rollout(model, datas, np.tile(init_state, (len(group), 1)), ctrl)
        elapsed += time.perf_counter() - start
        steps += sum(len(e) for e in group)
    pool.close()
    return elapsed, steps


def coverage_batch(exp):
    """The coverage evaluation of ``exp``'s current policy again, recorded (actions and all): the
    same episodes the iteration's own evaluation ran, as its random stream is fixed per iteration."""
    import goalgan_core.evaluation as evaluation
    from goalgan_core.rollouts import collect

    recorded = []

    def recording(task, act, goals, next_goals, rng, *, n_episodes, horizon=None, n_slots=128, **kw):
        batch = collect(task, act, goals, next_goals, rng, budget=n_episodes, unit="episodes", horizon=horizon,
                        n_slots=n_slots, **kw)
        recorded.append(batch)
        return batch.episodes

    timed = evaluation.run_episodes
    evaluation.run_episodes = recording
    try:
        again = exp.evaluate()
    finally:
        evaluation.run_episodes = timed
    return recorded[0], again.coverage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="ant-maze", choices=("ant-maze", "free-ant"))
    parser.add_argument("--quick", action="store_true", help="smoke budget (a check that it runs)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a config override, as goalgan run's --set (e.g. trpo.forward=torch: "
                             "time another route in the same stretch of runs)")
    args = parser.parse_args()
    overrides = {}
    if args.set:  # imported only here, so that the script still times an older checkout without --set
        from goalgan_core.cli import parse_overrides

        overrides = parse_overrides(args.set)
    pin_blas()  # as inside every run (goalgan_core.threads.one_blas_thread)
    cfg = build_config(env=args.env, method="goal-gan", seed=0, scale="smoke" if args.quick else "paper",
                       profile="code", overrides=overrides or None)
    exp = experiment.Experiment(cfg)
    exp.start()
    timers = Timers()
    instrument(exp, timers)
    threads = run_threads()
    init = np.empty(mujoco.mj_stateSize(exp.task.model, STATE))
    init[:] = exp.task.reset_batch(1, None)[0, :len(init)]  # the reset pose: a constant row
    segments = []  # per TRPO batch, then the coverage: its steps, our physics, its replay
    update = exp.policy_update
    physics_mark = 0.0  # the physics seconds when the last batch's update ended

    def replayed(episodes, physics_s):
        replay_s, steps = replay_seconds(exp.task.model, init, episodes, threads)
        segments.append({"episodes": len(episodes), "steps": steps, "physics_s": physics_s,
                         "replay_raw_rollout_s": replay_s})

    def replay_then_update(batch):
        """Replay the batch just collected, then update: the pair is timed seconds apart."""
        nonlocal physics_mark
        start = time.perf_counter()
        replayed(episode_controls(batch), timers.seconds["physics"] - physics_mark)
        timers.seconds["replays"] += time.perf_counter() - start
        out = update(batch)
        physics_mark = timers.seconds["physics"]
        return out

    exp.policy_update = replay_then_update
    before = exp.env_steps
    start = time.perf_counter()
    row = exp.step()
    total = time.perf_counter() - start - timers.seconds["replays"]
    env_steps = int(row["env_steps"] - before + row["eval_env_steps"] + row.get("teacher_env_steps_iter", 0))
    s = timers.seconds
    collect_rest = s["collect"] - s["physics"] - s["policy"]
    phases = {"physics": s["physics"], "policy": s["policy"], "bookkeeping": collect_rest, "trpo": s["trpo"],
              "gan": s["gan"], "other": total - s["collect"] - s["trpo"] - s["gan"]}
    stepped = timers.stepped  # before the coverage is evaluated again below
    training_episodes = sum(seg["episodes"] for seg in segments)
    physics_before = timers.seconds["physics"]
    recorded, coverage_again = coverage_batch(exp)
    assert coverage_again == row["coverage"], "the evaluation again gave other episodes"
    coverage = episode_controls(recorded)
    replayed(coverage, timers.seconds["physics"] - physics_before)
    floor = raw_rollout_seconds(exp.task.model, init, env_steps, threads)
    all_s = sum(seg["replay_raw_rollout_s"] for seg in segments)
    all_steps = sum(seg["steps"] for seg in segments)
    paired = sum(seg["physics_s"] for seg in segments) / all_s
    per_segment = [seg["physics_s"] / seg["replay_raw_rollout_s"] for seg in segments]
    print(f"Ant outer iteration ({args.env}, code profile, {'smoke' if args.quick else 'paper'} budget, "
          f"{threads} threads, {platform.machine()}, mujoco {mujoco.__version__}): {env_steps} env steps "
          f"(training, coverage, teacher); {stepped} ant-steps simulated")
    for name, sec in phases.items():
        print(f"  {name:12s} {sec:7.2f} s  {100 * sec / total:5.1f} %")
    print(f"  {'iteration':12s} {total:7.2f} s")
    print(f"  raw mujoco.rollout of the same steps: {floor:.2f} s -> iteration / floor = {total / floor:.2f}x "
          f"(target <= 1.6x)")
    print(f"  every episode of the iteration ({training_episodes} training, {len(coverage)} coverage; {all_steps} "
          f"steps) replayed open loop by raw mujoco.rollout: {all_s:.2f} s -> iteration / replay = "
          f"{total / all_s:.2f}x (target <= 1.25x), physics / replay = {phases['physics'] / all_s:.2f}x")
    print(f"  each batch's physics / its replay, seconds apart ({len(segments) - 1} TRPO batches, then the coverage): "
          + ", ".join(f"{r:.2f}x" for r in per_segment) + f"; over all of them {paired:.2f}x")
    out = {"env": args.env, "threads": threads, "env_steps": env_steps, "ant_steps_simulated": stepped, "iteration_s": total,
           "phases_s": phases, "raw_rollout_s": floor, "ratio": total / floor,
           "replay_all": {"steps": all_steps, "training_episodes": training_episodes, "coverage_episodes": len(coverage),
                          "replay_raw_rollout_s": all_s, "iteration_over_replay": total / all_s,
                          "physics_over_replay": phases["physics"] / all_s},
           "segments": segments, "paired_physics_over_replay": paired, "quick": args.quick,
           "overrides": overrides, "cpu": cpu_kind(), "machine": platform.platform(), "mujoco": mujoco.__version__}
    if not args.quick:
        Path(__file__).with_name(f"ant_iteration_{args.env}.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
