"""The docs' generated tables: docs/results.md's from the committed reports
(``paper_figures/SUMMARY.csv``, ``paper_figures/paper/SUMMARY.csv``, and
``paper_figures/RECOMPUTED.csv``: the canonical recompute's record of what it moved,
``canonical.MOVED``, as the last redraw found it), docs/ant.md's tables of the Ant seeds and
costs (``paper_figures/ANT_SEEDS.csv``, ``paper_figures/paper/ANT_SEEDS.csv``,
``paper_figures/ANT_COSTS.csv``), and docs/fidelity.md's table of how each ablation's runs were
computed (from ``results/ablations/``), so that the numbers in the docs are the archive's:
``goalgan figures`` rewrites each table between its marker lines whenever it writes the
reports, and a test holds the docs to what the committed files give.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

import pandas as pd

from goalgan_core.methods import BEYOND_METHODS, BEYOND_VARIANTS
from goalgan_core.study.readme_table import report_path, summary_path

PAPER_METHODS = ("goal-gan", "gan-fit-all", "goal-gan-true-label", "goal-gan-progress", "uniform", "uniform-l2",
                 "oracle", "oracle-feasible", "sagg-riac", "self-play")
"""The paper's methods (Goal GAN, its ablations and the baselines), in the order the rows list them."""

POINT_MASS = ("point-maze", "multi-path-maze", *(f"point-nd-{d}" for d in range(2, 7)))
ANT = ("free-ant", "ant-maze")
TEACHERS = ("goal-gan", *BEYOND_METHODS, *BEYOND_VARIANTS, "uniform")


def begin(name: str, by: str = "goalgan figures") -> str:
    return f"<!-- generated table: {name} ({by} rewrites it; do not edit) -->"


def end(name: str) -> str:
    return f"<!-- end of table: {name} -->"


def _summary(figures_root: Path, scale: str) -> pd.DataFrame:
    path = summary_path(figures_root, scale)
    if not path.exists():
        return pd.DataFrame(columns=["profile", "task", "method"])
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    return frame[frame["profile"] == "code"]


def _seeds(row: pd.Series) -> int:
    return len([p for p in str(row["per seed"]).split(",") if p.strip()])


def run_rows(summary: pd.DataFrame, tasks: Sequence[str], methods: Sequence[str]) -> str:
    """One row per (task, method) with finished runs: iterations, mean, interval, each seed,
    numerics and config (SUMMARY's columns)."""
    lines = ["| task | method | outer iterations | final coverage (mean) | interval | per seed | numerics | config |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for task in tasks:
        for method in methods:
            rows = summary[(summary["task"] == task) & (summary["method"] == method)]
            for _, r in rows.iterrows():
                lines.append(f"| {task} | {method} | {r['outer iterations']} | {r['coverage (mean)']} | "
                             f"{r['interval']} | {r['per seed']} | {r.get('numerics', '') or '-'} | "
                             f"{r.get('config', '') or '-'} |")
    return "\n".join(lines) if len(lines) > 2 else "(no finished runs)"


def teacher_pivot(summary: pd.DataFrame) -> str:
    """Method x task: the mean final coverage over the finished seeds (their count in brackets),
    marked † where some of the cell's runs were computed with an older config than today's code
    builds (SUMMARY's config column), with a line saying so under the table."""
    tasks = [t for t in POINT_MASS if (summary["task"] == t).any()]
    lines = ["| method | " + " | ".join(tasks) + " |", "| --- |" + " --- |" * len(tasks)]
    older = False
    for method in TEACHERS:
        cells = []
        for task in tasks:
            rows = summary[(summary["task"] == task) & (summary["method"] == method)]
            if not len(rows):
                cells.append("-")
                continue
            row = rows.iloc[0]
            mark = "" if row.get("config", "today's") in ("today's", "-", "") else " †"
            older |= bool(mark)
            cells.append(f"{float(row['coverage (mean)']):.2f} ({_seeds(row)}){mark}")
        if any(c != "-" for c in cells):
            lines.append(f"| {method} | " + " | ".join(cells) + " |")
    if older:
        lines += ["", "† some of the cell's runs were computed with an older config (earlier defaults or TRPO "
                  "route) than today's code builds; SUMMARY.md's config column names the keys, and the canonical "
                  "recompute replaces those runs."]
    return "\n".join(lines)


def moved_table(moved: pd.DataFrame) -> str:
    """Per (scale, task, method) recomputed: the seeds recomputed, how the stored runs had been
    computed (numerics, route, and the defaults today's code has changed since), the mean final coverage stored and recomputed over those seeds, the change, the
    largest change of one seed, and the recomputed seeds' range (the seeds' own spread)."""
    if moved.empty:
        return "(no run recomputed yet)"
    lines = ["| scale | task | method | seeds | stored as | final coverage: stored -> recomputed | change | "
             "largest seed change | recomputed seeds' range | last-10 mean change |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (scale, task, method), g in moved.groupby(["scale", "task", "method"], sort=True):
        change = g["recomputed_final"] - g["stored_final"]
        largest = change.iloc[change.abs().to_numpy().argmax()]
        defaults = g["stored_defaults"] if "stored_defaults" in g else [""] * len(g)
        stored_as = "; ".join(sorted({f"{n}, {r}" + (f", older {d.replace(' ', ', ')}" if d else "")
                                      for n, r, d in zip(g["stored_numerics"], g["stored_route"], defaults)}))
        lines.append(f"| {scale} | {task} | {method} | {', '.join(str(s) for s in sorted(g['seed']))} | {stored_as} | "
                     f"{g['stored_final'].mean():.3f} -> {g['recomputed_final'].mean():.3f} | {change.mean():+.3f} | "
                     f"{largest:+.3f} | {g['recomputed_final'].min():.2f}-{g['recomputed_final'].max():.2f} | "
                     f"{(g['recomputed_last10'] - g['stored_last10']).mean():+.3f} |")
    return "\n".join(lines)


def ablation_rows(ablations: Path) -> str:
    """One row per ablation and scale of an ablations tree
    (``<ablation>/<scale>/<profile>/<task>/<method>/seed_N``): its tasks, methods, runs and seeds,
    and the numerics and TRPO route its runs were computed with (``results_tree.numerics_of``,
    ``route_of``). The ablations are not part of the canonical recompute, so a reader of
    docs/fidelity.md needs to know which computation each quoted number is."""
    from goalgan_core.results import RunStore
    from goalgan_core.study.results_tree import numerics_of, route_of

    groups: dict[tuple[str, str], list[tuple[str, str, int, str, str]]] = {}
    for config in sorted(Path(ablations).glob("*/*/*/*/*/seed_*/config.json")):
        run = config.parent
        method, task, _profile, scale, ablation = (run.parents[i].name for i in range(5))
        manifest = RunStore(run).read_manifest()
        groups.setdefault((ablation, scale), []).append(
            (task, method, int(run.name.removeprefix("seed_")), numerics_of(manifest), route_of(manifest)))
    if not groups:
        return "(no ablation runs)"
    lines = ["| ablation | scale | tasks | methods | runs | seeds | numerics | TRPO route |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (ablation, scale), runs in sorted(groups.items()):
        cells = [", ".join(str(v) for v in sorted({r[i] for r in runs})) for i in range(5)]
        lines.append(f"| {ablation} | {scale} | {cells[0]} | {cells[1]} | {len(runs)} | {cells[2]} | {cells[3]} | "
                     f"{cells[4]} |")
    return "\n".join(lines)


def tables(figures_root: Path) -> dict[str, str]:
    """Each generated table of docs/results.md by name."""
    quick, paper = _summary(figures_root, "quick"), _summary(figures_root, "paper")
    moved_path = Path(figures_root) / "RECOMPUTED.csv"
    moved = pd.read_csv(moved_path, keep_default_na=False) if moved_path.exists() else pd.DataFrame()
    return {
        "point-mass": run_rows(quick, POINT_MASS, PAPER_METHODS),
        "ant-quick": run_rows(quick, ANT, (*PAPER_METHODS, *BEYOND_METHODS)),
        "paper-budget": run_rows(paper, (*ANT, "multi-path-maze"), PAPER_METHODS),
        "teachers": teacher_pivot(quick),
        "moved": moved_table(moved),
    }


def rewrite(path: Path, blocks: dict[str, str], write: Callable[[Path, bytes], None] | None = None,
            by: str = "goalgan figures") -> bool:
    """Rewrite each named block of ``path`` between its markers (``begin(name, by)``, ``end``);
    True where the file changed. A block whose markers the file lacks is left out."""
    text = old = Path(path).read_text()
    for name, body in blocks.items():
        if begin(name, by) not in text or end(name) not in text:
            continue
        head, rest = text.split(begin(name, by), 1)
        _, tail = rest.split(end(name), 1)
        text = f"{head}{begin(name, by)}\n{body}\n{end(name)}{tail}"
    if text == old:
        return False
    if write is None:
        from goalgan_core.results import atomic_write_bytes as write
    write(Path(path), text.encode())
    return True


def update(doc: Path, figures_root: Path) -> bool:
    return rewrite(doc, tables(figures_root))


def _ant_seeds(figures_root: Path, scale: str) -> pd.DataFrame:
    """The scale's ``ANT_SEEDS.csv`` as text cells; empty where the report is not written."""
    path = report_path(figures_root, scale, "ANT_SEEDS.csv")
    return pd.read_csv(path, dtype=str, keep_default_na=False) if path.exists() else pd.DataFrame()


def ant_seed_rows(figures_root: Path, scale: str = "paper") -> str:
    """docs/ant.md's tables of the Ant runs from the scale's ``ANT_SEEDS.csv``
    (``reports.ant_seed_table``): at the paper scale one row per finished seed against the
    paper's curve; at the quick scale, where every method has seeds 0-1 on both tasks, a method
    a row and a task's seed a column (numerics per run are in docs/results.md's ant-quick table)."""
    table = _ant_seeds(figures_root, scale)
    if table.empty:
        return f"(no finished {scale}-scale Ant run)"
    if scale == "quick":
        at = next(c for c in table.columns if c.startswith("coverage at"))
        table["cell"] = table[at] + ", last 10 " + table["last 10"]
        table["column"] = table["task"] + " seed " + table["seed"]
        wide = table.pivot(index="method", columns="column", values="cell").fillna("-")
        wide = wide.reindex(list(dict.fromkeys(table["method"])))
        wide = wide[sorted(wide.columns, key=lambda c: (c.split()[0] != "ant-maze", c))].reset_index()
        wide.columns.name = None
        wide = wide.rename(columns={"method": f"method ({at})"})
        table = wide
    lines = ["| " + " | ".join(table.columns) + " |", "|" + " --- |" * len(table.columns)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in table.itertuples(index=False)])


def ant_offset_rows(figures_root: Path) -> str:
    """docs/fidelity.md's table of how far each method's paper-budget Ant seeds lie from the
    paper's mean curve: per task and method, the signed offset of each finished seed ('above' of
    ``reports.ant_seed_table``: our curve minus the paper's, iterations 10 to the run's last), their
    mean and their spread, so the prose that reads the offset never quotes a number by hand."""
    table = _ant_seeds(figures_root, "paper")
    table = table[table["above"] != "-"] if len(table) else table
    if table.empty:
        return "(no finished paper-budget Ant run)"
    lines = ["| task | method | seeds | above, per seed | mean | spread |", "| --- | --- | --- | --- | --- | --- |"]
    for (task, method), rows in table.groupby(["task", "method"], sort=False):
        above = rows["above"].astype(float)
        lines.append(f"| {task} | {method} | {', '.join(rows['seed'])} | {', '.join(rows['above'])} | "
                     f"{above.mean():+.3f} | {f'{above.max() - above.min():.3f}' if len(rows) > 1 else '-'} |")
    return "\n".join(lines)


def ant_cost_rows(figures_root: Path) -> str:
    """docs/ant.md's table of what each method's quick Ant outer iteration costs:
    ``paper_figures/ANT_COSTS.csv`` (``costs.method_costs``) as ``goalgan costs`` prints it."""
    from goalgan_core.study.costs import markdown

    path = Path(figures_root) / "ANT_COSTS.csv"
    table = pd.read_csv(path) if path.exists() else pd.DataFrame()
    return markdown(table) if len(table) else "(no quick-scale Ant run)"


def ant_tables(figures_root: Path) -> dict[str, str]:
    return {"ant-quick-seeds": ant_seed_rows(figures_root, "quick"),
            "ant-paper-seeds": ant_seed_rows(figures_root, "paper"),
            "ant-costs": ant_cost_rows(figures_root)}


def update_ant(doc: Path, figures_root: Path) -> bool:
    return rewrite(doc, ant_tables(figures_root))


def update_fidelity(doc: Path, ablations: Path, figures_root: Path) -> bool:
    blocks = {"ant-paper-offsets": ant_offset_rows(figures_root)}
    if Path(ablations).is_dir():
        blocks["ablations"] = ablation_rows(ablations)
    return rewrite(doc, blocks)
