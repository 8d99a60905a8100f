"""The canonical recompute (study/canonical.py): which stored runs are stale, that a stale run is
recomputed beside the stored one and replaces it only once finished, and that the shipped
quick-scale archive is on its way to one computation."""

import json
import time

import pytest

from goalgan_core import numerics
from goalgan_core.results import RunStore
from goalgan_core.study import canonical, staleness
from goalgan_core.study.grid import RunSpec, config_of
from goalgan_core.study.results_tree import finished, run_path
from goalgan_core.study.sweep import run_sweep

SCALE, PROFILE = "smoke", "code"
SPECS = [RunSpec("point-nd", "uniform", 0, 2), RunSpec("point-nd", "uniform", 1, 2)]


def _edit_manifest(run_dir, edit) -> None:
    path = run_dir / "config.json"
    manifest = json.loads(path.read_text())
    edit(manifest)
    path.write_text(json.dumps(manifest))


@pytest.fixture
def tree(tmp_path):
    report = run_sweep(SPECS, SCALE, PROFILE, tmp_path, jobs=1, progress=False, log=lambda _: None)
    assert len(report.done) == len(SPECS)
    return tmp_path


def test_a_run_is_stale_where_its_pin_or_its_route_is_not_todays(tree):
    current, other = (run_path(tree, SCALE, PROFILE, s) for s in SPECS)
    assert not staleness.stale(current, SPECS[0], SCALE, PROFILE)
    assert canonical.specs(tree, SCALE, PROFILE) == []

    _edit_manifest(other, lambda m: m["numerics"].update(pin=numerics.PIN - 1))
    assert staleness.stale(other, SPECS[1], SCALE, PROFILE)
    _edit_manifest(other, lambda m: m["numerics"].update(pin=numerics.PIN))
    assert not staleness.stale(other, SPECS[1], SCALE, PROFILE)
    _edit_manifest(other, lambda m: m.pop("numerics"))  # computed before the pin existed
    assert staleness.stale(other, SPECS[1], SCALE, PROFILE)
    assert canonical.specs(tree, SCALE, PROFILE) == [SPECS[1]]

    length = config_of(SPECS[0], SCALE, PROFILE).run.outer_iterations
    _edit_manifest(current, lambda m: m["config"]["run"].update(outer_iterations=length - 1))
    assert not staleness.stale(current, SPECS[0], SCALE, PROFILE)  # a run's length is its stop rule: kept
    assert staleness.overrides(current, SPECS[0], SCALE, PROFILE) == {"run.outer_iterations": str(length - 1)}
    # a section the method never reads: a teacher default changed since changes no uniform run
    _edit_manifest(current, lambda m: m["config"]["teacher"].update(covar_components=[5, 6, 7]))
    assert not staleness.stale(current, SPECS[0], SCALE, PROFILE)
    _edit_manifest(current, lambda m: m["config"]["trpo"].pop("chunk_rows"))  # stored before the key: route 0
    assert config_of(SPECS[0], SCALE, PROFILE).trpo.chunk_rows != 0
    assert staleness.stale(current, SPECS[0], SCALE, PROFILE)


def test_the_status_says_why_each_stale_run_is_stale(tree):
    current, other = (run_path(tree, SCALE, PROFILE, s) for s in SPECS)
    _edit_manifest(other, lambda m: m["numerics"].update(pin=numerics.PIN - 1))
    assert [(r["run"], r["why"]) for r in canonical.stale_status(tree, SCALE, PROFILE)] == \
        [("point-nd-2/uniform/seed_1", f"pin {numerics.PIN - 1}")]
    _edit_manifest(other, lambda m: (m.pop("numerics"), m["config"]["trpo"].pop("chunk_rows")))
    assert staleness.why(other) == "native; older (TRPO route)"
    assert staleness.why(current) == "-"  # not stale


def test_a_teacher_run_is_held_to_the_keys_its_teacher_reads_and_the_report_names_the_others(tmp_path):
    """An ALP-GMM run stored with another Covar-GMM default is current (ALP-GMM never reads it);
    one with another ALP-GMM window is not, and its config label names that key; an older TRPO
    route reads "TRPO route"."""
    spec = RunSpec("point-nd", "alp-gmm", 0, 2)
    run = run_path(tmp_path, SCALE, PROFILE, spec)
    RunStore(run).create(config_of(spec, SCALE, PROFILE), resume=False)
    _edit_manifest(run, lambda m: m.update(numerics={"mode": "pinned", "pin": numerics.PIN}))
    assert staleness.config_label(run) == "today's" and not staleness.stale(run, spec, SCALE, PROFILE)
    _edit_manifest(run, lambda m: m["config"]["teacher"].update(covar_components=[5, 6, 7]))
    assert staleness.config_label(run) == "today's" and not staleness.stale(run, spec, SCALE, PROFILE)
    window = config_of(spec, SCALE, PROFILE).teacher.alp_window
    _edit_manifest(run, lambda m: m["config"]["teacher"].update(alp_window=window + 1))
    assert staleness.config_drift(run, spec, SCALE, PROFILE) == ["teacher.alp_window"]
    assert staleness.stale(run, spec, SCALE, PROFILE)
    _edit_manifest(run, lambda m: m["config"]["trpo"].pop("chunk_rows"))  # stored before the key: whole batch
    assert staleness.config_label(run) == "older (TRPO route, teacher.alp_window)"


def test_each_teacher_reads_only_its_own_keys_of_the_teacher_section():
    from goalgan_core.methods import reads

    assert reads("alp-gmm", "teacher.alp_window") and not reads("alp-gmm", "teacher.covar_components")
    assert reads("covar-gmm", "teacher.covar_components") and not reads("covar-gmm", "teacher.mega_candidates")
    assert reads("riac-informed", "teacher.mega_buffer") and not reads("riac", "teacher.mega_buffer")
    assert all(reads(m, "teacher.random_ratio") for m in ("alp-gmm", "covar-gmm", "riac", "mega"))
    assert not reads("goal-gan", "teacher.n_goals") and reads("goal-gan", "trpo.chunk_rows")
    assert reads("mine:factory", "teacher.covar_components")  # a user's method may read any key


@pytest.mark.slow
@pytest.mark.parametrize("method, other_key", [("alp-gmm", "teacher.covar_window=5"),
                                               ("covar-gmm", "teacher.alp_window=4"),
                                               ("riac", "teacher.mega_candidates=3"),
                                               ("mega", "teacher.riac_max_region=7")])
def test_a_teacher_computes_the_same_with_another_teachers_key_changed(tmp_path, method, other_key):
    """What ``methods.reads`` claims, run: another teacher's key changes none of this one's numbers."""
    from goalgan_core.cli import main

    args = ["run", "--env", "point-nd", "--dim", "2", "--method", method, "--scale", "smoke", "--seed", "0",
            "--until-iteration", "3", "--no-progress"]
    assert main([*args, "--out", str(tmp_path / "default")]) == 0
    assert main([*args, "--set", other_key, "--out", str(tmp_path / "changed")]) == 0
    default, changed = (RunStore(tmp_path / d).read_metrics().drop(columns="wall_time_s") for d in ("default", "changed"))
    assert len(default) == 4
    assert default.equals(changed)


@pytest.mark.slow
def test_a_stale_run_is_recomputed_beside_the_stored_one_and_replaces_it_once_finished(tree):
    spec = SPECS[1]
    live = run_path(tree, SCALE, PROFILE, spec)
    expected = RunStore(live).read_metrics().drop(columns=["wall_time_s"])
    _edit_manifest(live, lambda m: m.pop("numerics"))

    # past its deadline nothing starts, and the stored run stays as it is
    canonical.recompute(tree, deadline=time.time() - 1, log=lambda _: None, progress=False, scale=SCALE, profile=PROFILE)
    assert "numerics" not in RunStore(live).read_manifest()
    assert not finished(run_path(canonical.staging(tree), SCALE, PROFILE, spec))

    lines = []
    canonical.recompute(tree, log=lines.append, progress=False, scale=SCALE, profile=PROFILE)
    assert any(line.startswith("promoted point-nd-2/uniform/seed_1") for line in lines)
    assert RunStore(live).read_manifest()["numerics"]["pin"] == numerics.PIN
    assert not (live / "state.pt").exists() and not run_path(canonical.staging(tree), SCALE, PROFILE, spec).exists()
    recomputed = RunStore(live).read_metrics().drop(columns=["wall_time_s"])
    assert recomputed.equals(expected)  # the same seed and code: the same numbers
    assert canonical.specs(tree, SCALE, PROFILE) == []

    import pandas as pd  # what the recompute moved: one row, the stored run's numerics and numbers beside the new

    moved = pd.read_csv(canonical.staging(tree) / canonical.MOVED)
    assert len(moved) == 1 and moved.loc[0, ["task", "method", "seed"]].tolist() == ["point-nd-2", "uniform", 1]
    assert moved.loc[0, "stored_numerics"] == "native"
    coverage = expected.sort_values("outer_iteration")["coverage"]
    for when in ("stored", "recomputed"):
        assert moved.loc[0, f"{when}_final"] == pytest.approx(coverage.iloc[-1], abs=1e-4)
        assert moved.loc[0, f"{when}_last10"] == pytest.approx(coverage.iloc[-10:].mean(), abs=1e-4)


def test_the_record_of_a_move_names_the_defaults_the_stored_run_had_that_today_has_changed(tree):
    import pandas as pd

    current, other = (run_path(tree, SCALE, PROFILE, s) for s in SPECS)
    max_kl = config_of(SPECS[1], SCALE, PROFILE).trpo.max_kl
    _edit_manifest(other, lambda m: m["config"]["trpo"].update(max_kl=max_kl / 2))
    canonical.record_move(tree, SPECS[1], other, current, SCALE, PROFILE)
    moved = pd.read_csv(canonical.staging(tree) / canonical.MOVED, keep_default_na=False)
    assert moved.loc[0, "stored_defaults"] == "trpo.max_kl" and moved.loc[0, "stored_route"].startswith("chunked")


def test_the_staging_tree_is_not_a_shipped_run(tree):
    from goalgan_core.study.reproduce import shipped_runs

    staged = run_path(canonical.staging(tree), SCALE, PROFILE, SPECS[0])
    staged.parent.mkdir(parents=True)
    run_path(tree, SCALE, PROFILE, SPECS[0]).rename(staged)
    assert shipped_runs(tree) == [run_path(tree, SCALE, PROFILE, SPECS[1])]


def _shipped(*parts):
    from goalgan_core.study.figures import repo_root

    return repo_root() / "results" / "quick" / "code" / parts[0] / parts[1] / f"seed_{parts[2]}"


@pytest.mark.slow
@pytest.mark.parametrize("env, method, seed, iterations", [("point-maze", "goal-gan", 0, 2),
                                                           ("ant-maze", "goal-gan-progress", 1, 1)])
def test_the_readme_command_gives_the_shipped_runs_numbers(tmp_path, env, method, seed, iterations):
    """README: `goalgan run --env point-maze --method goal-gan --scale quick --seed 0` gives the
    shipped run's metrics, time columns aside (one point-mass and one Ant run of the archive,
    their first outer iterations)."""
    from goalgan_core.cli import main
    from goalgan_core.study.figures import repo_root
    from goalgan_core.study.reproduce import compare_metrics

    held = json.loads((repo_root() / "results" / "reference" / "held_on.json").read_text())["cpu_kinds"]
    if numerics.cpu_kind() not in held:  # as the reference runs' test: a kind the pin is not known to hold on
        pytest.skip(f"CPU kind {numerics.cpu_kind()!r} not in held_on.json: check the reference runs first")
    shipped = _shipped(env, method, seed)
    assert not staleness.stale(shipped, RunSpec(env, method, seed))  # recomputed under today's pin and routes
    out = tmp_path / "run"
    assert main(["run", "--env", env, "--method", method, "--scale", "quick", "--seed", str(seed),
                 "--until-iteration", str(iterations), "--out", str(out), "--no-progress"]) == 0
    stored = RunStore(shipped).read_metrics()
    stored = stored[stored["outer_iteration"] <= iterations]
    recomputed = RunStore(out).read_metrics()
    assert len(recomputed) == len(stored) == iterations + 1
    assert compare_metrics(stored, recomputed) == (None, ())

