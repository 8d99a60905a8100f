"""docs/performance.md's tables (and docs/ant.md's cost of an outer iteration), generated from the
benchmark JSONs in ``benchmarks/`` (each
script writes its JSON; ``python benchmarks/tables.py``, which ``make bench`` runs last, rewrites
the tables between their marker lines), so that a number on that page is the one the
last run of its benchmark measured, with the machine the JSON records stated once per table. A
test holds the page to what the committed JSONs give.
"""

from __future__ import annotations

import json
from pathlib import Path
from statistics import median
from typing import Callable

from goalgan_core.study.results_doc import rewrite


def _n(value: float) -> str:
    """A count with thin groups of three, as the docs write them: 1 083 465."""
    return f"{value:,.0f}".replace(",", " ")


def _span(values: list[float], digits: int | None = None) -> str:
    """The range of repeated timings: two decimals below 10 s, one above."""
    digits = digits if digits is not None else (2 if max(values) < 10 else 1)
    return f"{min(values):.{digits}f}-{max(values):.{digits}f} s"


def machine_line(data: dict, *keys: str) -> str:
    """The machine a JSON records ('cpu', else 'machine'), and what else it says of the run."""
    machine = data.get("cpu") or data.get("machine") or "not recorded"
    extra = "; ".join(f"{k.replace('_', ' ')} {data[k]}" for k in keys if k in data)
    return f"Measured on: {machine}" + (f" ({extra})" if extra else "") + "."


def collection_table(data: dict) -> str:
    """``benchmarks/run.py``: rollout collection against gymnasium-robotics, TRPO against
    sb3-contrib, the policy forward's two back ends."""
    r, q, sizes = data["results"], data["ratios"], data["sizes"]
    rows = [
        ("(a) rollout collection, U-maze, 64-64 policy in the loop, env-steps/s",
         _n(r["collect_ours_steps_per_s"]) + (f" ({_n(sizes['slots'])} episodes side by side)" if "slots" in sizes
                                              else ""),
         f"{_n(r['collect_gymnasium_robotics_steps_per_s'])} (gymnasium-robotics `PointMaze_UMaze-v3`, one env "
         "through gymnasium)", f"**{q['collect_ours_vs_gymnasium_robotics']:.0f}x**", ">= 100x"),
        ("(a') the same with 128 episodes side by side (the training setting)",
         _n(r["collect_ours_128_slots_steps_per_s"]), _n(r["collect_gymnasium_robotics_steps_per_s"]),
         f"{q['collect_ours_128_slots_vs_gymnasium_robotics']:.0f}x", ""),
        ("(a'') `PointMaze_UMaze-v3` itself through our collector, via the goal-env adapter (64 copies)",
         _n(r["collect_gym_adapter_pointmaze_steps_per_s"]), _n(r["collect_gymnasium_robotics_steps_per_s"]),
         f"{q['gym_adapter_pointmaze_vs_gymnasium_robotics']:.1f}x; our U-maze is "
         f"{q['collect_ours_128_slots_vs_gym_adapter_pointmaze']:.0f}x faster", ""),
    ]
    if "trpo_sb3_contrib_s" in r:
        rows.append((f"(b) TRPO, {sizes['trpo_iterations']} iterations x {_n(sizes['trpo_steps'])} steps, 64-64 "
                     "policy, U-maze", f"{r['trpo_ours_s']:.1f} s", f"{r['trpo_sb3_contrib_s']:.1f} s (sb3-contrib "
                     "`TRPO` on our env)", f"**{q['trpo_sb3_contrib_time_over_ours']:.1f}x**", ">= 10x"))
    for n in (128, 2000):
        numpy_us, torch_us = r[f"policy_forward_numpy_{n}_rows_us"], r[f"policy_forward_torch_{n}_rows_us"]
        fast, slow = sorted([(numpy_us, "numpy float32"), (torch_us, "torch")])
        rows.append((f"policy forward, {n} rows", f"{fast[0]:.0f} us ({fast[1]})", f"{slow[0]:.0f} us ({slow[1]})",
                     f"{slow[0] / fast[0]:.1f}x", ""))
    lines = [machine_line(data, "python", "torch"), "",
             "| measurement | ours | baseline | ratio | target |", "| --- | --- | --- | --- | --- |"]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


ANT_ROWS = [
    ("ours", "ours: Free Ant through the training collector, 128 episodes side by side, `mujoco.batch`", None, ""),
    ("gym_ant_v5", "gymnasium `Ant-v5` via `gymnasium.make`, one env at a time, same-size policy",
     "ours / gym_ant_v5", "ours against it (target >= 2x)"),
    ("gym_ant_v5_no_policy", "the same, random actions (no policy)", None, ""),
    ("ours_1_thread", "ours, 1 thread", None, ""),
    ("ours_contact_forces", "ours with the rllab contact forces (`env.contact_forces`)",
     "ours_contact_forces / gym_ant_v5", "against `Ant-v5`"),
    ("ours_loop", "the alternative not chosen: a Python loop of `mj_setState` / `mj_step` / `mj_getState` per "
                  "episode", "ours / ours_loop", "ours against it"),
    ("raw_mj_step", "raw `mj_step`, one MjData, 500-step episodes, random controls (one core)",
     "ours / raw_mj_step", "ours reach"),
    ("raw_rollout", "raw `mujoco.rollout`, 128 open-loop episodes x 500 steps in one call, random controls",
     "ours / raw_rollout", "ours reach (target >= 0.8)"),
]
"""``benchmarks/ant.py``'s rows: the JSON key, what it measures, the ratio shown beside it and
what that ratio says."""


def ant_table(data: dict) -> str:
    steps, ratios = data["steps_per_s"], data["ratios"]
    lines = [machine_line(data, "physics_threads", "cpu_count"), "",
             "| measurement | env-steps/s | ratio |", "| --- | --- | --- |"]
    for key, what, ratio, says in ANT_ROWS:
        if key not in steps:
            continue
        cell = _n(steps[key]) + (f" ({_n(steps['ours_first'])} first, {_n(steps['ours_last'])} last)"
                                 if key == "ours" and "ours_first" in steps else "")
        shown = f"{says} **{ratios[ratio]:.2f}x**" if ratio in ratios else ""
        lines.append(f"| {what} | {cell} | {shown} |")
    return "\n".join(lines)


def numerics_table(data: dict) -> str:
    """``benchmarks/numerics.py``: an outer iteration pinned against native, in fresh processes."""
    lines = [machine_line(data, "repeats"), "",
             "| outer iteration | pinned | native | pinned / native (medians) | TRPO pinned / native | labels and GAN | "
             "rollouts and rest |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for case, c in data["cases"].items():
        p, n = c["phases_median_s"]["pinned"], c["phases_median_s"]["native"]
        lines.append(f"| {case} | {_span(c['pinned'])} | {_span(c['native'])} | **{c['pinned_over_native']:.2f}x** | "
                     f"{p['trpo']:.2f} / {n['trpo']:.2f} s | {p['gan']:.2f} / {n['gan']:.2f} s | "
                     f"{p['rollouts and rest']:.2f} / {n['rollouts and rest']:.2f} s |")
    return "\n".join(lines)


def aggregate_table(data: dict) -> str:
    """``benchmarks/aggregate.py``: the study's bootstraps, rliable's against ours."""
    shape = data["shape"]
    lines = [machine_line(data) + f" Shape: {shape['runs']} runs x {shape['tasks']} tasks, {shape['methods']} "
             f"methods, {shape['pairs']} pairs, {shape['thresholds']} thresholds, {shape['resamples']} "
             f"resamples; medians of {len(data['aggregates']['times']['ours'])}.", "",
             "| bootstrap | rliable | ours | ratio | bit for bit |", "| --- | --- | --- | --- | --- |"]
    for key, name in (("probability_of_improvement", f"P(X > Y), {shape['pairs']} pairs"),
                      ("aggregates", f"aggregates, {shape['methods']} methods"),
                      ("performance_profiles", f"performance profiles, {shape['methods']} methods")):
        if key not in data:
            continue
        b = data[key]
        lines.append(f"| {name} | {b['rliable_s']:.2f} s ({_span(b['times']['rliable'])}) | {b['ours_s']:.3f} s "
                     f"({_span(b['times']['ours'], 3)}) | **{b['speedup']:.0f}x** | {'yes' if b['identical'] else 'no'} |")
    return "\n".join(lines)


ROUTES = [("whole", "whole batch"), ("chunked-torch", "chunked, torch"),
          ("chunked-numpy", "chunked, numpy products"), ("chunked-numpy-forward", "numpy products and passes (default)")]


def trpo_routes_table(data: dict) -> str:
    """``benchmarks/trpo_routes.py``: an outer iteration of Goal GAN on each TRPO route; the
    baseline is the route the archive used on that task."""
    lines = [machine_line(data, "repeats"), "",
             "| task | baseline | " + " | ".join(name for _, name in ROUTES) + " | default / baseline | TRPO alone |",
             "| --- | --- |" + " --- |" * (len(ROUTES) + 2)]
    for case, c in data["cases"].items():
        base = "whole" if "whole" in c else "chunked-torch"
        cells = [_span(c[key]["seconds"]) if key in c else "-" for key, _ in ROUTES]
        default = c["chunked-numpy-forward"]
        trpo = median(default["trpo_s"]) / median(c[base]["trpo_s"])
        lines.append(f"| {case} | {dict(ROUTES)[base]} | " + " | ".join(cells) +
                     f" | **{median(default['seconds']) / median(c[base]['seconds']):.2f}x** | {trpo:.2f}x |")
    return "\n".join(lines)


def ant_iteration_table(data: dict) -> str:
    """``benchmarks/ant_iteration.py``: a paper-budget Ant outer iteration by phase against the
    open-loop replay of its own episodes."""
    phases, replay = data["phases_s"], data["replay_all"]
    rows = [("env steps of the iteration", f"{_n(replay['steps'])} ({_n(replay['training_episodes'])} training and "
             f"{_n(replay['coverage_episodes'])} coverage episodes)"),
            ("physics (MuJoCo step and centre of mass, one batched call per time step)", f"{phases['physics']:.1f}"),
            ("policy forward and noise", f"{phases['policy']:.1f}"),
            ("collector bookkeeping", f"{phases['bookkeeping']:.1f}"),
            ("TRPO (baseline, GAE, 5 updates on 8192-row chunks)", f"{phases['trpo']:.1f}"),
            ("labels and GAN", f"{phases['gan']:.1f}"),
            ("**outer iteration**", f"**{data['iteration_s']:.1f}**"),
            ("open-loop replay of every episode", f"{replay['replay_raw_rollout_s']:.1f}"),
            ("**iteration / replay**", f"**{replay['iteration_over_replay']:.2f}x** "
             f"({replay['physics_over_replay']:.2f}x for the physics alone)")]
    lines = [machine_line(data, "threads", "mujoco"), "", f"| {data['env']} | seconds |", "| --- | --- |"]
    return "\n".join(lines + [f"| {a} | {b} |" for a, b in rows])


def sweep_table(data: dict) -> str:
    """``benchmarks/sweep.py``: seeds through ``run_sweep`` against one run alone, and what
    stacking 4 seeds into one process would save in the collector and in TRPO."""
    r = data["results"]
    lines = [machine_line(data, "cpus", "torch") + f" {data['config']}, {data['iterations']} outer iterations.", "",
             "| measurement | value |", "| --- | --- |",
             f"| one run alone | {r['single_run_s']:.1f} s |",
             f"| {data['seeds']} seeds through `run_sweep`, {data['jobs']} jobs | {r['sweep_s']:.1f} s: "
             f"{r['per_seed_s']:.1f} s a seed, **{r['per_seed_over_single']:.2f}x** a run alone "
             f"(floor 1/{data['jobs']}) |",
             f"| {data['seeds']} seeds extrapolated to 300 outer iterations | about {r['projected_10_seeds_paper_budget_min']:.0f} "
             "min (an upper estimate: the measured iterations include start-up and GAN pretraining) |",
             f"| one collector call for 4 seeds' episodes against 4 calls | {r['collect_4_separate_over_joint']:.2f}x faster |",
             f"| one TRPO step over 4 seeds' rows against 4 steps | {r['trpo_4_separate_over_joint']:.2f}x (below 1: slower) |"]
    return "\n".join(lines)


def blas_products_table(data: dict) -> str:
    """``benchmarks/blas_products.py``: one Fisher-vector product's matrix products through torch
    and numpy, pinned and native, in fresh processes."""
    lines = [machine_line(data, "repeats") + f" The Ant policy ({'-'.join(str(w) for w in data['widths'])}), "
             f"{_n(data['rows'])} rows, one thread.", "",
             "| numerics | torch | numpy | numpy / torch (medians) | numpy's bits the same at 1 and 2 threads |",
             "| --- | --- | --- | --- | --- |"]
    for mode in ("pinned", "native"):
        m = data[mode]
        lines.append(f"| {mode} | {_span(m['torch_s'])} | {_span(m['numpy_s'])} | **{m['numpy_over_torch']:.2f}x** | "
                     f"{'yes' if m['numpy_same_bits_at_1_and_2_threads'] else 'no'} |")
    return "\n".join(lines)


TABLES: dict[str, tuple[str, Callable[[dict], str], str]] = {
    "bench-collection": ("results.json", collection_table, "performance.md"),
    "bench-ant": ("ant_results.json", ant_table, "performance.md"),
    "bench-numerics": ("numerics.json", numerics_table, "performance.md"),
    "bench-numerics-ant-paper": ("numerics_ant_paper.json", numerics_table, "performance.md"),
    "bench-sweep": ("sweep_results.json", sweep_table, "performance.md"),
    "bench-blas-products": ("blas_products.json", blas_products_table, "performance.md"),
    "bench-aggregate": ("aggregate.json", aggregate_table, "performance.md"),
    "bench-trpo-routes": ("trpo_routes.json", trpo_routes_table, "performance.md"),
    "bench-ant-iteration": ("ant_iteration_ant-maze.json", ant_iteration_table, "ant.md"),
}
"""Each generated table: its JSON in ``benchmarks/``, its renderer and the page in docs/ it is on."""


def tables(benchmarks: Path, doc: str | None = None) -> dict[str, str]:
    """Each table (of one page of docs/, or of all) rendered from its JSON (a JSON not there: a
    line saying so)."""
    out = {}
    for name, (file, render, page) in TABLES.items():
        if doc is not None and page != doc:
            continue
        path = Path(benchmarks) / file
        out[name] = render(json.loads(path.read_text())) if path.exists() else f"(no {file}: run its benchmark)"
    return out


BY = "python benchmarks/tables.py"
"""Who rewrites these tables, as their marker lines say."""


def update(docs: Path, benchmarks: Path) -> list[str]:
    """Rewrite the tables of each page of ``docs`` from the JSONs; the pages that changed."""
    pages = sorted({page for _, _, page in TABLES.values()})
    return [page for page in pages if rewrite(Path(docs) / page, tables(benchmarks, page), by=BY)]
