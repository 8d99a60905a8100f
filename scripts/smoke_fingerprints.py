"""Fingerprints of a fixed set of smoke runs, to show that a refactor leaves results bit-identical.

Runs every built-in method on the 2-dim point mass at the smoke scale (code profile, seed 0), and
Goal GAN on the point maze, the multi-path maze and the Ant Maze, each into a temporary
directory, and prints one line per run: the SHA-256 of its metrics (every column but the
wall-clock ones, as CSV) and of its final policy's weights. Run it on two revisions and compare::

    python scripts/smoke_fingerprints.py > after.txt
    PYTHONPATH=<checkout of the other revision> python scripts/smoke_fingerprints.py > before.txt
    diff before.txt after.txt

A method the other revision lacks is skipped there (its line says so).
"""

from __future__ import annotations

import hashlib
import sys
import tempfile
from pathlib import Path

import goalgan_core  # noqa: F401  (the numerics pin before numpy loads)
import torch

from goalgan_core import build_config, run_experiment
from goalgan_core.config import METHODS
from goalgan_core.results import TIMING_COLUMNS as WALL_CLOCK  # what measures the machine, not the run
from goalgan_core.results import RunStore

RUNS = [("point-nd", m) for m in METHODS] + [("point-maze", "goal-gan"), ("multi-path-maze", "goal-gan"),
                                             ("ant-maze", "goal-gan")]


def fingerprint(env: str, method: str, root: Path) -> str:
    cfg = build_config(env, method, seed=0, scale="smoke", profile="code", dim=2 if env == "point-nd" else None)
    out = root / f"{env}_{method}"
    run_experiment(cfg, out)
    metrics = RunStore(out).read_metrics()
    metrics = metrics.drop(columns=[c for c in metrics if c in WALL_CLOCK])
    weights = torch.load(out / "policy.pt", weights_only=False)["weights"]
    policy = hashlib.sha256(b"".join(weights[k].numpy().tobytes() for k in sorted(weights))).hexdigest()[:16]
    return f"{hashlib.sha256(metrics.to_csv(index=False).encode()).hexdigest()[:16]} {policy}"


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for env, method in RUNS:
            try:
                line = fingerprint(env, method, Path(tmp))
            except Exception as err:  # a method this revision does not know
                line = f"not run here ({type(err).__name__})"
            print(f"{env:16s} {method:22s} {line}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
