"""The paper-budget Ant queue (study/ant_queue.py), the per-method costs (study/costs.py) and the
dry-run projection they feed (budget.projection)."""

import json
import time

import pytest

from goalgan_core.cli import main
from goalgan_core.study import ant_queue
from goalgan_core.study.costs import method_costs


def test_the_queue_runs_the_issues_order_with_the_oracle_stopping_where_the_papers_curve_ends(tmp_path):
    from goalgan_core.study.grids import grid

    rows = grid("ant-queue").status(tmp_path)
    runs = [r["run"] for r in rows]
    first = {run: i for i, run in reversed(list(enumerate(runs)))}
    assert len(runs) == len(set(runs)) and "free-ant/sagg-riac/seed_0" not in runs  # Free Ant's panels have none
    # the Ant Maze's Fig. 2 comparison first, then the seeds of the two methods every panel has, then
    # Free Ant's baselines, then the seeds that decide the disputed ordering steps, then the ablations
    assert max(first[f"ant-maze/{m}/seed_0"] for m in ("sagg-riac", "self-play", "uniform-l2", "oracle")) \
        < min(first[f"{env}/{m}/seed_{s}"] for env in ("ant-maze", "free-ant") for m in ("goal-gan", "uniform")
              for s in (1, 2))
    assert first["free-ant/uniform/seed_2"] < first["free-ant/self-play/seed_0"] < first["ant-maze/sagg-riac/seed_1"]
    assert first["ant-maze/self-play/seed_2"] < first["ant-maze/gan-fit-all/seed_0"]
    totals = {r["run"]: r["total"] for r in rows}
    assert totals["ant-maze/oracle/seed_0"] == 214 and totals["free-ant/oracle/seed_0"] == 263  # the paper's curves
    assert {t for r, t in totals.items() if "oracle" not in r} == {300}
    assert all(r["left_h"] > 0 for r in rows)  # nothing stored: every run has its whole cost ahead


def test_the_quick_grid_runs_what_fig02_and_supp08_draw_method_by_method_with_the_oracle_last(tmp_path, capsys):
    from goalgan_core.study import ant_quick_grid
    from goalgan_core.study.figure_specs import ant_figure_specs, variant_ant_specs

    rows = ant_quick_grid.status(tmp_path)
    grid = [(r["spec"].task, r["spec"].method, r["spec"].seed) for r in rows]
    drawn = {(s.task, s.method, s.seed) for s in ant_figure_specs("quick", ant_quick_grid.SEEDS)
             + variant_ant_specs("quick", ant_quick_grid.SEEDS)}
    assert set(grid) == {t for t in drawn if t[1] not in ("goal-gan", "uniform")}  # the archive has those two
    assert len(grid) == len(set(grid)) and ("free-ant", "sagg-riac", 0) not in grid  # Fig. 2: the Ant Maze only
    methods = [m for _, m, _ in grid]
    assert methods == sorted(methods, key=methods.index)  # method-major: each method's runs together
    assert methods[-1] == "oracle" and {r["total"] for r in rows} == {40}
    assert main(["grid", "ant-quick-grid", "--out", str(tmp_path), "--status"]) == 0
    assert "free-ant/oracle/seed_1" in capsys.readouterr().out


def test_every_run_of_the_ant_queue_is_one_a_figure_draws_at_the_papers_budget(tmp_path):
    from goalgan_core.study.figure_specs import VARIANTS, ant_figure_specs

    drawn = {(s.task, s.method) for s in ant_figure_specs("paper", (0,))}
    drawn |= {(env, m) for env in ("ant-maze", "free-ant") for m in VARIANTS}  # supp. Fig. 8's
    queued = {(r["spec"].task, r["spec"].method) for r in ant_queue.status(tmp_path)}
    assert queued <= drawn


@pytest.mark.slow
def test_a_queue_past_its_deadline_starts_nothing(tmp_path, capsys):
    reports = ant_queue.advance(tmp_path, deadline=time.time() - 1, log=lambda _: None, progress=False)
    assert all(not r.done for r in reports) and not any(tmp_path.rglob("config.json"))
    assert main(["grid", "ant-queue", "--out", str(tmp_path), "--status"]) == 0
    assert "ant-maze/sagg-riac/seed_0" in capsys.readouterr().out
    assert main(["grid", "ant-queue", "--out", str(tmp_path), "--minutes", "0"]) == 2


@pytest.mark.slow
def test_method_costs_split_an_iterations_steps_into_training_coverage_and_the_methods_own(tmp_path, capsys):
    from goalgan_core.results import RunStore

    for method in ("uniform", "oracle"):
        assert main(["run", "--env", "point-nd", "--dim", "2", "--method", method, "--scale", "smoke", "--profile",
                     "code", "--out", str(tmp_path / "smoke/code/point-nd-2" / method / "seed_0"), "--no-progress"]) == 0
    table = method_costs(tmp_path, "smoke", "code", ["point-nd-2"]).set_index("method")
    for method in ("uniform", "oracle"):
        metrics = RunStore(tmp_path / "smoke/code/point-nd-2" / method / "seed_0").read_metrics()
        later = metrics[metrics["outer_iteration"] > 0]
        assert table.loc[method, "training_steps"] == later["env_steps"].diff().dropna().mean()
        assert table.loc[method, "coverage_steps"] == later["eval_env_steps"].mean()
        assert table.loc[method, "teacher_steps"] == later["teacher_env_steps_iter"].mean()
    assert table.loc["oracle", "teacher_steps"] > table.loc["uniform", "teacher_steps"]  # its labelling rollouts
    capsys.readouterr()
    assert main(["costs", "--results", str(tmp_path), "--scale", "smoke", "--tasks", "point-nd-2"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| point-nd-2 |")]
    assert [r.split(" | ")[1] for r in rows] == ["oracle", "uniform"]  # goalgan costs prints the same table
    assert main(["costs", "--results", str(tmp_path / "none")]) == 2  # no such tree: a one-line error
    assert capsys.readouterr().err.count("\n") == 1


def _fake_run(results, scale, spec, seconds, training, coverage, teacher, iterations=3):
    """A stored run with hand-set metrics: ``seconds``, training, coverage and teacher steps per
    outer iteration."""
    from goalgan_core.results import RunStore
    from goalgan_core.study.grid import config_of
    from goalgan_core.study.results_tree import run_path

    store = RunStore(run_path(results, scale, "code", spec))
    store.create(config_of(spec, scale, "code"), resume=False)
    store.write_metrics([{"outer_iteration": i, "coverage": 0.1, "env_steps": training * i, "eval_env_steps": coverage,
                          "teacher_env_steps_iter": teacher if i else 0, "wall_time_s": seconds * i}
                         for i in range(iterations + 1)])


def test_dry_run_prices_a_method_measured_at_another_scale_by_its_env_steps(tmp_path):
    """Goal GAN measured at the paper scale (60 s for 500 000 training + 100 000 coverage steps:
    100 us a step); the oracle only at quick, with 1 000 000 steps of its own an iteration. At the
    paper scale it costs its config's training steps plus Goal GAN's coverage steps plus its own,
    at 100 us a step."""
    from goalgan_core.study.budget import dry_run
    from goalgan_core.study.grid import RunSpec, config_of

    gan, oracle = RunSpec("ant-maze", "goal-gan", 0), RunSpec("ant-maze", "oracle", 0)
    _fake_run(tmp_path, "paper", gan, 60.0, 500_000, 100_000, 0)
    _fake_run(tmp_path, "quick", oracle, 190.0, 60_000, 110_000, 1_000_000)
    table, _ = dry_run([gan, oracle], "paper", "code", tmp_path)
    rows = table.set_index("run")
    cfg = config_of(oracle, "paper", "code")
    per_step = 60.0 / 600_000
    expected = per_step * (cfg.trpo.inner_iterations * cfg.trpo.batch_size + 100_000 + 1_000_000)
    assert rows.loc["ant-maze/oracle/seed_0", "source"] == "steps from quick"
    assert rows.loc["ant-maze/oracle/seed_0", "projected_s"] == pytest.approx(cfg.run.outer_iterations * expected)
    assert rows.loc["ant-maze/goal-gan/seed_0", "source"] == "measured here"


def test_dry_run_prices_a_method_from_its_run_under_todays_pin_before_an_older_one(tmp_path):
    """Seed 0 stored before the pin took 10 s an iteration, seed 1 under today's pin 2 s: seed 2's
    projection (and the canonical recompute's of seed 0) is priced at today's 2 s."""
    from goalgan_core.numerics import PIN
    from goalgan_core.study.budget import dry_run
    from goalgan_core.study.grid import RunSpec, config_of
    from goalgan_core.study.results_tree import run_path

    specs = [RunSpec("point-nd", "uniform", seed, 2) for seed in range(3)]
    for spec, seconds, numerics in ((specs[0], 10.0, {"mode": "native"}), (specs[1], 2.0, {"mode": "pinned", "pin": PIN})):
        _fake_run(tmp_path, "quick", spec, seconds, 1000, 100, 0)
        manifest = run_path(tmp_path, "quick", "code", spec) / "config.json"
        manifest.write_text(json.dumps({**json.loads(manifest.read_text()), "numerics": numerics}))
    rows = dry_run(specs, "quick", "code", tmp_path)[0].set_index("run")
    assert rows.loc["point-nd-2/uniform/seed_2", "projected_s"] == pytest.approx(
        2.0 * config_of(specs[2], "quick", "code").run.outer_iterations)


def test_dry_run_prices_a_method_from_a_run_on_todays_route_before_an_older_route_under_the_same_pin(tmp_path):
    """Seeds 0 and 1 both under today's pin; seed 0 on torch's products (an older route) took 10 s
    an iteration, seed 1 on today's 2 s: seed 2 is priced at today's 2 s, though seed 0 comes first."""
    from goalgan_core.numerics import PIN
    from goalgan_core.study.budget import dry_run
    from goalgan_core.study.grid import RunSpec, config_of
    from goalgan_core.study.results_tree import run_path

    specs = [RunSpec("point-nd", "uniform", seed, 2) for seed in range(3)]
    for spec, seconds, products in ((specs[0], 10.0, "torch"), (specs[1], 2.0, "numpy")):
        _fake_run(tmp_path, "quick", spec, seconds, 1000, 100, 0)
        manifest = run_path(tmp_path, "quick", "code", spec) / "config.json"
        stored = json.loads(manifest.read_text())
        stored["config"]["trpo"]["products"] = products
        manifest.write_text(json.dumps({**stored, "numerics": {"mode": "pinned", "pin": PIN}}))
    rows = dry_run(specs, "quick", "code", tmp_path)[0].set_index("run")
    assert rows.loc["point-nd-2/uniform/seed_2", "projected_s"] == pytest.approx(
        2.0 * config_of(specs[2], "quick", "code").run.outer_iterations)


def test_dry_run_prices_a_run_that_shared_its_core_at_its_cpu_share_of_its_wall_time(tmp_path):
    """Seed 0 took 10 s an iteration while it had its core a quarter of the time (budget.json: 25
    CPU seconds in 100 wall seconds): a core of its own would have done it in 2.5 s. Seed 1 ran at
    several threads (more CPU than wall time): its wall time stands."""
    from goalgan_core.study.budget import dry_run
    from goalgan_core.study.grid import RunSpec, config_of
    from goalgan_core.study.results_tree import run_path

    iterations = config_of(RunSpec("point-nd", "uniform", 0, 2), "quick", "code").run.outer_iterations
    for method, (cpu, wall) in (("uniform", (25.0, 100.0)), ("oracle", (300.0, 100.0))):
        specs = [RunSpec("point-nd", method, seed, 2) for seed in (0, 1)]
        _fake_run(tmp_path, "quick", specs[0], 10.0, 1000, 100, 0)
        (run_path(tmp_path, "quick", "code", specs[0]) / "budget.json").write_text(
            json.dumps({"cpu_s": cpu, "wall_s": wall, "attempts": 1}))
        rows = dry_run(specs, "quick", "code", tmp_path)[0].set_index("run")
        expected = 10.0 * min(1.0, cpu / wall) * iterations
        assert rows.loc[f"point-nd-2/{method}/seed_1", "projected_s"] == pytest.approx(expected)


def test_the_teacher_grids_run_what_their_figures_draw_seed_major(tmp_path):
    from goalgan_core.methods import BEYOND_METHODS
    from goalgan_core.study import figure_specs, teacher_ant_grid, teacher_grid

    for grid, name in ((teacher_grid, "beyond01_teachers"), (teacher_ant_grid, "beyond02_teachers_ant")):
        runs = [(r["spec"].task, r["spec"].method, r["spec"].seed) for r in grid.status(tmp_path)]
        assert runs == [(s.task, s.method, s.seed) for s in figure_specs.spec(name).runs("quick")], name
        seeds = [seed for _, _, seed in runs]
        assert seeds == sorted(seeds), name  # seed-major: a grid stopped part way holds whole seeds
    ant = {(m, s) for _, m, s in ((r["spec"].task, r["spec"].method, r["spec"].seed) for r in teacher_ant_grid.status(tmp_path))}
    assert ant == {(m, s) for m in (*BEYOND_METHODS, "goal-gan", "uniform") for s in (0, 1, 2)}
