"""Recompute a stored run from its config and seed, and say whether it came out the same.

Same config + seed gives the same numbers on the same software and hardware; another CPU, or
other versions of MuJoCo, numpy or torch, may change the last bits of a float early in a run,
and a run is chaotic enough that the curves then part. The verdict says from which outer
iteration the recomputed metrics differ, so the two cases are told apart.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from goalgan_core.results import RunStore, machine

MACHINE_COLUMNS = ("wall_time_s",)
"""Metrics that measure the machine, not the run."""


class Verdict(NamedTuple):
    iterations: int  # outer iterations compared (0..iterations)
    first_difference: int | None  # the first outer iteration whose metrics differ, None: identical
    columns: tuple[str, ...]  # the metrics that differ there
    out_dir: Path
    stored_machine: dict | None = None  # results.machine() of the stored run (None: not recorded)
    this_machine: dict | None = None

    def __str__(self) -> str:
        if self.first_difference is None:
            return f"identical: the metrics of outer iterations 0-{self.iterations} match bit for bit"
        text = (f"differs from outer iteration {self.first_difference} on (of 0-{self.iterations}): "
                f"{', '.join(self.columns[:6])}{' ...' if len(self.columns) > 6 else ''}")
        if self.stored_machine is None:
            return text + "; the stored run does not record its machine (another CPU can cause this)"
        if self.stored_machine != self.this_machine:
            return text + f"; stored on {_describe(self.stored_machine)}, recomputed on {_describe(self.this_machine)}"
        return text + "; on the same kind of machine"


def _describe(machine: dict | None) -> str:
    return "?" if not machine else ", ".join(f"{k} {v}" for k, v in sorted(machine.items()))


def compare_metrics(stored: pd.DataFrame, recomputed: pd.DataFrame) -> tuple[int | None, tuple[str, ...]]:
    """The first outer iteration where any metric differs (NaN equals NaN), and those metrics."""
    columns = sorted((set(stored.columns) | set(recomputed.columns)) - set(MACHINE_COLUMNS))
    a = stored.set_index("outer_iteration").reindex(columns=[c for c in columns if c != "outer_iteration"])
    b = recomputed.set_index("outer_iteration").reindex(columns=a.columns)
    for iteration in a.index:
        if iteration not in b.index:
            return int(iteration), ("outer_iteration",)
        x, y = a.loc[iteration], b.loc[iteration]
        differ = tuple(c for c in a.columns if not _same(x[c], y[c]))
        if differ:
            return int(iteration), differ
    return None, ()


def _same(x, y) -> bool:
    if isinstance(x, float) and isinstance(y, float):
        return (np.isnan(x) and np.isnan(y)) or x == y
    try:
        return bool(x == y) or (pd.isna(x) and pd.isna(y))
    except (TypeError, ValueError):
        return False


def reproduce(run_dir: str | Path, out_dir: str | Path | None = None, progress: bool = False,
              until_iteration: int | None = None) -> Verdict:
    """Recompute the run in ``run_dir`` into ``out_dir`` (default: a new temporary directory), as
    far as the stored run got (or its first ``until_iteration`` outer iterations: a spot check),
    and compare their metrics."""
    from goalgan_core.experiment import run_experiment

    store = RunStore(run_dir)
    cfg = store.read_config()
    stored = store.read_metrics()
    last = int(stored["outer_iteration"].max()) if len(stored) else 0
    if until_iteration is not None:
        last = min(last, until_iteration)
        stored = stored[stored["outer_iteration"] <= last]
    out = Path(out_dir) if out_dir is not None else Path(tempfile.mkdtemp(prefix="goalgan-reproduce-")) / "run"
    recomputed = run_experiment(cfg, out, until_iteration=last, progress=progress)
    first, columns = compare_metrics(stored, recomputed)
    return Verdict(last, first, columns, out, store.read_manifest().get("machine"), machine())


def shipped_runs(results: str | Path) -> list[Path]:
    """Every run directory of a results tree (a ``config.json`` and metrics), cheapest first:
    by the measured seconds of one outer iteration."""
    runs = []
    for config in sorted(Path(results).rglob("config.json")):
        metrics = RunStore(config.parent).read_metrics()
        if len(metrics) and "wall_time_s" in metrics:
            last = metrics.iloc[-1]
            runs.append((float(last["wall_time_s"]) / max(1, int(last["outer_iteration"])), config.parent))
    return [path for _, path in sorted(runs)]
