"""Rewrite the docs' benchmark tables (docs/performance.md, docs/ant.md) from the JSONs beside this file
(``goalgan_core.study.benchmark_tables``): run it after a benchmark has written its JSON
(``make bench`` does). Run: ``python benchmarks/tables.py``.
"""

from pathlib import Path

from goalgan_core.study.benchmark_tables import update

if __name__ == "__main__":
    here = Path(__file__).resolve().parent
    changed = update(here.parent / "docs", here)
    print(f"docs: {', '.join(changed)} rewritten from the benchmark JSONs" if changed
          else "docs: every benchmark table already matches its JSON")
