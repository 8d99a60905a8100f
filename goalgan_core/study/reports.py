"""The study's reports, each rendered from a table kept beside it as CSV: ``REPRODUCTION.md``
(the paper's acceptance table against ours: ``reproduction``) and ``SUMMARY.md`` (the final
coverage of every finished run per profile, then the code profile's rliable aggregates across
tasks: ``aggregate``). The figures command writes them after the notebooks (``notebook_runner``),
``goalgan study`` after its quick-look figures; the README's results table is generated from
SUMMARY.csv (``readme_table``). Beside them: ANT_SEEDS.csv (each Ant seed, at the paper scale
against the paper's curve) and, at the quick scale, ANT_COSTS.csv, whose tables docs/ant.md
shows (``results_doc``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from goalgan_core.results import atomic_write_bytes
from goalgan_core.study.results_tree import numerics_label
from goalgan_core.study.stats import BOOTSTRAP


SUMMARY_KEY = ["profile", "task", "method"]
SUMMARY_COLUMNS = ["outer iterations", "coverage (mean)", "interval", "per seed", "numerics", "config",
                   "wall time per run (s)"]


def summary_table(metrics: pd.DataFrame, profile: str) -> pd.DataFrame:
    """Final coverage per task and method of one profile's runs: mean, interval (``stats.mean_and_interval``),
    per-seed values and the mean wall time of a run (text cells, as SUMMARY.md shows them)."""
    from goalgan_core.study.stats import mean_and_interval

    rows = []
    last = metrics.loc[metrics.groupby(["task", "method", "seed"])["outer_iteration"].idxmax()]
    for (task, method), group in last.groupby(["task", "method"], sort=True):
        group = group.sort_values("seed")
        mean, interval = mean_and_interval(group["coverage"].to_numpy(), 3)
        rows.append({"profile": profile, "task": task, "method": method,
                     "outer iterations": str(int(group["outer_iteration"].min())), "coverage (mean)": f"{mean:.3f}",
                     "interval": str(interval or "- (one seed)"),
                     "per seed": ", ".join(f"{int(s)}: {c:.3f}" for s, c in zip(group["seed"], group["coverage"])),
                     "numerics": _numerics(group), "config": _config(group),
                     "wall time per run (s)": f"{group['wall_time_s'].mean():.0f}"})
    return pd.DataFrame(rows, columns=SUMMARY_KEY + SUMMARY_COLUMNS)


def _numerics(group: pd.DataFrame) -> str:
    """Which numerics the group's runs were computed with (``results_tree.numerics_of``): one label
    where all agree ('pin 2'), else each label with the seeds that have it ('pin 2: 1, 2; native: 0'),
    so a mean over seeds of mixed computations says so."""
    return _per_seed(group, numerics_label, lambda label: (label == "native", label))


def _config(group: pd.DataFrame) -> str:
    """How the group's runs' configs stand against today's code (``staleness.config_label``):
    "today's", or the keys an older run records otherwise, per seed where they differ, so a cell
    computed with earlier defaults or routes says so."""
    from goalgan_core.study.staleness import config_label

    return _per_seed(group, config_label, lambda label: (label != "today's", label))


def _per_seed(group: pd.DataFrame, label_of, order) -> str:
    if "run_dir" not in group:  # a table not read from a results tree
        return "-"
    labels = {int(seed): label_of(run) for seed, run in zip(group["seed"], group["run_dir"])}
    if len(set(labels.values())) == 1:
        return next(iter(labels.values()))
    return "; ".join(f"{label}: {', '.join(str(s) for s, l in labels.items() if l == label)}"
                     for label in sorted(set(labels.values()), key=order))


def keep_other_rows(old: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """``new`` plus the rows of ``old`` whose (profile, task, method) ``new`` lacks: a partial
    results tree (``goalgan figures --only``) adds or updates its runs' rows only. The result has
    ``new``'s columns: a column the summary no longer writes does not live on in the kept rows."""
    keys = set(map(tuple, new[SUMMARY_KEY].to_numpy()))
    kept = old[[tuple(k) not in keys for k in old[SUMMARY_KEY].to_numpy()]]
    kept = kept[[c for c in new.columns if c in kept.columns]]
    return pd.concat([new, kept], ignore_index=True).sort_values(SUMMARY_KEY).reset_index(drop=True)[new.columns]


def summary_markdown(table: pd.DataFrame, scale: str) -> str:
    """SUMMARY.md from ``summary_table`` rows: a section per profile (code first)."""
    parts = []
    for profile in sorted(table["profile"].unique(), key=lambda p: (p != "code", p)):
        rows = table[table["profile"] == profile].sort_values(["task", "method"])
        lines = [f"# Final coverage of every run ({scale} scale, {profile} profile)", "",
                 "Generated from the runs in the results tree; mean over seeds with an interval: from 5 seeds "
                 f"on a bootstrap interval ({BOOTSTRAP}), with 2-4 seeds their range. numerics: the pin the "
                 "runs were computed under ('native': before the pin, so a run recomputes bit for bit on its own "
                 "CPU kind only; docs/figures.md), per seed where they differ. config: \"today's\" where a run's "
                 "config is the one today's code builds for it, else the keys its method reads that it records "
                 "otherwise (earlier defaults or TRPO route; docs/figures.md says which grid recomputes them).", "",
                 "| task | method | " + " | ".join(SUMMARY_COLUMNS) + " |", "| --- | --- |" + " --- |" * len(SUMMARY_COLUMNS)]
        lines += ["| " + " | ".join(str(r[c]) for c in ["task", "method", *SUMMARY_COLUMNS]) + " |"
                  for _, r in rows.iterrows()]
        parts.append("\n".join(lines) + "\n")
    return "\n".join(parts or ["# No finished runs\n"])



def write_reports(results_dir: Path, scale: str, figure_dir: Path, log=print, merge: bool = False) -> None:
    """REPRODUCTION.md (the paper's acceptance table vs ours) and SUMMARY.md (the final coverage
    of every finished run at this scale, per profile, then the code profile's rliable aggregates
    across tasks: ``aggregate.aggregate_markdown``), each rendered from its table, which is
    kept beside it as CSV; at the quick scale also RECOMPUTED.csv, the canonical recompute's
    record of what it moved (``canonical.MOVED``) as this redraw found it, and ANT_COSTS.csv
    (``costs.method_costs`` of the Ant runs); at the quick and paper scales ANT_SEEDS.csv
    (``ant_seed_table``). ``merge`` (``--only``): rows whose runs are not in the results tree
    are kept from the existing tables instead of becoming 'no runs'."""
    from goalgan_core.study.aggregate import aggregate_markdown
    from goalgan_core.study.reproduction import REPORT_KEY, keep_measured, reproduction_markdown, reproduction_table, scan_runs

    runs = {profile: scan_runs(results_dir, scale, profile) for profile in ("code", "supplement")}
    report = reproduction_table(results_dir, scale, runs=runs)
    summaries = [summary_table(metrics, profile) for profile, metrics in runs.items() if not metrics.empty]
    summary = (pd.concat(summaries, ignore_index=True) if summaries
               else pd.DataFrame(columns=SUMMARY_KEY + SUMMARY_COLUMNS))
    paths = {name: figure_dir / name for name in ("REPRODUCTION.md", "REPRODUCTION.csv", "SUMMARY.md", "SUMMARY.csv")}
    if merge and paths["REPRODUCTION.csv"].exists():
        report = keep_measured(read_table(paths["REPRODUCTION.csv"]), report, REPORT_KEY)
    if merge and paths["SUMMARY.csv"].exists():
        summary = keep_other_rows(read_table(paths["SUMMARY.csv"]), summary)
    atomic_write_bytes(paths["REPRODUCTION.csv"], report.to_csv(index=False).encode())
    atomic_write_bytes(paths["REPRODUCTION.md"], reproduction_markdown(report, scale).encode())
    atomic_write_bytes(paths["SUMMARY.csv"], summary.to_csv(index=False).encode())
    aggregates = "\n" + aggregate_markdown(runs["code"]) if not runs["code"].empty else ""
    atomic_write_bytes(paths["SUMMARY.md"], (summary_markdown(summary, scale) + aggregates).encode())
    log(f"wrote {paths['REPRODUCTION.md']} and {paths['SUMMARY.md']} (tables: .csv beside them)")
    if scale in ANT_SEED_ITERATIONS:  # each Ant seed (at the paper scale against the paper's curve): docs/ant.md
        table = ant_seed_table(runs["code"], scale)
        atomic_write_bytes(figure_dir / "ANT_SEEDS.csv", table.to_csv(index=False).encode())
    if scale == "quick":  # what each method's quick Ant outer iteration costs: docs/ant.md
        from goalgan_core.study.costs import method_costs

        costs = method_costs(results_dir, scale, "code", ("ant-maze", "free-ant"))
        atomic_write_bytes(figure_dir / "ANT_COSTS.csv", costs.to_csv(index=False).encode())
    moved = Path(results_dir) / "canonical" / "moved.csv"
    if scale == "quick" and moved.exists():  # what the canonical recompute moved, as this redraw found it
        atomic_write_bytes(figure_dir / "RECOMPUTED.csv", moved.read_bytes())
    from goalgan_core.study.figures import repo_root

    figures_root = repo_root() / "paper_figures"
    if Path(figure_dir).resolve() in (figures_root.resolve(), (figures_root / "paper").resolve()):
        from goalgan_core.study.readme_table import update

        if update(repo_root() / "README.md", figures_root):
            log("README.md: its results table rewritten from the summaries")
        from goalgan_core.study import results_doc

        if results_doc.update(repo_root() / "docs" / "results.md", figures_root):
            log("docs/results.md: its tables rewritten from the summaries and RECOMPUTED.csv")
        if results_doc.update_ant(repo_root() / "docs" / "ant.md", figures_root):
            log("docs/ant.md: its tables of the Ant seeds and costs rewritten from ANT_SEEDS.csv and ANT_COSTS.csv")
        ablations = Path(results_dir) / "ablations"
        if results_doc.update_fidelity(repo_root() / "docs" / "fidelity.md", ablations, figures_root):
            log("docs/fidelity.md: its tables of the ablations' numerics and routes and of the Ant seeds' offsets "
                "rewritten from results/ablations and ANT_SEEDS.csv")


def read_table(path: Path) -> pd.DataFrame:
    """A report table as written by ``write_reports``: text cells, ``measured`` as booleans."""
    table = pd.read_csv(path, dtype=str, keep_default_na=False)
    if "measured" in table:
        table["measured"] = table["measured"] == "True"
    return table


ANT_SEED_ITERATIONS = {"quick": (0, 20, 40), "paper": (50, 150, 300)}
"""Where the Ant seed tables read each run (at the paper scale, Fig. 2's axis, with the paper's curve)."""


ANT_METHOD_ORDER = ("goal-gan", "sagg-riac", "self-play", "uniform", "uniform-l2", "oracle", "gan-fit-all",
                    "goal-gan-true-label", "goal-gan-progress")
"""The rows' order: Fig. 2's legend, then the supplement's variants."""


PANELS = ("baselines", "ablations", "variants")
"""The paper's Fig. 2 panels, in the order a method's curve is looked up (Goal GAN is in all three)."""


def ant_seed_table(metrics: pd.DataFrame, scale: str = "paper") -> pd.DataFrame:
    """Each finished Ant run of the paper's methods: its coverage at the scale's
    ``ANT_SEED_ITERATIONS`` (or the last iteration it reached, marked), the mean of its last 10
    iterations, its numerics and its config (``_config``); at the paper scale also the paper's
    mean curve of its method (Fig. 2, ``reproduction.paper_curves``) at the same iterations
    (linear between its digitised points), 'apart', the mean absolute difference from that curve
    over its points from 10 to the run's last, and 'above', the mean signed difference over the
    same points (negative: below the paper's curve), which says whether a method's seeds lie above
    the paper as Goal GAN's do or on both sides of it. With 1-3 seeds a method, a reader needs each
    seed, not only their mean."""
    from goalgan_core.study.reproduction import paper_curves

    iterations = ANT_SEED_ITERATIONS[scale]
    at_text = " / ".join(str(i) for i in iterations)
    against_paper = scale == "paper"
    columns = ["task", "method", "seed", f"coverage at {at_text}", "last 10",
               *([f"paper at {at_text}", "apart", "above"] if against_paper else []), "numerics", "config"]
    curves = paper_curves() if against_paper else None
    order = {m: i for i, m in enumerate(ANT_METHOD_ORDER)}
    ant = metrics[metrics["task"].isin(("ant-maze", "free-ant")) & metrics["method"].isin(ANT_METHOD_ORDER)] \
        if len(metrics) else metrics
    rows = []
    for (task, method, seed), rows_of_run in sorted(ant.groupby(["task", "method", "seed"]) if len(ant) else [],
                                                    key=lambda item: (item[0][0], order[item[0][1]], item[0][2])):
        run = rows_of_run.set_index("outer_iteration")["coverage"].sort_index()
        last = int(run.index.max())
        curve = _paper_curve(curves, task, method) if against_paper else None
        ours, paper = [], []
        for wanted in iterations:
            at = min(wanted, last)
            mark = "" if at == wanted else f" at {at}"
            ours.append(f"{run.loc[at]:.2f}{mark}")
            if against_paper:
                paper.append(f"{np.interp(at, curve.index, curve.to_numpy()):.2f}{mark}" if len(curve) else "-")
        row = {"task": task, "method": method, "seed": str(int(seed)), f"coverage at {at_text}": " / ".join(ours),
               "last 10": f"{run.iloc[-10:].mean():.2f}", "numerics": _numerics(rows_of_run.head(1)),
               "config": _config(rows_of_run.head(1))}
        if against_paper:
            span = curve[(curve.index >= 10) & (curve.index <= last)]
            row[f"paper at {at_text}"] = " / ".join(paper)
            difference = run.loc[span.index] - span
            row["apart"] = f"{difference.abs().mean():.3f}" if len(span) else "-"
            row["above"] = f"{difference.mean():+.3f}" if len(span) else "-"
        rows.append(row)
    return pd.DataFrame(rows, columns=columns)


def _paper_curve(curves: pd.DataFrame, task: str, method: str) -> pd.Series:
    """The paper's mean curve of a method on a task (coverage by outer iteration), from the first
    panel that draws it; empty where the paper has none."""
    for panel in PANELS:
        rows = curves[(curves["env"] == task) & (curves["panel"] == panel) & (curves["method"] == method)]
        if len(rows):
            return rows.set_index("outer_iteration")["coverage"].sort_index()
    return pd.Series(dtype=float)

