"""The study runner reuses finished runs and resumes interrupted ones."""

from goalgan_core.study import RunSpec, load_study, run_dir, run_study
from goalgan_core.experiment import run_experiment
from goalgan_core.profiles import build_config
from goalgan_core.results import RunStore


def test_study_runs_reuses_and_resumes(tmp_path):
    specs = [RunSpec("point-nd", "uniform", 0, dim=2), RunSpec("point-nd", "goal-gan", 0, dim=2)]
    # an interrupted run of the second spec
    cfg = build_config("point-nd", "goal-gan", 0, "smoke", "code", dim=2)
    run_experiment(cfg, run_dir(tmp_path, "smoke", "code", specs[1]), stop_after=1)
    logs = []
    assert run_study(specs, "smoke", "code", tmp_path, jobs=1, log=logs.append) == []
    assert len(logs) == 2
    table = load_study(specs, "smoke", "code", tmp_path)
    assert sorted(table.groupby("method")["outer_iteration"].max().tolist()) == [4, 4]
    first = RunStore(run_dir(tmp_path, "smoke", "code", specs[0])).metrics_path.stat().st_mtime
    run_study(specs, "smoke", "code", tmp_path, jobs=1, log=logs.append)  # nothing left to do
    assert RunStore(run_dir(tmp_path, "smoke", "code", specs[0])).metrics_path.stat().st_mtime == first


def test_goal_snapshot_figure_from_a_real_run(tmp_path):
    from goalgan_core.study import point_mass_figures

    spec = RunSpec("point-maze", "goal-gan", 0)
    assert run_study([spec], "smoke", "supplement", tmp_path, jobs=1, log=lambda _: None) == []
    table = load_study([spec], "smoke", "supplement", tmp_path)
    paths = point_mass_figures(table, "smoke", "supplement", tmp_path, tmp_path / "figs")
    names = {p.name for p in paths}
    assert {"coverage_point_maze.png", "goals_coverage_point_maze.png"} <= names
    assert (tmp_path / "figs" / "goals_coverage_point_maze.json").exists()
