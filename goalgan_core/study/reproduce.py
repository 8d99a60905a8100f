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

from goalgan_core import numerics
from goalgan_core.config import without_route
from goalgan_core.errors import GoalGANError
from goalgan_core.results import RunStore, machine
from goalgan_core.study.canonical import STAGING

MACHINE_COLUMNS = ("wall_time_s",)
"""Metrics that measure the machine, not the run."""


class Verdict(NamedTuple):
    iterations: int  # outer iterations compared (0..iterations)
    first_difference: int | None  # the first outer iteration whose metrics differ, None: identical
    columns: tuple[str, ...]  # the metrics that differ there
    out_dir: Path
    stored_machine: dict | None = None  # results.machine() of the stored run (None: not recorded)
    this_machine: dict | None = None
    stored_numerics: dict | None = None  # numerics.settings() of the stored run (None: native, not recorded)
    this_numerics: dict | None = None
    spread: Spread | None = None  # the recomputed coverage against the stored seeds of the same config
    resumed_from: int | None = None  # the first outer iteration stored on another machine or pin (config.json's resumed)

    @property
    def same_numerics(self) -> bool:
        return numerics.same(self.stored_numerics, self.this_numerics)

    def how_to_recompute(self) -> str:
        """Where a stored run's own numerics can be had again: a native run only on the CPU kind it
        recorded, with the pin off; a run of an earlier pin by recomputing it under today's
        (``goalgan grid canonical`` for the archive's runs)."""
        if (self.stored_numerics or {}).get("mode") == "pinned":
            return "recompute it under today's pin to replace it (goalgan grid canonical for the archive's runs)"
        kind = (self.stored_machine or {}).get("cpu_kind") or (self.stored_machine or {}).get("cpu") or "its CPU"
        return f"its bits come back only with GOALGAN_NUMERICS=native on the CPU kind it recorded ({kind})"

    def __str__(self) -> str:
        if self.same_numerics:
            head = f"same numerics ({numerics.describe(self.this_numerics)})"
        else:
            head = (f"other numerics (stored {numerics.describe(self.stored_numerics)}, "
                    f"recomputed {numerics.describe(self.this_numerics)}: the bits are not expected to match; "
                    f"{self.how_to_recompute()})")
        if self.resumed_from is not None:
            head += (f"; the stored run went on on another machine or pin from outer iteration {self.resumed_from} "
                     "(config.json's resumed): past it the bits match only where that machine kept the run's pin on a CPU kind "
                     "the reference runs hold on (docs/figures.md)")
        if self.first_difference is None:
            return f"{head}; identical: the metrics of outer iterations 0-{self.iterations} match bit for bit"
        text = (f"{head}; differs from outer iteration {self.first_difference} on (of 0-{self.iterations}): "
                f"{', '.join(self.columns[:6])}{' ...' if len(self.columns) > 6 else ''}")
        if self.spread is not None:
            text += f"; {self.spread}"
        if self.stored_machine is None:
            return text + "; the stored run does not record its machine (another CPU can cause this)"
        if self.stored_machine != self.this_machine:
            return text + f"; stored on {_describe(self.stored_machine)}, recomputed on {_describe(self.this_machine)}"
        return text + "; on the same kind of machine"


class Spread(NamedTuple):
    """Whether a recomputed coverage curve lies within the range of the stored seeds of its
    config (same config but the seed) at every compared outer iteration."""
    seeds: int  # stored seeds of the config, the recomputed run's own included
    inside: int  # compared iterations whose recomputed coverage lies in [min, max] of those seeds
    iterations: int

    def __str__(self) -> str:
        if self.seeds < 2:
            return "no other stored seed of this config to compare its spread with"
        return (f"recomputed coverage within the range of the {self.seeds} stored seeds of this config at "
                f"{self.inside} of {self.iterations} outer iterations")


def coverage_spread(run_dir: Path, recomputed: pd.DataFrame) -> Spread:
    """The recomputed coverage against the stored runs beside ``run_dir`` (``seed_*`` siblings)
    whose config differs only in the seed and the route keys."""
    cfg = without_route(RunStore(run_dir).read_config().to_dict())
    curves = []
    for sibling in sorted(run_dir.parent.glob("seed_*")):
        try:
            other = RunStore(sibling)
            other_cfg = without_route(other.read_config().to_dict())
        except GoalGANError:  # not a readable run: not part of the spread
            continue
        other_cfg["run"]["seed"] = cfg["run"]["seed"]
        if other_cfg == cfg:
            curves.append(other.read_metrics().set_index("outer_iteration")["coverage"])
    table = pd.concat(curves, axis=1) if curves else pd.DataFrame()
    mine = recomputed.set_index("outer_iteration")["coverage"]
    inside = sum(bool(table.loc[i].min() <= c <= table.loc[i].max()) for i, c in mine.items() if i in table.index)
    return Spread(len(curves), inside, len(mine))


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
    if first is None:
        first, columns = compare_policies(Path(run_dir), out, last)
    manifest = store.read_manifest()
    spread = coverage_spread(Path(run_dir), recomputed) if first is not None else None
    resumed = [r.get("from_outer_iteration") for r in manifest.get("resumed", [])]
    return Verdict(last, first, columns, out, manifest.get("machine"), machine(), manifest.get("numerics"),
                   numerics.settings(), spread, resumed[0] if resumed else None)


def compare_policies(stored_dir: Path, recomputed_dir: Path, iteration: int) -> tuple[int | None, tuple[str, ...]]:
    """Where the metrics match, the policies' weights too: those of the stored run's latest
    checkpoint, if it is the iteration compared (a spot check stops earlier than the run)."""
    import torch

    if not (stored_dir / "policy.pt").exists() or not (recomputed_dir / "policy.pt").exists():
        return None, ()
    a = torch.load(stored_dir / "policy.pt", weights_only=False)
    if int(a.get("iteration", -1)) != iteration:
        return None, ()
    b = torch.load(recomputed_dir / "policy.pt", weights_only=False)
    differ = tuple(k for k in a["weights"] if not torch.equal(a["weights"][k], b["weights"][k]))
    return (iteration, tuple(f"policy {k}" for k in differ)) if differ else (None, ())


REFERENCE = "reference"
"""The reference runs under a results tree: smoke-scale Goal GAN on the point maze and the Ant
Maze, computed with the numerics pin, which every machine recomputes (``goalgan reproduce
--reference``) to show that the pin gives the same bits on its CPU kind (docs/figures.md)."""


def reference_runs(results: str | Path) -> list[Path]:
    return sorted(p.parent for p in (Path(results) / REFERENCE).rglob("config.json"))


def shipped_runs(results: str | Path, method: str | None = None) -> list[Path]:
    """Every run directory of a results tree (a ``config.json`` and metrics), cheapest first:
    by the measured seconds of one outer iteration; ``method``: only that method's runs (the
    spot check takes Goal GAN's, which reach every kernel: GAN, TRPO, policy)."""
    runs = []
    for config in sorted(Path(results).rglob("config.json")):
        if config.relative_to(results).parts[0] in (REFERENCE, STAGING):
            continue
        if method is not None and RunStore(config.parent).read_config().run.method != method:
            continue
        metrics = RunStore(config.parent).read_metrics()
        if len(metrics) and "wall_time_s" in metrics:
            last = metrics.iloc[-1]
            runs.append((float(last["wall_time_s"]) / max(1, int(last["outer_iteration"])), config.parent))
    return [path for _, path in sorted(runs)]
