"""The reproduction report: every row of the paper's acceptance table (docs/figures.md) next to our
measured value, per hyperparameter profile.

The paper's numbers live in ``goalgan_core/data/paper_targets.csv`` (our own file: numbers only,
each row naming the figure and iteration it was read from). Our values come from whatever runs
the results tree holds for a scale; a row whose runs do not exist says so instead of a number.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from goalgan_core.stats import mean_and_interval

def paper_targets() -> pd.DataFrame:
    """The acceptance table as a DataFrame (one row per check and dimension)."""
    with resources.files("goalgan_core").joinpath("data/paper_targets.csv").open() as handle:
        return pd.read_csv(handle, dtype={"iteration": str, "target": str, "dim": "Int64"})


def paper_curves() -> pd.DataFrame:
    """The paper's mean learning curves (Ant tasks), digitised: env, panel, method, iteration, coverage."""
    with resources.files("goalgan_core").joinpath("data/paper_curves.csv").open() as handle:
        return pd.read_csv(handle)


def scan_runs(results: Path, scale: str, profile: str) -> pd.DataFrame:
    """Metrics of every finished run stored under ``<results>/<scale>/<profile>/`` with task, env,
    dim, method and seed columns (``results_tree.load_runs``)."""
    from goalgan_core.results_tree import load_runs

    metrics = load_runs(results, scale, profile, finished_only=True)
    return metrics.drop(columns=["scale", "profile", "finished", "run_dir"]) if not metrics.empty else metrics


def _measure(metrics: pd.DataFrame, row: pd.Series) -> tuple[str, float | None]:
    """Our value for one target row: text for the table and the mean (None if not measurable)."""
    if row["method"] == "ordering" or pd.isna(row["target"]):
        return "not computed by the report (compare the curves in fig02)", None
    if metrics.empty:
        return "no runs", None
    sub = metrics[metrics["env"] == row["env"]]
    if row["method"] != "all":  # 'all': every method's runs (initial coverage)
        sub = sub[sub["method"] == row["method"]]
    if pd.notna(row["dim"]):
        sub = sub[sub["dim"] == int(row["dim"])]
    if sub.empty:
        return "no runs", None
    if row["check"] == "M1":  # every seed reaches coverage 1.0 at some iteration
        best = sub.groupby("seed")["coverage"].max()
        return f"max coverage per seed: {', '.join(f'{v:.2f}' for v in best)}", float(best.min())
    if "|" in str(row["iteration"]):  # single-seed snapshots: the first seed at each iteration
        run = sub[sub["seed"] == sub["seed"].min()]
        parts = []
        for wanted in (int(i) for i in str(row["iteration"]).split("|")):
            at = run[run["outer_iteration"] <= wanted]
            it = int(at["outer_iteration"].max())
            parts.append(f"{float(at.loc[at['outer_iteration'].idxmax(), 'coverage']):.2f}"
                         + ("" if it == wanted else f" (iter {it})"))
        return f"seed {int(run['seed'].iloc[0])}: " + " / ".join(parts), None
    wanted = int(row["iteration"])
    finals = []
    for _, run in sub.groupby("seed"):
        run = run[run["outer_iteration"] <= wanted]
        finals.append((int(run["outer_iteration"].max()), float(run.loc[run["outer_iteration"].idxmax(), "coverage"])))
    at = min(i for i, _ in finals)
    values = np.array([c for _, c in finals])
    where = "" if at == wanted else f" at iter {at}"
    mean, interval = mean_and_interval(values, 2)
    if interval is None:
        return f"{mean:.2f} (seed {int(sub['seed'].iloc[0])}{where})", mean
    return f"{mean:.2f} {interval} ({len(values)} seeds{where})", mean


def reproduction_markdown(results: Path, scale: str, profiles: Sequence[str] = ("supplement", "code")) -> str:
    """The report: one line per target, our value per profile, and whether it is within tolerance."""
    targets = paper_targets()
    runs = {p: scan_runs(results, scale, p) for p in profiles}
    head = " | ".join(f"ours, {p} profile | ok?" for p in profiles)
    lines = [f"# Reproduction report ({scale} scale)", "",
             "Generated from the runs in the results tree. Paper numbers: `goalgan_core/data/paper_targets.csv` "
             "(read off the paper's figures, see its `source` column). Ours: mean over seeds [95% percentile "
             "bootstrap CI, 2000 resamples; one seed: its value] at the paper's iteration, or at the last "
             "iteration the runs reached (marked). 'ok?' = within the tolerance of the target; a shorter budget "
             "than the paper's is the usual reason for 'no'.", "",
             f"| check | env | method | N | iteration | paper | tol | {head} |",
             "| --- | --- | --- | --- | --- | --- | --- |" + " --- | --- |" * len(profiles)]
    for _, row in targets.iterrows():
        cells = []
        simple = row["check"] != "M1" and "|" not in str(row["iteration"])
        for p in profiles:
            text, mean = _measure(runs[p], row)
            ok = "-"
            if mean is not None and simple and pd.notna(row["tolerance"]):
                ok = "yes" if abs(mean - float(row["target"])) <= float(row["tolerance"]) else "no"
            elif mean is not None and row["check"] == "M1":
                ok = "yes" if mean >= 1.0 else "no"
            cells += [text, ok]
        dim = "" if pd.isna(row["dim"]) else str(int(row["dim"]))
        iteration = row["iteration"] if isinstance(row["iteration"], str) else ""
        target = row["target"] if isinstance(row["target"], str) else row["what"]
        tol = "" if pd.isna(row["tolerance"]) else f"{float(row['tolerance']):.2f}"
        head_cells = [row["check"], row["env"], row["method"], dim, iteration.replace("|", " / "),
                      str(target).replace("|", " / "), tol]  # a bare '|' would split the cell
        lines.append("| " + " | ".join(head_cells + cells) + " |")
    return "\n".join(lines) + "\n"


def merge_reports(old: str, new: str) -> str:
    """Table rows of ``new`` that found no runs ('no runs' in every measurement cell) replaced by
    the row with the same key (first column, and N) from ``old`` where that one holds a
    measurement: a partial results tree (e.g. ``goalgan figures --only``) updates the rows it has
    runs for and keeps the others' earlier values."""
    def split(line: str) -> list[str]:
        return [c.strip() for c in line.strip().strip("|").split("|")]

    def key(line: str) -> tuple[str, ...]:
        return tuple(split(line)[0:4:3])  # check and N

    def measured(line: str) -> list[str]:
        return split(line)[7::2]

    header = next((line for line in new.splitlines() if line.startswith("| check")), "")
    # rows of another width are malformed (an old report's bare '|' split a cell): never carried
    previous = {key(line): line for line in old.splitlines() if line.startswith("| ") and "---" not in line
                and len(split(line)) == len(split(header))
                and any(c != "no runs" and not c.startswith("not ") for c in measured(line))}
    out, carried = [], 0
    for line in new.splitlines():
        if line.startswith("| ") and "---" not in line and "no runs" in line:
            cells = measured(line)
            if cells and all(c == "no runs" for c in cells) and key(line) in previous:
                line, carried = previous[key(line)], carried + 1
        out.append(line)
    if carried:
        at = next(i for i, line in enumerate(out) if line.startswith("| check"))
        out.insert(at, f"{carried} rows whose runs are not in the results tree of this run were carried over "
                       "unchanged from the previous report (a partial `goalgan figures --only` run).\n")
    return "\n".join(out) + "\n"
