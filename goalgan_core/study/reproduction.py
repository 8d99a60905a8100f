"""The reproduction report: every row of the paper's acceptance table (docs/figures.md) next to our
measured value, per hyperparameter profile.

The paper's numbers live in ``goalgan_core/data/paper_targets.csv`` (our own file: numbers only,
each row naming the figure and iteration it was read from). Our values come from whatever runs
the results tree holds for a scale; a row whose runs do not exist says so instead of a number.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
import pandas as pd

from goalgan_core.study.stats import MIN_SEEDS_FOR_CI, REPS, mean_and_interval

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
    dim, method and seed columns and each run's ``run_dir`` (``results_tree.load_runs``; SUMMARY
    reads each run's numerics from it)."""
    from goalgan_core.study.results_tree import load_runs

    metrics = load_runs(results, scale, profile, finished_only=True)
    return metrics.drop(columns=["scale", "profile", "finished"]) if not metrics.empty else metrics


LAST = 10
"""The low-noise estimator averages each seed's coverage over this many outer iterations."""


def _last_mean(sub: pd.DataFrame, wanted: int) -> str:
    """Mean over seeds of each seed's mean coverage over its last ``LAST`` stored iterations up to
    ``wanted``: ten evaluations' worth of test rollouts per seed instead of one (the N-dim code
    profile's 50 goals x 1 rollout has a binomial standard error near 0.07 on its own)."""
    per_seed = [run[run["outer_iteration"] <= wanted].nlargest(LAST, "outer_iteration")["coverage"].mean()
                for _, run in sub.groupby("seed")]
    return f"{float(np.mean(per_seed)):.2f}"


COMPARISONS = {
    # the paper's Ant Maze order at 300 (Fig. 2): Goal GAN > SAGG-RIAC ~ self-play > uniform > uniform + L2
    # ('a', '>', 'b'): a's mean above b's; ('a', '~', 'b'): the two within the row's tolerance
    "A4": [("goal-gan", ">", "sagg-riac"), ("goal-gan", ">", "self-play"), ("sagg-riac", "~", "self-play"),
           ("sagg-riac", ">", "uniform"), ("self-play", ">", "uniform"), ("uniform", ">", "uniform-l2")],
    "A5": ("oracle", "goal-gan"),  # the oracle within the tolerance of Goal GAN up to the row's iteration
    "F4": ("self-play", "goal-gan"),
}
"""Rows that compare methods' curves: ``_compare`` computes them from the runs."""

ORDER_ALSO_AT = 150
"""A4 is judged at the row's iteration and here (half the paper's budget)."""


def _mean_curve(metrics: pd.DataFrame, method: str, values: str = "coverage") -> pd.Series:
    """Mean ``values`` (coverage, or training env steps) over seeds per outer iteration that every
    seed of the method reached."""
    table = metrics[metrics["method"] == method].pivot_table(index="outer_iteration", columns="seed", values=values)
    return table.dropna().mean(axis=1)


def _seed_curves(metrics: pd.DataFrame, method: str) -> dict[int, pd.Series]:
    """Each seed's coverage curve of a method, by outer iteration."""
    rows = metrics[metrics["method"] == method]
    return {int(s): run.set_index("outer_iteration")["coverage"].sort_index() for s, run in rows.groupby("seed")}


def _pairs_note(a: dict[int, pd.Series], b: dict[int, pd.Series], rel: str, tol: float, it: int) -> str:
    """How many (seed of a, seed of b) pairs a step holds on at ``it``, and the mean margin."""
    held, margins = 0, []
    for x in a.values():
        for y in b.values():
            xv, yv = float(x.loc[:it].iloc[-1]), float(y.loc[:it].iloc[-1])
            margins.append(xv - yv)
            held += (xv > yv) if rel == ">" else (abs(xv - yv) <= tol)
    return f"{held} of {len(margins)} seed pair{'s' if len(margins) > 1 else ''}, margin {np.mean(margins):+.2f}"


def tells_no_method_apart(task: pd.DataFrame, wanted: int, tol: float, target: float | None = None) -> bool:
    """Whether a check cannot tell the methods of its task apart at the scale its runs have, so
    that meeting it says nothing: with a ``target`` (a value row), every method's mean over its
    seeds at ``wanted`` (or the last iteration each seed reached) is within ``tol`` of it, so any
    method would meet it; without one (a comparison of two curves), every method's mean curve stays
    within ``tol`` of every other's at each iteration up to ``wanted``. Needs two methods' runs."""
    upto = task[task["outer_iteration"] <= wanted]
    methods = sorted(upto["method"].unique()) if len(upto) else []
    if len(methods) < 2:
        return False
    if target is not None:
        finals = upto.sort_values("outer_iteration").groupby(["method", "seed"]).tail(1)
        return bool((np.abs(finals.groupby("method")["coverage"].mean() - target) <= tol).all())
    curves = pd.concat({m: _mean_curve(upto, m) for m in methods}, axis=1).dropna()
    return bool(len(curves)) and bool(((curves.max(axis=1) - curves.min(axis=1)) <= tol).all())


def _per_step_gap(metrics: pd.DataFrame, a: str, b: str, wanted: int) -> str:
    """The A5 / F4 gap with training env steps as the axis: both mean curves (coverage against the
    mean over seeds of the env steps) read at the env steps of ``a``'s iterations up to ``wanted``
    that ``b``'s curve spans (linear between its iterations)."""
    if "env_steps" not in metrics:
        return ""
    cov = {m: _mean_curve(metrics, m) for m in (a, b)}
    steps = {m: _mean_curve(metrics, m, "env_steps") for m in (a, b)}
    if any(c.empty for c in cov.values()):
        return ""
    xs = steps[a][steps[a].index <= wanted]
    xs = xs[(xs >= steps[b].min()) & (xs <= steps[b].max())]
    if xs.empty:
        return ""
    ya = cov[a].loc[xs.index].to_numpy()
    yb = np.interp(xs.to_numpy(), steps[b].to_numpy(), cov[b].to_numpy())
    gap = np.abs(ya - yb)
    at = float(xs.iloc[int(np.argmax(gap))])
    return (f"; per training env step: largest gap {gap.max():.2f} (at {at / 1e6:.1f} M steps) over "
            f"0-{xs.max() / 1e6:.1f} M, {a} >= {b} at {100 * float((ya >= yb).mean()):.0f}% of them")


def _compare(metrics: pd.DataFrame, row: pd.Series) -> tuple[str, float | None, str]:
    """A4: each step of the paper's order, at the row's iteration and at ``ORDER_ALSO_AT`` (or the
    last iteration both methods' seeds reached, marked): '>' holds where the first mean is above the
    second, '~' where the two are within the row's tolerance; 'yes' where all steps hold. A5 / F4: the
    largest gap |method - Goal GAN| between the mean curves over the iterations both reached up to
    the row's iteration; 'yes' where it is within the tolerance."""
    wanted = int(row["iteration"])
    spec = COMPARISONS[row["check"]]
    tol = float(row["tolerance"])
    if isinstance(spec, tuple):
        a, b = (_mean_curve(metrics, m) for m in spec)
        common = a.index.intersection(b.index)
        common = common[common <= wanted]
        if not len(common):
            return "no runs", None, ""
        gap = (a[common] - b[common]).abs()
        above = float((a[common] >= b[common]).mean())
        seeds = min(len(_seed_curves(metrics, m)) for m in spec)
        text = (f"per outer iteration: largest gap {gap.max():.2f} (at iter {int(gap.idxmax())}) over iterations "
                f"0-{int(common.max())}; {spec[0]} >= {spec[1]} at {100 * above:.0f}% of them"
                + _per_step_gap(metrics, *spec, wanted))
        if tells_no_method_apart(metrics, wanted, tol):
            return text, None, "not informative at this scale"
        return text, None, ("yes" if gap.max() <= tol else "no") + _seeds_mark(seeds)
    curves = {m: _mean_curve(metrics, m) for m in {m for a, _, b in spec for m in (a, b)}}
    missing = sorted(m for m, c in curves.items() if c.empty)
    if len(missing) == len(curves):
        return "no runs", None, ""
    steps = [(a, rel, b) for a, rel, b in spec if a not in missing and b not in missing]
    parts, holds, judged_at = [], [], set()
    for at in (wanted, ORDER_ALSO_AT):
        if not steps:
            break
        it = int(min([at] + [curves[m].index.max() for a, _, b in steps for m in (a, b)]))
        if it in judged_at:
            continue
        judged_at.add(it)
        checks = []
        for a, rel, b in steps:
            x, y = curves[a].loc[:it].iloc[-1], curves[b].loc[:it].iloc[-1]
            held = bool(x > y) if rel == ">" else bool(abs(x - y) <= tol)
            holds.append(held)
            pairs = _pairs_note(_seed_curves(metrics, a), _seed_curves(metrics, b), rel, tol, it)
            checks.append(f"{a} {rel} {b} {'holds' if held else 'fails'} ({x:.2f} vs {y:.2f}), {pairs}")
        parts.append(f"at {at}{'' if it == at else f' (iter {it})'}: " + ", ".join(checks))
    if missing:
        parts.append(f"not judged, no runs: {', '.join(missing)}")
    seeds = min((len(_seed_curves(metrics, m)) for m in curves if m not in missing), default=0)
    ok = "-" if missing or not holds else ("yes" if all(holds) else "no") + _seeds_mark(seeds)
    return "; ".join(parts), None, ok


def _seeds_mark(seeds: int) -> str:
    """What a verdict from one seed says of itself."""
    return " (1 seed)" if seeds == 1 else ""


SNAPSHOT_COLUMNS = {"S1": "goals/n_regions"}
"""Snapshot rows whose target is not coverage: SAGG-RIAC's number of regions (supp. Fig. 14)."""


def _measure(metrics: pd.DataFrame, row: pd.Series) -> tuple[str, float | None, str]:
    """Our value for one target row: text for the table, the mean (None if not measurable) and
    the low-noise mean of the last iterations ('' where the row has none)."""
    if metrics.empty:
        return "no runs", None, ""
    if row["check"] in COMPARISONS:
        return _compare(metrics[metrics["env"] == row["env"]], row)
    if row["method"] == "ordering" or pd.isna(row["target"]):
        return "not computed by the report (compare the curves in fig02)", None, ""
    sub = metrics[metrics["env"] == row["env"]]
    if row["method"] != "all":  # 'all': every method's runs (initial coverage)
        sub = sub[sub["method"] == row["method"]]
    if pd.notna(row["dim"]):
        sub = sub[sub["dim"] == int(row["dim"])]
    if sub.empty:
        return "no runs", None, ""
    if row["check"] == "M1":  # every seed reaches coverage 1.0 at some iteration
        best = sub.groupby("seed")["coverage"].max()
        seeds = ", ".join(str(int(s)) for s in best.index)
        return f"max coverage per seed: {', '.join(f'{v:.2f}' for v in best)} (seeds {seeds})", float(best.min()), ""
    if "|" in str(row["iteration"]):  # single-seed snapshots: the first seed at each iteration
        run = sub[sub["seed"] == sub["seed"].min()]
        column = SNAPSHOT_COLUMNS.get(row["check"], "coverage")
        parts = []
        for wanted in (int(i) for i in str(row["iteration"]).split("|")):
            at = run[run["outer_iteration"] <= wanted]
            it = int(at["outer_iteration"].max())
            value = float(at.loc[at["outer_iteration"].idxmax(), column])
            parts.append((f"{value:.0f}" if column != "coverage" else f"{value:.2f}")
                         + ("" if it == wanted else f" (iter {it})"))
        return f"seed {int(run['seed'].iloc[0])}: " + " / ".join(parts), None, ""
    wanted = int(row["iteration"])
    finals = []
    for _, run in sub.groupby("seed"):
        run = run[run["outer_iteration"] <= wanted]
        finals.append((int(run["outer_iteration"].max()), float(run.loc[run["outer_iteration"].idxmax(), "coverage"])))
    at = min(i for i, _ in finals)
    values = np.array([c for _, c in finals])
    where = "" if at == wanted else f" at iter {at}"
    mean, interval = mean_and_interval(values, 2)
    last = _last_mean(sub, wanted)
    if interval is None:
        return f"{mean:.2f} (seed {int(sub['seed'].iloc[0])}{where})", mean, last
    if len(values) < MIN_SEEDS_FOR_CI:  # below an interval's seeds, each seed's value
        return f"{mean:.2f} ({len(values)} seeds: {', '.join(f'{v:.2f}' for v in values)}{where})", mean, last
    return f"{mean:.2f} {interval} ({len(values)} seeds{where})", mean, last


def seed_values(metrics: pd.DataFrame, row: pd.Series) -> np.ndarray:
    """Each seed's coverage of a value row (its method, task and dimension) at the row's iteration,
    or the last one the seed reached before it."""
    sub = metrics[(metrics["env"] == row["env"]) & (metrics["method"] == row["method"])] if len(metrics) else metrics
    if len(sub) and pd.notna(row["dim"]):
        sub = sub[sub["dim"] == int(row["dim"])]
    wanted = int(row["iteration"])
    return np.array([float(run[run["outer_iteration"] <= wanted].sort_values("outer_iteration")["coverage"].iloc[-1])
                     for _, run in sub.groupby("seed")]) if len(sub) else np.zeros(0)


def seed_verdict(row: pd.Series, values: np.ndarray, metrics: pd.DataFrame) -> str | None:
    """A value row's verdict below ``MIN_SEEDS_FOR_CI`` seeds, as far as its seeds hold: 'yes (1
    seed)', or 'yes' / 'no' / 'mixed' with how many seeds are within the tolerance; 'not
    informative at this scale' where every method of the task would meet the target
    (``tells_no_method_apart``; not for A3, the row of every method). None from ``MIN_SEEDS_FOR_CI`` seeds on (the interval's
    verdict stands)."""
    if not len(values) or pd.isna(row["tolerance"]):
        return None
    tol, target = float(row["tolerance"]), float(row["target"])
    task = metrics[metrics["env"] == row["env"]]
    if pd.notna(row["dim"]) and "dim" in task:
        task = task[task["dim"] == int(row["dim"])]
    if row["method"] != "all" and tells_no_method_apart(task, int(row["iteration"]), tol, target):
        return "not informative at this scale"
    if len(values) >= MIN_SEEDS_FOR_CI:
        return None
    within = int((np.abs(values - target) <= tol).sum())
    if len(values) == 1:
        return f"{'yes' if within else 'no'} (1 seed)"
    word = "yes" if within == len(values) else "no" if within == 0 else "mixed"
    return f"{word} ({within} of {len(values)} seeds within the tolerance)"


def verdict(row: pd.Series, mean: float | None) -> str:
    """'yes' / 'no': whether our value ``mean`` meets a target row ('-' where it cannot be told).
    A number target is met within its tolerance; M1's value is the lowest of the seeds' best
    coverages, met if it comes within the tolerance of 1.0 (the paper's "full coverage": one
    failed rollout of the maze's 336 test goals x 3 rollouts already gives 0.999)."""
    if mean is None or pd.isna(row["tolerance"]):
        return "-"
    if row["check"] == "M1":
        return "yes" if mean >= float(row["target"]) - float(row["tolerance"]) else "no"
    return "yes" if abs(mean - float(row["target"])) <= float(row["tolerance"]) else "no"


REPORT_KEY = ["check", "N", "profile"]
"""What names one row of the reproduction table: a target (check and dimension) under a profile."""


def reproduction_table(results: Path, scale: str, profiles: Sequence[str] = ("supplement", "code"),
                       runs: Optional[dict[str, pd.DataFrame]] = None) -> pd.DataFrame:
    """One row per target and profile: the paper's columns (check, env, method, N, iteration,
    paper, tol), then ours: the measured text, the low-noise mean of the last ``LAST``
    iterations (last), whether the first is within tolerance (ok) and whether the results tree
    held runs for it (measured). ``runs``: each profile's ``scan_runs``, where the caller has
    read them already (``reports.write_reports`` reads them once for both reports)."""
    targets = paper_targets()
    runs = {p: runs[p] if runs is not None and p in runs else scan_runs(results, scale, p) for p in profiles}
    rows = []
    for _, row in targets.iterrows():
        simple = row["check"] != "M1" and "|" not in str(row["iteration"])
        paper = {"check": row["check"], "env": row["env"], "method": row["method"],
                 "N": "" if pd.isna(row["dim"]) else str(int(row["dim"])),
                 "iteration": str(row["iteration"]).replace("|", " / ") if isinstance(row["iteration"], str) else "",
                 "paper": str(row["target"] if isinstance(row["target"], str) else row["what"]).replace("|", " / "),
                 "tol": "" if pd.isna(row["tolerance"]) else f"{float(row['tolerance']):.2f}"}
        for p in profiles:
            text, mean, last = _measure(runs[p], row)
            ok = verdict(row, mean) if simple or row["check"] == "M1" else "-"
            if simple and mean is not None and row["check"] not in COMPARISONS:
                ok = seed_verdict(row, seed_values(runs[p], row), runs[p]) or ok
            if row["check"] in COMPARISONS:  # _compare gives its verdict in place of the 'last' column
                ok, last = (last or "-"), ""
            rows.append({**paper, "profile": p, "ours": text, "last": last, "ok": ok, "measured": text != "no runs"})
    return pd.DataFrame(rows)


def keep_measured(old: pd.DataFrame, new: pd.DataFrame, key: Sequence[str]) -> pd.DataFrame:
    """``new`` with each row that found no runs (``measured`` False) replaced by ``old``'s row of the
    same key where that one was measured: a partial results tree (``goalgan figures --only``)
    updates the rows it has runs for and keeps the others' earlier values."""
    key = list(key)
    earlier = old[old["measured"].astype(bool)].set_index(key)
    out = new.set_index(key).copy()
    carry = [k for k in out.index[~out["measured"].astype(bool)] if k in earlier.index]
    columns = [c for c in out.columns if c in earlier.columns]
    out.loc[carry, columns] = earlier.loc[carry, columns].to_numpy()
    return out.reset_index()[new.columns]


def reproduction_markdown(table: pd.DataFrame, scale: str) -> str:
    """The report: one line per target, our value and 'ok?' per profile (``reproduction_table``)."""
    profiles = list(dict.fromkeys(table["profile"]))
    head = " | ".join(f"ours, {p} profile | last {LAST} | ok?" for p in profiles)
    lines = [f"# Reproduction report ({scale} scale)", "",
             "Generated from the runs in the results tree. Paper numbers: `goalgan_core/data/paper_targets.csv` "
             "(read off the paper's figures, see its `source` column). Ours: mean over seeds [95% percentile "
             f"bootstrap CI, {REPS} resamples, from 5 seeds on; 2-4 seeds: their range; one seed: its value] at the "
             "paper's iteration, or at the last "
             f"iteration the runs reached (marked). 'last {LAST}' = the mean over seeds of each seed's mean "
             f"coverage over its last {LAST} iterations up to that one, from ten evaluations' test rollouts "
             "instead of one ('-': not computed for the row, or its runs are not in the results tree). 'ok?' = "
             "the first value within the tolerance of the target (M1: every seed's best within it of 1.0); below 5 "
             "seeds, how many seeds are (a single seed's verdict says '(1 seed)'), and an ordering step how many "
             "seed pairs it holds on; 'not informative at this scale' where the check tells no method of the task "
             "apart (every method's mean within the tolerance of the paper's value; A5 and F4: every method's "
             "curve within the tolerance of every other's). A5 and F4 compare the curves per outer iteration "
             "(the paper's axis; their verdict) and per training env step. A shorter budget than the paper's is "
             "the usual reason for 'no'.", "",
             f"| check | env | method | N | iteration | paper | tol | {head} |",
             "| --- | --- | --- | --- | --- | --- | --- |" + " --- | --- | --- |" * len(profiles)]
    paper_columns = ["check", "env", "method", "N", "iteration", "paper", "tol"]
    for _, target in table.groupby(["check", "N"], sort=False):
        by_profile = target.set_index("profile")
        first = target.iloc[0]
        cells = [str(first[c]) for c in paper_columns]
        for p in profiles:
            if p in by_profile.index:
                last = by_profile.loc[p].get("last", "")
                cells += [str(by_profile.loc[p, "ours"]), str(last) if isinstance(last, str) and last else "-",
                          str(by_profile.loc[p, "ok"])]
            else:
                cells += ["no runs", "-", "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
