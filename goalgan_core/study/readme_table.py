"""The README's results table, generated from the committed SUMMARY.csv of each scale
(``paper_figures/SUMMARY.csv``, ``paper_figures/paper/SUMMARY.csv``), so that it cannot go stale:
``goalgan figures`` rewrites it between its two marker lines whenever it writes those reports, and
a test holds the README to what the committed tables give.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

BEGIN = "<!-- results: generated from paper_figures/SUMMARY.csv and paper_figures/paper/SUMMARY.csv -->"
END = "<!-- end of results -->"

ROWS: tuple[tuple[str, str, str], ...] = (
    *((f"point-nd-{d}", "quick", f"N-dim point mass, N = {d}") for d in range(2, 7)),
    ("point-maze", "quick", "U-maze (point mass)"),
    ("multi-path-maze", "quick", "multi-path maze"),
    ("multi-path-maze", "paper", "multi-path maze"),
    ("ant-maze", "quick", "Ant Maze"),
    ("ant-maze", "paper", "Ant Maze"),
    ("free-ant", "quick", "Free Ant"),
    ("free-ant", "paper", "Free Ant"),
)
"""(task, scale, name) of each row: every task of the paper's Goal GAN against uniform sampling."""

METHODS = ("goal-gan", "uniform")


def report_path(figures_root: Path, scale: str, name: str) -> Path:
    """A report of a scale: the default scale's in ``figures_root``, another's in its folder."""
    return Path(figures_root) / (name if scale == "quick" else f"{scale}/{name}")


def summary_path(figures_root: Path, scale: str) -> Path:
    return report_path(figures_root, scale, "SUMMARY.csv")


def _cell(rows: pd.DataFrame) -> str:
    if rows.empty:
        return "no finished run"
    row = rows.iloc[0]
    seeds = len(str(row["per seed"]).split(","))
    return f"{float(row['coverage (mean)']):.2f} ({seeds} seed{'s' if seeds > 1 else ''})"


def table(figures_root: Path) -> str:
    """The markdown table: per task and scale, the mean final coverage of Goal GAN and of uniform
    sampling (code profile) over their finished seeds, and the outer iterations."""
    summaries = {}
    for scale in {scale for _, scale, _ in ROWS}:
        path = summary_path(figures_root, scale)
        frame = pd.read_csv(path, dtype=str, keep_default_na=False) if path.exists() else pd.DataFrame()
        summaries[scale] = frame[frame["profile"] == "code"] if len(frame) else frame
    lines = ["| task | scale | outer iterations | Goal GAN | uniform sampling |", "| --- | --- | --- | --- | --- |"]
    for task, scale, name in ROWS:
        frame = summaries[scale]
        cells = [frame[(frame["task"] == task) & (frame["method"] == m)] if len(frame) else pd.DataFrame()
                 for m in METHODS]
        iterations = next((c.iloc[0]["outer iterations"] for c in cells if not c.empty), "-")
        lines.append(f"| {name} | {scale} | {iterations} | {_cell(cells[0])} | {_cell(cells[1])} |")
    return "\n".join(lines)


def update(readme: Path, figures_root: Path) -> bool:
    """Rewrite the README's table between ``BEGIN`` and ``END`` from the summaries; True where the
    README changed. A README without the markers is left alone."""
    text = Path(readme).read_text()
    if BEGIN not in text or END not in text:
        return False
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    new = f"{head}{BEGIN}\n{table(figures_root)}\n{END}{tail}"
    if new == text:
        return False
    from goalgan_core.results import atomic_write_bytes

    atomic_write_bytes(Path(readme), new.encode())
    return True
