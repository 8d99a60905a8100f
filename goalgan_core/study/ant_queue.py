"""The paper-budget Ant queue: every method of the paper's Ant figures at the paper's budget, one
run after another, so that whoever has a free core advances it (``goalgan grid ant-queue``).

A paper-budget Ant run costs 4-12 h of one core and the queue some tens of core-hours (``goalgan
grid ant-queue --status`` projects what is left from each method's measured seconds per
iteration): it spans many stretches of work on several machines. Each call runs the queue's runs in order, resuming the one
it stopped in, until its stop condition; finished runs are skipped. The runs land in the study
layout (``<results>/paper/code/<task>/<method>/seed_<s>``), which fig02 at paper scale and the
report read, and are committed as they stand (state.pt included: docs/ant.md).

The order (docs/ant.md): first the Ant Maze comparison of Fig. 2 (seed 0: SAGG-RIAC, asymmetric
self-play, uniform + L2, the oracle), then seeds 1 and 2 of Goal GAN and uniform sampling on both
tasks, then the Free Ant comparison (its panels have no SAGG-RIAC), then seeds 1 and 2 of
SAGG-RIAC and self-play on the Ant Maze (which decide the ordering steps of Fig. 2 that one seed
leaves within its noise), then the supplement's ablations (GAN fit all, true label, learning
progress), and last the pinned recompute (``canonical``) of the paper-budget Ant runs computed
before pin 2 or on older routes, each put in the stored run's place once it finishes. The
paper's oracle curves end at about iteration 214 (Ant Maze) and 263 (Free Ant), so the oracle
runs stop there.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

from goalgan_core.study import canonical, sweep
from goalgan_core.study.grid import RunSpec, Step, run_name, standing

SCALE, PROFILE = "paper", "code"

ORACLE_END = {"ant-maze": 214, "free-ant": 263}
"""Where the paper's oracle curves end (outer iterations)."""


def _runs(env: str, methods: tuple[str, ...], seeds: tuple[int, ...] = (0,)) -> tuple[RunSpec, ...]:
    return tuple(RunSpec(env, m, s) for m in methods for s in seeds)


def _oracle(env: str, label: str) -> Step:
    return Step(f"{label}. {env} oracle to {ORACLE_END[env]}", _runs(env, ("oracle",)),
                {"run.outer_iterations": str(ORACLE_END[env])})


QUEUE: tuple[Step, ...] = (
    Step("1. ant-maze seed 0: the Fig. 2 baselines", _runs("ant-maze", ("sagg-riac", "self-play", "uniform-l2"))),
    _oracle("ant-maze", "1"),
    Step("2. goal-gan and uniform, seeds 1-2", _runs("ant-maze", ("goal-gan", "uniform"), (1, 2))
         + _runs("free-ant", ("goal-gan", "uniform"), (1, 2))),
    Step("3. free-ant seed 0: the Fig. 2 baselines", _runs("free-ant", ("self-play", "uniform-l2"))),
    _oracle("free-ant", "3"),
    Step("4. ant-maze seeds 1-2: SAGG-RIAC and self-play", _runs("ant-maze", ("sagg-riac", "self-play"), (1, 2))),
    Step("5. both tasks seed 0: the supp. Fig. 8 ablations",
         _runs("ant-maze", ("gan-fit-all", "goal-gan-true-label", "goal-gan-progress"))
         + _runs("free-ant", ("gan-fit-all", "goal-gan-true-label", "goal-gan-progress"))),
)


RECOMPUTE = "6. pinned recomputes of the runs stored before pin 2 or on older routes"
ANT_TASKS = ("ant-maze", "free-ant")


def status(results: str | Path) -> list[dict]:
    """Each queued run with its step, iterations done and total, in queue order; the recomputes
    last (``canonical.stale_status``: their iterations recomputed so far)."""
    rows = [{"step": step.name, "spec": spec, "run": run_name(spec),
             **standing(results, spec, SCALE, PROFILE, step.overrides)} for step in QUEUE for spec in step.specs]
    recomputes = canonical.specs(results, SCALE, PROFILE, ANT_TASKS)
    return rows + [{"step": RECOMPUTE, "spec": spec, **row}
                   for spec, row in zip(recomputes, canonical.stale_status(results, SCALE, PROFILE, ANT_TASKS))]


def advance(results: str | Path, jobs: int = 1, threads: int = 1, deadline: Optional[float] = None,
            log: Callable[[str], None] = print, progress: bool = True) -> list[sweep.SweepReport]:
    """Advance the queue step by step (``sweep.advance``, ``jobs`` runs at a time, ``threads``
    each) until ``deadline`` (a ``time.time()`` value), then the recomputes. Returns the steps' reports."""
    reports = sweep.advance(QUEUE, SCALE, PROFILE, results, jobs, threads, deadline, log, progress)
    if len(reports) < len(QUEUE) or reports[-1].stopped or reports[-1].failed:
        return reports
    log(RECOMPUTE)
    return reports + canonical.recompute(results, threads, deadline, log, progress, SCALE, PROFILE, ANT_TASKS)
