"""Rewrite docs/performance.md's tables from the benchmark JSONs beside this file
(``goalgan_core.study.benchmark_tables``): run it after a benchmark has written its JSON
(``make bench`` does). Run: ``python benchmarks/tables.py``.
"""

from pathlib import Path

from goalgan_core.study.benchmark_tables import update

if __name__ == "__main__":
    here = Path(__file__).resolve().parent
    changed = update(here.parent / "docs" / "performance.md", here)
    print("docs/performance.md: tables rewritten from the benchmark JSONs" if changed
          else "docs/performance.md: its tables already match the benchmark JSONs")
