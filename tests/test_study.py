"""The study runner reuses finished runs and resumes interrupted ones."""

import pandas as pd
import pytest

from goalgan_core.study.grid import RunSpec
from goalgan_core.study.pointmass import run_study
from goalgan_core.study.results_tree import load_runs, run_path
from goalgan_core.experiment import run_experiment
from goalgan_core.profiles import build_config
from goalgan_core.results import RunStore


@pytest.mark.slow
def test_study_runs_reuses_and_resumes(tmp_path):
    specs = [RunSpec("point-nd", "uniform", 0, dim=2), RunSpec("point-nd", "goal-gan", 0, dim=2)]
    # an interrupted run of the second spec
    cfg = build_config("point-nd", "goal-gan", 0, "smoke", "code", dim=2)
    run_experiment(cfg, run_path(tmp_path, "smoke", "code", specs[1]), until_iteration=1)
    logs = []
    assert run_study(specs, "smoke", "code", tmp_path, jobs=1, log=logs.append) == []
    assert len(logs) == 2
    table = load_runs(tmp_path, "smoke", "code", runs=specs)
    assert sorted(table.groupby("method")["outer_iteration"].max().tolist()) == [4, 4]
    first = RunStore(run_path(tmp_path, "smoke", "code", specs[0])).metrics_path.stat().st_mtime
    run_study(specs, "smoke", "code", tmp_path, jobs=1, log=logs.append)  # nothing left to do
    assert RunStore(run_path(tmp_path, "smoke", "code", specs[0])).metrics_path.stat().st_mtime == first


@pytest.mark.slow
def test_goal_snapshot_figure_from_a_real_run(tmp_path):
    from goalgan_core.study.pointmass import point_mass_figures

    spec = RunSpec("point-maze", "goal-gan", 0)
    assert run_study([spec], "smoke", "supplement", tmp_path, jobs=1, log=lambda _: None) == []
    table = load_runs(tmp_path, "smoke", "supplement", runs=[spec])
    paths = point_mass_figures(table, "smoke", "supplement", tmp_path, tmp_path / "figs")
    names = {p.name for p in paths}
    assert {"coverage_point_maze.png", "goals_coverage_point_maze.png"} <= names
    assert (tmp_path / "figs" / "goals_coverage_point_maze.json").exists()
    import json

    for name in ("coverage_point_maze", "goals_coverage_point_maze"):  # the notebooks' sidecar schema
        meta = json.loads((tmp_path / "figs" / f"{name}.json").read_text())
        assert meta["figure"] == name and meta["what"] and {"scale", "profile", "seeds", "runs"} <= set(meta)


@pytest.mark.slow
def test_reproduction_report_from_real_runs(tmp_path):
    from goalgan_core.study.reproduction import paper_curves, paper_targets, reproduction_markdown, reproduction_table

    targets = paper_targets()
    assert {"N1", "N3", "N4", "N5", "A1", "F1", "S1"} <= set(targets["check"])
    assert set(paper_curves()["method"]) >= {"goal-gan", "self-play", "sagg-riac", "oracle"}
    specs = [RunSpec("point-nd", "uniform", 0, 2), RunSpec("point-nd", "oracle-feasible", 0, 2)]
    assert run_study(specs, "smoke", "code", tmp_path) == []
    report = reproduction_markdown(reproduction_table(tmp_path, "smoke", profiles=("code",)), "smoke")
    cells = [line.split(" | ") for line in report.splitlines() if line.startswith("| N")]
    rows = {(c[0][2:], c[2], c[3]): " | ".join(c) for c in cells}  # (check, method, N) -> line
    final = load_runs(tmp_path, "smoke", "code", runs=specs).query("outer_iteration == 4")
    uniform = final[final["method"] == "uniform"]["coverage"].iloc[0]
    assert f"| {uniform:.2f} (seed 0 at iter 4) |" in rows["N4", "uniform", "2"]  # one seed: no interval
    all_iterations = load_runs(tmp_path, "smoke", "code", runs=specs).query("method == 'uniform'")["coverage"]
    assert len(all_iterations) == 5  # iterations 0-4: fewer than ten, so 'last 10' is the mean of all of them
    last10 = float(rows["N4", "uniform", "2"].split("(seed 0 at iter 4) | ")[1].split(" |")[0])
    assert abs(last10 - all_iterations.mean()) <= 0.005 + 1e-12  # two decimals; a mean on a .xx5 tie may round either way
    assert "no runs" in rows["N3", "gan-fit-all", "3"]
    assert "no runs" in next(line for line in report.splitlines() if line.startswith("| A1 "))
    assert "no runs" in next(line for line in report.splitlines() if line.startswith("| A4 "))  # computed from runs


def test_a_partial_tree_updates_its_rows_and_keeps_the_others_in_the_current_columns():
    """``--only`` merges: SUMMARY keeps the rows the tree has no runs for, but not a column the
    summary no longer writes; REPRODUCTION carries an earlier row only where it was measured."""
    import pandas as pd

    from goalgan_core.study.reports import keep_other_rows
    from goalgan_core.study.reproduction import keep_measured

    old = pd.DataFrame({"profile": "code", "task": ["ant-maze", "u-maze"], "method": "goal-gan",
                        "coverage (mean)": ["0.50", "0.90"], "95% CI": ["", ""]})
    new = pd.DataFrame({"profile": ["code"], "task": ["ant-maze"], "method": ["goal-gan"], "coverage (mean)": ["0.66"]})
    merged = keep_other_rows(old, new)
    assert list(merged.columns) == list(new.columns)
    assert merged.set_index("task")["coverage (mean)"].to_dict() == {"ant-maze": "0.66", "u-maze": "0.90"}
    key = ["check", "N", "profile"]
    old = pd.DataFrame({"check": ["A1", "A2"], "N": "", "profile": "code", "ours": ["0.60 (seed 0)", "no runs"],
                        "measured": [True, False]})
    new = pd.DataFrame({"check": ["A1", "A2"], "N": "", "profile": "code", "ours": ["no runs", "no runs"],
                        "measured": [False, False]})
    assert keep_measured(old, new, key)["ours"].tolist() == ["0.60 (seed 0)", "no runs"]


def test_summary_gives_the_range_below_five_seeds_and_a_bootstrap_interval_from_five():
    import numpy as np
    import pandas as pd

    from goalgan_core.study.reports import summary_markdown, summary_table

    seeds = {"goal-gan": (0, 1), "uniform": (0,), "oracle": (0, 1, 2, 3, 4)}
    rows = [{"task": "point-maze", "method": m, "seed": s, "outer_iteration": 3, "coverage": 0.5 + 0.1 * s,
             "wall_time_s": 10.0} for m in seeds for s in seeds[m]]
    lines = {line.split(" | ")[1]: line for line in summary_markdown(summary_table(pd.DataFrame(rows), "code"), "smoke").splitlines()
             if line.startswith("| point-maze")}
    assert "| 0.550 | range [0.500, 0.600] | 0: 0.500, 1: 0.600 |" in lines["goal-gan"]
    assert "| 0.500 | - (one seed) | 0: 0.500 |" in lines["uniform"]
    # five seeds: the percentile bootstrap of the mean, by hand with 200 000 resamples; the report's
    # 2000 resamples (rliable's) come within resampling noise of it
    values = 0.5 + 0.1 * np.arange(5)
    means = values[np.random.default_rng(0).integers(5, size=(200_000, 5))].mean(axis=1)
    lo, hi = np.quantile(means, [0.025, 0.975])
    cell = lines["oracle"].split(" | ")
    assert cell[3] == "0.700"
    reported = [float(v) for v in cell[4].strip("[]").split(", ")]
    np.testing.assert_allclose(reported, [lo, hi], atol=0.02)


def test_summary_says_which_numerics_each_seed_was_computed_with(tmp_path):
    import json

    import pandas as pd

    from goalgan_core.study.reports import summary_table

    recorded = {0: {"mode": "pinned", "pin": 2}, 1: None, 2: {"mode": "pinned", "pin": 2}}
    rows = []
    for seed, numerics in recorded.items():
        run = tmp_path / f"seed_{seed}"
        run.mkdir()
        (run / "config.json").write_text(json.dumps({"config": {}, **({"numerics": numerics} if numerics else {})}))
        rows.append({"task": "point-maze", "method": "goal-gan", "seed": seed, "outer_iteration": 3, "coverage": 0.5,
                     "wall_time_s": 1.0, "run_dir": str(run)})
    assert summary_table(pd.DataFrame(rows), "code")["numerics"].tolist() == ["pin 2: 0, 2; native: 1"]
    same = pd.DataFrame([r for r in rows if r["seed"] != 1])
    assert summary_table(same, "code")["numerics"].tolist() == ["pin 2"]


def test_full_coverage_target_is_met_only_when_every_seed_comes_within_its_tolerance_of_one():
    from goalgan_core.study.reproduction import _measure, paper_targets, verdict

    m1 = paper_targets().query("check == 'M1'").iloc[0]
    # the study's reading of "all runs reach full coverage": every seed's best at least 0.98
    assert verdict(m1, 0.985) == "yes"
    assert verdict(m1, 0.97) == "no"
    assert verdict(m1, None) == "-"
    runs = pd.DataFrame({"env": "multi-path-maze", "method": "goal-gan", "dim": float("nan"),
                         "seed": [0, 0, 3, 3], "outer_iteration": [1, 2, 1, 2], "coverage": [0.99, 0.95, 0.97, 0.96]})
    text, worst, _ = _measure(runs, m1)  # each seed's best, whichever iteration it came at
    assert text == "max coverage per seed: 0.99, 0.97 (seeds 0, 3)" and worst == 0.97
    n5 = paper_targets().query("check == 'N5'").iloc[0]  # the oracle's 1.0 within 0.06, from either side
    assert verdict(n5, 0.95) == "yes" and verdict(n5, 0.93) == "no"


def test_the_report_judges_the_papers_ant_orderings_and_gaps_from_the_runs():
    """A4 from five methods whose final coverages are set by hand (one '>' step out of the paper's
    order; SAGG-RIAC and self-play 0.09 apart at 300, 0.045 at 150, against the row's tolerance of
    0.05), and A5 from two curves whose largest gap is known."""
    import pandas as pd

    from goalgan_core.study.reproduction import _measure, paper_targets

    final = {"goal-gan": 0.6, "sagg-riac": 0.45, "self-play": 0.54, "uniform": 0.3, "uniform-l2": 0.35}
    rows = [{"env": "ant-maze", "method": m, "seed": s, "outer_iteration": i, "coverage": c * i / 300}
            for m, c in final.items() for s in (0, 1) for i in (0, 150, 300)]
    targets = paper_targets().set_index("check")
    a4 = targets.loc["A4"].rename("A4").to_frame().T.reset_index(names="check").iloc[0]
    text, _, ok = _measure(pd.DataFrame(rows), a4)
    assert ok == "no" and "uniform > uniform-l2 fails (0.30 vs 0.35)" in text
    assert "at 150: goal-gan > sagg-riac holds (0.30 vs 0.23)" in text and "not judged" not in text
    assert "sagg-riac ~ self-play fails (0.45 vs 0.54)" in text  # 0.09 apart at 300
    assert "sagg-riac ~ self-play holds (0.23 vs 0.27)" in text  # 0.225 vs 0.27 at 150: 0.045 apart
    oracle = [{"env": "ant-maze", "method": "oracle", "seed": 0, "outer_iteration": i, "coverage": c}
              for i, c in ((0, 0.2), (100, 0.5), (214, 0.62), (250, 0.9))]
    gan = [{"env": "ant-maze", "method": "goal-gan", "seed": 0, "outer_iteration": i, "coverage": c}
           for i, c in ((0, 0.2), (100, 0.42), (214, 0.6), (250, 0.6))]
    a5 = targets.loc["A5"].rename("A5").to_frame().T.reset_index(names="check").iloc[0]
    text, _, ok = _measure(pd.DataFrame(oracle + gan), a5)
    assert ok == "no (1 seed)" and text.startswith("per outer iteration: largest gap 0.08 (at iter 100) over iterations 0-214")


def test_below_five_seeds_a_verdict_says_how_many_seeds_or_seed_pairs_hold():
    import pandas as pd

    from goalgan_core.study.reproduction import _measure, paper_targets, seed_values, seed_verdict

    targets = paper_targets().set_index("check")

    def target(check):
        return targets.loc[check].rename(check).to_frame().T.reset_index(names="check").iloc[0]

    a1 = target("A1")  # Ant Maze Goal GAN at 300 against the paper's value
    paper, tol = float(a1["target"]), float(a1["tolerance"])
    runs = pd.DataFrame({"env": "ant-maze", "method": "goal-gan", "dim": float("nan"), "seed": [0, 0, 1, 1],
                         "outer_iteration": [0, 300, 0, 300], "coverage": [0.1, paper + tol / 2, 0.1, paper + 2 * tol]})
    values = seed_values(runs, a1)
    assert values.tolist() == [paper + tol / 2, paper + 2 * tol]
    assert seed_verdict(a1, values, runs) == "mixed (1 of 2 seeds within the tolerance)"
    assert seed_verdict(a1, values[:1], runs) == "yes (1 seed)"
    text, _, _ = _measure(runs, a1)
    assert f"(2 seeds: {values[0]:.2f}, {values[1]:.2f})" in text

    f3b = target("F3b")  # Free Ant uniform + L2: the paper's 0.0, tolerance 0.06
    flat = pd.DataFrame({"env": "free-ant", "method": ["uniform-l2", "goal-gan"], "dim": float("nan"), "seed": 0,
                         "outer_iteration": 40, "coverage": [0.02, 0.05]})
    f3b["iteration"] = "40"
    assert seed_verdict(f3b, seed_values(flat, f3b), flat) == "not informative at this scale"

    # an ordering step over two seeds each: 0.6 and 0.4 against 0.5 and 0.3 -> 3 of 4 pairs, margin +0.10
    a4 = target("A4")
    rows = [{"env": "ant-maze", "method": m, "seed": s, "outer_iteration": i, "coverage": c if i else 0.0}
            for m, cs in (("goal-gan", (0.6, 0.4)), ("sagg-riac", (0.5, 0.3))) for s, c in enumerate(cs)
            for i in (0, 300)]
    text, _, _ = _measure(pd.DataFrame(rows), a4)
    assert "goal-gan > sagg-riac holds (0.50 vs 0.40), 3 of 4 seed pairs, margin +0.10" in text


def test_a_check_that_tells_no_method_of_its_task_apart_is_not_informative():
    import pandas as pd

    from goalgan_core.study.reproduction import _measure, paper_targets, seed_values, seed_verdict

    targets = paper_targets().set_index("check")

    def target(check, iteration):
        row = targets.loc[check].rename(check).to_frame().T.reset_index(names="check").iloc[0]
        row["iteration"] = str(iteration)
        return row

    def finals(env, values):  # one seed per method, its coverage at iteration 0 and 40
        return pd.DataFrame([{"env": env, "method": m, "dim": float("nan"), "seed": 0, "outer_iteration": i,
                              "coverage": c if i else 0.0} for m, c in values.items() for i in (0, 40)])

    # F3a: Free Ant uniform against the paper's 0.07 (tolerance 0.06). Where Goal GAN is as low as
    # uniform, any method would meet it; where Goal GAN is at the paper's 0.79, uniform's 0.04 is a result
    f3a = target("F3a", 40)
    low = finals("free-ant", {"uniform": 0.04, "goal-gan": 0.12})  # 0.12 is within 0.06 of 0.07
    assert seed_verdict(f3a, seed_values(low, f3a), low) == "not informative at this scale"
    apart = finals("free-ant", {"uniform": 0.04, "goal-gan": 0.79})
    assert seed_verdict(f3a, seed_values(apart, f3a), apart) == "yes (1 seed)"
    alone = finals("free-ant", {"uniform": 0.04})  # one method's runs tell nothing of the others
    assert seed_verdict(f3a, seed_values(alone, f3a), alone) == "yes (1 seed)"

    # A3 is every method's coverage at the start: alike by design, so judged as a value
    a3 = target("A3", 0)
    start = finals("ant-maze", {"uniform": 0.5, "goal-gan": 0.5})
    start["coverage"] = 0.18
    assert seed_verdict(a3, seed_values(start, a3), start) != "not informative at this scale"

    # F4: self-play within 0.05 of Goal GAN. With every curve of the task within 0.05 of every other the
    # check tells nothing apart; once uniform's curve is 0.30 below, the same two curves are a result
    f4 = target("F4", 40)
    flat = finals("free-ant", {"goal-gan": 0.06, "self-play": 0.04, "uniform": 0.02})
    assert _measure(flat, f4)[2] == "not informative at this scale"
    spread = finals("free-ant", {"goal-gan": 0.36, "self-play": 0.34, "uniform": 0.06})
    assert _measure(spread, f4)[2] == "yes (1 seed)"


def test_the_oracle_gap_is_stated_per_outer_iteration_and_per_training_env_step():
    import pandas as pd

    from goalgan_core.study.reproduction import _measure, paper_targets

    targets = paper_targets().set_index("check")
    a5 = targets.loc["A5"].rename("A5").to_frame().T.reset_index(names="check").iloc[0]
    # the oracle trains 3 TRPO iterations an outer iteration to Goal GAN's 5: 60 against 100 steps each;
    # per iteration it is 0.1 below, per env step the two curves are the same line (coverage = steps / 1000)
    its = range(0, 215, 10)
    rows = [{"env": "ant-maze", "method": "goal-gan", "seed": 0, "outer_iteration": i, "env_steps": 100 * i,
             "coverage": 100 * i / 30000} for i in its]
    rows += [{"env": "ant-maze", "method": "oracle", "seed": 0, "outer_iteration": i, "env_steps": 60 * i,
              "coverage": 60 * i / 30000} for i in its]
    text, _, ok = _measure(pd.DataFrame(rows), a5)
    assert text.startswith("per outer iteration: largest gap 0.28 (at iter 210)")  # (100 - 60) * 210 / 30000
    assert "per training env step: largest gap 0.00" in text and ok == "no (1 seed)"


def test_a_runs_numerics_name_its_pin_and_the_iteration_a_later_pin_took_over():
    from goalgan_core.study.results_tree import numerics_of

    pinned = {"mode": "pinned", "env": {}}
    assert numerics_of({"numerics": None}) == "native"  # stored before the pin
    assert numerics_of({"numerics": pinned}) == "pin 1"  # pin 1 recorded no version
    assert numerics_of({"numerics": {**pinned, "pin": 2}}) == "pin 2"
    resumed = [{"from_outer_iteration": 167, "numerics": pinned},  # resumed under pin 1: no change
               {"from_outer_iteration": 171, "numerics": {**pinned, "pin": 2}},
               {"from_outer_iteration": 200, "numerics": {**pinned, "pin": 2}}]
    assert numerics_of({"numerics": pinned, "resumed": resumed}) == "pin 1, pin 2 from iteration 171"


def test_each_paper_budget_ant_seed_is_read_against_the_papers_curve():
    import numpy as np
    import pandas as pd

    from goalgan_core.study.reports import ant_seed_table
    from goalgan_core.study.reproduction import paper_curves

    curves = paper_curves()

    def paper(method, panel):
        rows = curves[(curves["env"] == "ant-maze") & (curves["panel"] == panel) & (curves["method"] == method)]
        return lambda i: float(np.interp(i, rows["outer_iteration"], rows["coverage"]))

    # Goal GAN 0.1 above the paper's curve at every iteration, to 300; the oracle on its curve, to 214
    goal_gan, oracle = paper("goal-gan", "baselines"), paper("oracle", "ablations")
    rows = [{"task": "ant-maze", "method": "goal-gan", "seed": 1, "outer_iteration": i, "coverage": goal_gan(i) + 0.1}
            for i in range(301)]
    rows += [{"task": "ant-maze", "method": "oracle", "seed": 0, "outer_iteration": i, "coverage": oracle(i)}
             for i in range(215)]
    uniform = paper("uniform", "baselines")  # 0.05 below its curve
    rows += [{"task": "ant-maze", "method": "uniform", "seed": 0, "outer_iteration": i, "coverage": uniform(i) - 0.05}
             for i in range(301)]
    table = ant_seed_table(pd.DataFrame(rows)).set_index("method")
    assert list(table.index) == ["goal-gan", "uniform", "oracle"]  # Fig. 2's legend order
    gg = table.loc["goal-gan"]
    assert gg["apart"] == "0.100" and gg["above"] == "+0.100"
    assert table.loc["uniform", "apart"] == "0.050" and table.loc["uniform", "above"] == "-0.050"
    assert gg["coverage at 50 / 150 / 300"] == " / ".join(f"{goal_gan(i) + 0.1:.2f}" for i in (50, 150, 300))
    assert gg["paper at 50 / 150 / 300"] == " / ".join(f"{goal_gan(i):.2f}" for i in (50, 150, 300))
    assert gg["last 10"] == f"{np.mean([goal_gan(i) + 0.1 for i in range(291, 301)]):.2f}"
    assert gg["numerics"] == "-"  # not read from a results tree
    ora = table.loc["oracle"]
    assert ora["apart"] == "0.000"
    assert ora["coverage at 50 / 150 / 300"].endswith(f"{oracle(214):.2f} at 214")  # the run's last, marked
    assert ora["paper at 50 / 150 / 300"].endswith(f"{oracle(214):.2f} at 214")  # read at the same iteration
