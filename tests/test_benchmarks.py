"""Every benchmark imports and runs at its ``--quick`` size, and leaves the checkout as it was.

A rename in the library reaches the benchmarks only when someone runs them, so without this a
broken import (``make bench`` crashing on a renamed factory) goes unseen. The quick sizes check
that the code runs; their timings mean nothing and are not written.
"""

import importlib.util
import subprocess
import sys

import pytest

from goalgan_core.study.figures import repo_root

BENCHMARKS = sorted(p.name for p in (repo_root() / "benchmarks").glob("*.py"))


def test_the_benchmarks_directory_is_what_this_test_covers():
    assert {"run.py", "sweep.py", "ant.py", "ant_iteration.py", "numerics.py"} <= set(BENCHMARKS)


def _tracked_state():
    out = subprocess.run(["git", "status", "--porcelain", "--", "benchmarks"], cwd=repo_root(), capture_output=True,
                         text=True, check=True)
    return out.stdout


@pytest.mark.slow
@pytest.mark.parametrize("name", BENCHMARKS)
def test_a_benchmark_imports_and_runs_at_its_quick_size(name):
    path = repo_root() / "benchmarks" / name
    spec = importlib.util.spec_from_file_location(f"benchmark_{path.stem}", path)
    spec.loader.exec_module(importlib.util.module_from_spec(spec))  # imports resolve (the main guard keeps it idle)
    before = _tracked_state()
    proc = subprocess.run([sys.executable, str(path), "--quick"], cwd=repo_root(), capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert _tracked_state() == before  # --quick writes no result file
