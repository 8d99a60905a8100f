"""The outer loop of Generative Goal Learning (paper Algorithm 1), wiring task, learner, goals.

One outer iteration (paper Algorithm 1, in the order of the authors' launchers):
1. goals = generator.sample()          (Goal GAN: 200 from G(z) + noise, 100 from the replay)
2. 5 TRPO iterations on episodes whose goals come from that list
3. labels: R̄^g from the pooled TRPO rollouts (goals attempted >= 2 times), GOID = R_min..R_max
4. generator.update(labels)            (Goal GAN: 200 GAN iterations, replay update)
5. coverage over the test goals (logging only; drawn from its own random stream)
Iteration 0 is the coverage of the initial policy; before it, the generator is initialised on
goal-space states the initial policy visits (supplement A.2).

Every method runs through this one loop; they differ only in the generator (``goals/``). Steps
the policy trains on are ``env_steps``; steps a teacher spends on its own rollouts (labelling,
Alice, the oracle's rejection sampling) are ``teacher_env_steps``; both are cumulative.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd
import torch

from goalgan_core import numerics
from goalgan_core.config import ExperimentConfig
from goalgan_core.envs.base import GoalTask
from goalgan_core.tasks import make_task
from goalgan_core.evaluation import Coverage, evaluate_coverage
from goalgan_core.goals import GoalOutcomes, TeacherContext, make_generator
from goalgan_core.goals.labels import goid_labels, label_fractions
from goalgan_core.learner.agent import PolicyLearner
from goalgan_core.learner.baseline import LinearFeatureBaseline
from goalgan_core.learner.policy import GaussianMLPPolicy
from goalgan_core.learner.update import policy_update
from goalgan_core.results import RunStore
from goalgan_core.rollouts import (Batch, EpisodeRules, Episodes, GoalSchedule, collect, pool_episodes,
                                   success_counts)
from goalgan_core.seeding import derived_rng, seed_everything
from goalgan_core.threads import one_blas_thread

EVAL_STREAM = 1
"""Sub-stream id of the evaluation random generator (see seeding.derived_rng)."""


class Experiment:
    """All state of one run; ``step()`` performs one outer iteration and returns its metrics row."""

    def __init__(self, cfg: ExperimentConfig, task: GoalTask | None = None) -> None:
        self.cfg = cfg
        self.rng = seed_everything(cfg.run.seed)
        self.task = task if task is not None else make_task(cfg.env, cfg.eval)
        self.policy = GaussianMLPPolicy(self.task.policy_input_dim, self.task.action_dim,
                                        cfg.policy.hidden_sizes, cfg.policy.init_std, cfg.policy.learn_std)
        self.baseline = LinearFeatureBaseline()
        self.generator = make_generator(cfg, self.task)
        self.context = TeacherContext(self.task, lambda: self.policy.numpy_actor(), cfg.trpo.n_envs,
                                      make_learner=lambda *spec: PolicyLearner(*spec, trpo=cfg.trpo))
        self.generator.bind(self.context)
        self.test_goals = self.task.test_goals()
        self.iteration = 0
        self.env_steps = 0
        self.wall_time = 0.0
        self.last_goals: dict[str, np.ndarray] | None = None
        self.last_teacher: dict[str, np.ndarray] = {}
        self.last_coverage: Coverage | None = None

    # ------------------------------------------------------------------ pieces
    def initialize(self) -> dict[str, Any]:
        """Roll out the initial policy towards uniform goals; initialise the generator on the
        goal-space states visited (every step, plus each episode's start)."""
        n = self.cfg.goals.init_states
        batch = self._towards_uniform_goals(n)
        if self.cfg.goals.init_state_order == "episode":  # a slot's episodes, each whole, one after another
            visited = batch.achieved.transpose(1, 0, 2)[batch.active.T]
        else:
            visited = batch.achieved[batch.active]
        starts = self.task.achieved_goal(self.task.reset_batch(len(batch.episodes.length), self.rng))
        visited = np.concatenate([starts, visited])[:n]
        logs = self.generator.initialize(visited, self.rng)
        return {"init_env_steps": batch.n_steps, **logs}

    def evaluate(self) -> Coverage:
        rng = derived_rng(self.cfg.run.seed, EVAL_STREAM, self.iteration)
        goals = self.task.sample_feasible(self.cfg.eval.n_goals, rng) if self.cfg.eval.fresh_goals else self.test_goals
        return evaluate_coverage(self.task, self.policy.numpy_actor(), rng, self.cfg.eval.n_rollouts, goals)

    def _towards_uniform_goals(self, n: int) -> Batch:
        """At least n steps of the current policy heading for goals uniform over the goal box."""
        goals = self.task.sample_goal_box(max(1, n // self.task.horizon + 1), self.rng)
        return collect(self.task, self.policy.numpy_actor(), goals, GoalSchedule(len(goals), self.rng), self.rng,
                       budget=n, unit="steps", n_slots=self.cfg.trpo.n_envs)

    def uniform_goal_states(self, n: int) -> np.ndarray:
        """n goal-space states of the current policy heading for goals uniform over the goal box
        (``goals.replay_state_source = 'uniform'``); teacher steps."""
        batch = self._towards_uniform_goals(n)
        self.context.steps += batch.n_steps
        return batch.achieved[batch.active][:n]

    def policy_update(self, batch: Batch) -> dict[str, float]:
        """Baseline, GAE and one TRPO step on a batch of complete episodes."""
        return policy_update(self.policy, self.baseline, batch, self.cfg.trpo)

    def label(self, goals: np.ndarray, episodes: list[Episodes]) -> GoalOutcomes:
        """GOID labels from the pooled policy-update rollouts, or from new rollouts (teacher steps)."""
        g = self.cfg.goals
        pooled = pool_episodes(episodes)
        if g.label_source == "trpo":
            attempts, successes = success_counts(pooled, len(goals))
        else:
            attempts, successes = self.context.rollout_successes(goals, g.label_rollouts, self.rng)
        outcomes = goid_labels(goals, attempts, successes, g.r_min, g.r_max, g.min_attempts)
        return outcomes._replace(episodes=pooled)

    # ------------------------------------------------------------------ one outer iteration
    def step(self) -> dict[str, Any]:
        cfg = self.cfg
        start = time.perf_counter()
        self.iteration += 1
        teacher_before = self.context.steps
        goals = self.generator.sample(self.rng)
        schedule = GoalSchedule(len(goals), self.rng, cfg.trpo.goal_draw)
        episodes, updates = [], []
        batch = None
        for _ in range(cfg.trpo.inner_iterations):
            batch = collect(self.task, self.policy.numpy_actor(), goals, schedule, self.rng,
                            budget=cfg.trpo.batch_size, unit=cfg.trpo.batch_unit, n_slots=cfg.trpo.n_envs,
                            rules=EpisodeRules(dist_reward_weight=cfg.env.dist_reward_weight),
                            overshoot=cfg.trpo.overshoot)
            self.env_steps += batch.n_steps
            episodes.append(batch.episodes)
            updates.append(self.policy_update(batch))
        outcomes = self.label(goals, episodes)
        if cfg.goals.replay_state_source == "uniform" and cfg.goals.replay_on_policy:
            visited = self.uniform_goal_states(cfg.goals.replay_on_policy)
        else:
            visited = batch.achieved[batch.active]
        gen_logs = self.generator.update(outcomes, visited, self.rng)
        self.last_teacher = self.generator.snapshot()
        coverage = self.evaluate()
        self.wall_time += time.perf_counter() - start
        self.last_goals = {"goals": goals, "attempts": outcomes.attempts, "mean_return": outcomes.mean_return,
                           "labelled": outcomes.labelled, "goid": outcomes.goid}
        self.last_coverage = coverage
        train_success = float(np.mean(np.concatenate([e.success for e in episodes])))
        row = self._row(coverage)
        row.update({"n_goals": len(goals), **label_fractions(outcomes, cfg.goals.r_min, cfg.goals.r_max),
                    "teacher_env_steps_iter": self.context.steps - teacher_before,
                    "train/success_rate": train_success,
                    "train/policy_std": float(self.policy.log_std.detach().exp().mean())})
        for key in updates[0]:
            row[key] = float(np.mean([u[key] for u in updates]))
        row.update(gen_logs)
        return row

    def _row(self, coverage: Coverage) -> dict[str, Any]:
        return {"outer_iteration": self.iteration, "coverage": coverage.coverage, "env_steps": self.env_steps,
                "teacher_env_steps": self.context.steps, "wall_time_s": self.wall_time,
                "replay_size": self.generator.replay_size, "eval_env_steps": coverage.env_steps}

    def start(self) -> dict[str, Any]:
        """Initialise the generator and measure iteration 0."""
        t0 = time.perf_counter()
        logs = self.initialize()
        coverage = self.evaluate()
        self.wall_time += time.perf_counter() - t0
        self.last_coverage = coverage
        return {**self._row(coverage), "n_goals": 0, **logs}

    # ------------------------------------------------------------------ resume
    def state_dict(self) -> dict[str, Any]:
        # no wall time here: state.pt depends only on config and seed (timing.parquet has it)
        return {"iteration": self.iteration, "env_steps": self.env_steps, "teacher_env_steps": self.context.steps,
                "rng": self.rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
                "policy": self.policy.state_dict(), "baseline": self.baseline.state_dict(),
                "generator": self.generator.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.iteration, self.env_steps = state["iteration"], state["env_steps"]
        self.wall_time = state.get("wall_time", 0.0)  # states written before timing.parquet existed
        self.context.steps = state.get("teacher_env_steps", 0)
        self.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        self.policy.load_state_dict(state["policy"])
        self.baseline.load_state_dict(state["baseline"])
        self.generator.load_state_dict(state["generator"])

    def policy_checkpoint(self) -> dict[str, Any]:
        spec = {"input_dim": self.policy.input_dim, "action_dim": self.policy.action_dim,
                "hidden_sizes": tuple(self.cfg.policy.hidden_sizes), "init_std": self.cfg.policy.init_std,
                "learn_std": self.cfg.policy.learn_std}
        return {"spec": spec, "weights": self.policy.state_dict(), "iteration": self.iteration}


def _last_iteration_seconds(rows: list[dict[str, Any]]) -> float:
    """The wall time of the last stored outer iteration (0 where fewer than one is stored): what a
    ``deadline`` projects the next one to take."""
    if len(rows) < 2:
        return 0.0
    a, b = rows[-2].get("wall_time_s"), rows[-1].get("wall_time_s")
    return float(b - a) if pd.notna(a) and pd.notna(b) else 0.0


def run_experiment(cfg: ExperimentConfig, out_dir: str | Path | None = None, resume: bool = False,
                   progress: bool = False, until_iteration: int | None = None, deadline: float | None = None,
                   on_iteration: Callable[[dict[str, Any]], None] | None = None,
                   callbacks: Sequence[Any] = (), task: GoalTask | None = None,
                   expected_seconds: float | None = None) -> pd.DataFrame:
    """Run (or resume) an experiment; with ``out_dir`` everything is stored as it happens.

    Stop conditions, for runs longer than one stretch of work (continue them with
    ``resume=True``, on this machine or another): ``until_iteration`` stops once that many outer
    iterations are done in total; ``deadline`` (a ``time.time()`` value) starts no iteration that
    the last one's duration says would end after it; before any training iteration is timed
    (a new run: iteration 0 only evaluates) it projects ``expected_seconds`` instead (a sweep
    passes its projection), else nothing. A run continued this way ends bit-identical
    to an uninterrupted one (tested). ``on_iteration(row)`` is called after each stored
    iteration (sweeps use it for heartbeats and progress). ``callbacks``: objects with
    ``on_iteration(row)`` and optionally ``on_start(rows)`` and ``close()`` (``goalgan_core.logging``:
    CSV, TensorBoard). ``task``: a ``GoalTask`` object to train on instead of the one ``cfg.env``
    names (its name and class are stored, and a resume must pass the same). Returns the metrics.
    numpy's BLAS runs at one thread meanwhile (``threads.one_blas_thread``).
    """
    numerics.check()
    with one_blas_thread():
        return _run(cfg, out_dir, resume, progress, until_iteration, deadline, on_iteration, callbacks, task,
                    expected_seconds)


def _run(cfg: ExperimentConfig, out_dir: str | Path | None, resume: bool, progress: bool,
         until_iteration: int | None, deadline: float | None,
         on_iteration: Callable[[dict[str, Any]], None] | None, callbacks: Sequence[Any],
         task: GoalTask | None, expected_seconds: float | None) -> pd.DataFrame:
    store = RunStore(out_dir) if out_dir is not None else None
    resuming = False
    if store is not None:
        identity = None if task is None else {"name": str(task.name),
                                              "class": f"{type(task).__module__}.{type(task).__qualname__}"}
        cfg, resuming = store.create(cfg, resume, identity)
    exp = Experiment(cfg, task)
    rows: list[dict[str, Any]] = []
    if resuming:
        exp.load_state_dict(store.load_state())
        store.record_resume(exp.iteration + 1)  # only where the machine or pin changed
        rows = [r for r in store.read_metrics().to_dict("records") if r["outer_iteration"] <= exp.iteration]
        if rows and "wall_time_s" in rows[-1] and pd.notna(rows[-1]["wall_time_s"]):
            exp.wall_time = float(rows[-1]["wall_time_s"])
    else:
        if store is not None and resume:  # a stored config without a state: computed again from 0
            store.record_resume(0)
        rows.append(exp.start())
        if store is not None:
            _save_iteration(store, exp, rows, first=True)
    total = cfg.run.outer_iterations if until_iteration is None else min(until_iteration, cfg.run.outer_iterations)
    # a resumed run's next iteration is projected from its last; a new one's from the caller's expectation
    last_duration = _last_iteration_seconds(rows) or (expected_seconds or 0.0)
    for callback in callbacks:
        if hasattr(callback, "on_start"):
            callback.on_start(rows)
        elif not resuming:
            callback.on_iteration(rows[0])
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=cfg.run.outer_iterations, initial=exp.iteration, desc=f"{cfg.env.name} {cfg.run.method}",
                   unit="itr", dynamic_ncols=True)
        bar.set_postfix(coverage=f"{rows[-1]['coverage']:.3f}")
    while exp.iteration < total:
        if deadline is not None and time.time() + last_duration > deadline:
            break
        started = time.time()
        rows.append(exp.step())
        last_duration = time.time() - started
        if store is not None:
            _save_iteration(store, exp, rows)
        if on_iteration is not None:
            on_iteration(rows[-1])
        for callback in callbacks:
            callback.on_iteration(rows[-1])
        if bar is not None:
            bar.update(1)
            bar.set_postfix(coverage=f"{rows[-1]['coverage']:.3f}")
    if bar is not None:
        bar.close()
    for callback in callbacks:
        if hasattr(callback, "close"):
            callback.close()
    return pd.DataFrame(rows)


def _save_iteration(store: RunStore, exp: Experiment, rows: list[dict[str, Any]], first: bool = False) -> None:
    i = exp.iteration
    cov = exp.last_coverage
    store.write_arrays("coverage", i, test_goals=cov.test_goals, success_rate=cov.success_rate)
    if exp.last_goals is not None and not first:
        store.write_arrays("goals", i, **exp.last_goals)
    if exp.last_teacher and not first:
        store.write_arrays("teacher", i, **exp.last_teacher)
    policy = exp.policy_checkpoint()
    if first or i % exp.cfg.run.checkpoint_every == 0 or i == exp.cfg.run.outer_iterations:
        store.save_torch(store.dir / "checkpoints" / f"policy_iter_{i:04d}.pt", policy)
    store.save_torch(store.policy_path, policy)  # the latest policy: what a stored run keeps of it
    # metrics before state: a crash in between leaves a metrics row past the state, which the
    # resume drops and recomputes (the other order would lose the row)
    store.write_metrics(rows)
    store.save_torch(store.state_path, exp.state_dict())
