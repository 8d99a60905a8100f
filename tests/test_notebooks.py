"""The figure notebooks: committed clean, parameterised, and executable headlessly at smoke scale
(through ``goalgan figures`` and, as a person opening them would, with no injected parameters)."""

import json
import re

import nbformat
import pytest

from goalgan_core.cli import main
from goalgan_core.study.figure_specs import FIGURES
from goalgan_core.study.figures import repo_root
from goalgan_core.study.notebook_runner import notebook_parameters

NOTEBOOKS = repo_root() / "notebooks"
EXTRA_FIGURES = {"fig05_multipath_goals": ["supp11_multipath_gan_samples"]}


def test_every_figure_has_a_clean_parameterised_notebook():
    assert sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb")) == sorted(FIGURES)
    for name in FIGURES:
        nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
        code = [c for c in nb.cells if c.cell_type == "code"]
        assert all(not c.outputs and c.execution_count is None for c in code), f"{name} has outputs"
        params = [c for c in code if "parameters" in c.metadata.get("tags", [])]
        assert len(params) == 1, f"{name} needs one cell tagged 'parameters'"
        for key in ("scale", "figure_dir"):
            assert f"{key} =" in params[0].source, f"{name}: parameter {key} missing"
        # every parameter it declares and every name its cells import is used by a later cell
        declared = [line.split(" =")[0] for line in params[0].source.splitlines() if " = " in line]
        imported = [n.strip().split(" as ")[-1] for c in code for line in c.source.splitlines()
                    if line.startswith(("import ", "from ")) for n in line.split("import ", 1)[1].split(",")]
        body = [c.source for c in code if c is not params[0]]
        for word in declared + imported:
            uses = sum(len(re.findall(rf"\b{re.escape(word.split('.')[0])}\b", src)) for src in body)
            assert uses >= 2 if word in imported else uses >= 1, f"{name}: {word} is declared or imported but unused"


@pytest.fixture(scope="module")
def smoke_figures(tmp_path_factory):
    root = tmp_path_factory.mktemp("figs")
    code = main(["figures", "--scale", "smoke", "--results", str(root / "results"), "--figures", str(root / "out"),
                 "--jobs", "2"])
    return code, root


@pytest.mark.slow
@pytest.mark.xdist_group("smoke_figures")
def test_goalgan_figures_smoke_writes_every_figure_and_the_report(smoke_figures):
    code, root = smoke_figures
    assert code == 0
    out = root / "out"
    for name in FIGURES:
        for fig in [name] + EXTRA_FIGURES.get(name, []):
            for ext in ("png", "pdf", "json"):
                assert (out / f"{fig}.{ext}").stat().st_size > 0, f"{fig}.{ext} missing"
            meta = json.loads((out / f"{fig}.json").read_text())
            assert meta["figure"] == fig and meta["git_revision"]
        assert (out / f"{name}.ipynb").exists()  # the executed notebook, kept beside its figure
    ndim = json.loads((out / "fig06_ndim_coverage.json").read_text())
    assert ndim["scale"] == "smoke" and ndim["seeds"] == [0] and len(ndim["runs"]) == 20
    from goalgan_core.numerics import PIN

    assert ndim["numerics"] == f"pin {PIN}"  # every run computed here, under today's pin
    assert "| N1 | point-nd | goal-gan | 2 |" in (out / "REPRODUCTION.md").read_text()
    assert "code profile" in (out / "SUMMARY.md").read_text()
    teachers = json.loads((out / "beyond01_teachers.json").read_text())
    assert teachers["runs_per_task"] == 1  # below 5 runs a task the sidecar holds point estimates only
    assert teachers["aggregates"] and not any(k.endswith(("_lo", "_hi")) for row in teachers["aggregates"] for k in row)
    assert {k for row in teachers["probability_of_improvement"] for k in row} == {"X", "Y", "P(X > Y)"}


@pytest.mark.slow
@pytest.mark.xdist_group("smoke_figures")
def test_the_shipped_form_of_the_runs_redraws_every_figure_the_same(smoke_figures, tmp_path):
    """What .gitignore keeps of a quick-scale run (docs/figures.md), applied to the smoke tree by
    git itself, is enough to redraw every figure and report from it, pixel for pixel."""
    import shutil
    import subprocess

    _, root = smoke_figures
    source = root / "results"
    files = sorted(p for p in source.rglob("*") if p.is_file())
    as_quick = ["results/quick/" + str(p.relative_to(source / "smoke")) for p in files]  # the rules are the quick tree's
    asked = subprocess.run(["git", "check-ignore", "--no-index", "--stdin"], input="\n".join(as_quick), text=True,
                           capture_output=True, cwd=repo_root())
    assert asked.returncode in (0, 1), asked.stderr
    ignored = set(asked.stdout.splitlines())
    kept = [p for p, q in zip(files, as_quick) if q not in ignored]
    assert any(p.name == "state.pt" for p in files) and not any(p.name == "state.pt" for p in kept)
    assert any(p.name == "policy.pt" for p in kept) and not any("checkpoints" in p.parts for p in kept)
    compact = tmp_path / "results"
    for p in kept:
        (compact / p.relative_to(source)).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(p, compact / p.relative_to(source))
    assert sum(p.stat().st_size for p in kept) < 0.5 * sum(p.stat().st_size for p in files)
    out = tmp_path / "out"
    assert main(["figures", "--scale", "smoke", "--no-compute", "--results", str(compact), "--figures", str(out)]) == 0
    for name in FIGURES:
        for fig in [name] + EXTRA_FIGURES.get(name, []):
            assert (out / f"{fig}.png").read_bytes() == (root / "out" / f"{fig}.png").read_bytes(), fig
    for report in ("REPRODUCTION.csv", "SUMMARY.csv"):
        assert (out / report).read_text() == (root / "out" / report).read_text()
    # a redraw from the same runs leaves the executed notebooks byte for byte as they were
    again = ["fig01_environments", "supp12_multipath_curves"]
    first = {name: (out / f"{name}.ipynb").read_bytes() for name in again}
    assert main(["figures", "--scale", "smoke", "--no-compute", "--results", str(compact), "--figures", str(out),
                 "--only", ",".join(again)]) == 0
    for name in again:
        assert (out / f"{name}.ipynb").read_bytes() == first[name], name
        recorded = nbformat.read(out / f"{name}.ipynb", as_version=4).metadata["papermill"]
        assert recorded["input_path"] == f"notebooks/{name}.ipynb"  # inside the checkout: relative


@pytest.mark.slow
@pytest.mark.xdist_group("smoke_figures")
def test_notebooks_run_with_their_default_parameters(smoke_figures, monkeypatch, tmp_path):
    import papermill

    _, root = smoke_figures
    monkeypatch.setenv("GOALGAN_SCALE", "smoke")
    monkeypatch.setenv("GOALGAN_RESULTS", str(root / "results"))  # the runs exist: this only re-plots
    monkeypatch.setenv("GOALGAN_FIGURES", str(tmp_path))
    for name in FIGURES:
        papermill.execute_notebook(str(NOTEBOOKS / f"{name}.ipynb"), str(tmp_path / f"{name}.run.ipynb"),
                                   cwd=str(NOTEBOOKS), kernel_name="python3", progress_bar=False)
        assert (tmp_path / f"{name}.png").exists()


def test_unknown_figure_name_is_a_one_line_error(capsys, tmp_path):
    code = main(["figures", "--only", "fig99", "--results", str(tmp_path / "r"), "--figures", str(tmp_path / "f")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "'fig99' is not a figure" in err and "\n" not in err


@pytest.mark.slow
def test_partial_reports_keep_the_rows_they_have_no_runs_for(tmp_path):
    """A ``goalgan figures --only`` run updates the report rows it has runs for and keeps the
    others, through the tables kept beside the reports (no markdown is parsed back)."""
    import pandas as pd

    from goalgan_core.study.reports import read_table, write_reports
    from goalgan_core.study.pointmass import run_study
    from goalgan_core.study.grid import RunSpec

    figures = tmp_path / "figs"
    assert run_study([RunSpec("point-nd", "uniform", 0, 2)], "smoke", "code", tmp_path / "a") == []
    write_reports(tmp_path / "a", "smoke", figures)
    first = read_table(figures / "REPRODUCTION.csv")
    n4 = (first["check"] == "N4") & (first["N"] == "2") & (first["profile"] == "code")
    assert first.loc[n4, "measured"].all() and first.loc[n4, "ours"].str.contains("seed 0").all()
    assert run_study([RunSpec("point-nd", "oracle-feasible", 0, 3)], "smoke", "code", tmp_path / "b") == []
    write_reports(tmp_path / "b", "smoke", figures, merge=True)  # another tree: N = 2's runs missing
    second = read_table(figures / "REPRODUCTION.csv")
    pd.testing.assert_frame_equal(second[n4], first[n4])  # not measured now: kept
    oracle3 = (second["check"] == "N5") & (second["N"] == "3") & (second["profile"] == "code")
    assert second.loc[oracle3, "measured"].all()  # measured now: the new row
    report = (figures / "REPRODUCTION.md").read_text()
    assert first.loc[n4, "ours"].iloc[0] in report
    summary = read_table(figures / "SUMMARY.csv")
    assert set(zip(summary["task"], summary["method"])) == {("point-nd-2", "uniform"), ("point-nd-3", "oracle-feasible")}
    assert "| point-nd-2 | uniform |" in (figures / "SUMMARY.md").read_text()
    write_reports(tmp_path / "b", "smoke", figures)  # a full run: only what the tree holds
    assert set(read_table(figures / "SUMMARY.csv")["task"]) == {"point-nd-3"}


def test_notebook_paths_resolve_from_the_repository_whatever_the_working_directory(monkeypatch, tmp_path):
    from goalgan_core.study.figures import resolve

    for var in ("GOALGAN_SCALE", "GOALGAN_RESULTS", "GOALGAN_FIGURES"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.chdir(tmp_path)
    root = repo_root()
    assert resolve() == ("quick", root / "results", root / "paper_figures")
    # another scale never writes over the committed (quick) figures
    assert resolve("smoke") == ("smoke", root / "results", root / "paper_figures" / "smoke")
    assert resolve("paper", "runs/x", "figs")[1:] == (root / "runs" / "x", root / "figs")
    monkeypatch.setenv("GOALGAN_SCALE", "smoke")
    monkeypatch.setenv("GOALGAN_RESULTS", str(tmp_path / "r"))
    assert resolve() == ("smoke", tmp_path / "r", root / "paper_figures" / "smoke")
    with pytest.raises(Exception, match="scale 'huge' is unknown"):
        resolve("huge")


def test_a_notebook_with_its_defaults_computes_nothing_and_says_how_to(tmp_path):
    from goalgan_core.errors import GoalGANError
    from goalgan_core.study.figures import runs
    from goalgan_core.study.grid import RunSpec

    specs = [RunSpec("point-nd", "uniform", 0, 2), RunSpec("point-nd", "uniform", 1, 2)]
    with pytest.raises(GoalGANError, match=r"2 of 2 runs .* set compute = True .*projected [0-9.]+ (h|min) of one core") as err:
        runs(specs, "smoke", "code", tmp_path)
    assert "\n" not in str(err.value) and not any(tmp_path.iterdir())  # nothing started


def test_a_figure_whose_runs_are_finished_reads_them_without_pricing_any(monkeypatch):
    """Pricing reads every stored run of the tasks and methods concerned (budget.projection); a
    figure whose runs are all finished (the shipped quick runs) needs none of it."""
    from goalgan_core.study import budget
    from goalgan_core.study.figures import runs
    from goalgan_core.study.grid import RunSpec

    def refuse(*args, **kwargs):
        raise AssertionError("priced runs that are finished")

    monkeypatch.setattr(budget, "projection", refuse)
    specs = [RunSpec("point-nd", "uniform", seed, 2) for seed in (0, 1)]
    metrics = runs(specs, "quick", "code", repo_root() / "results")
    assert sorted(metrics["seed"].unique()) == [0, 1] and metrics["finished"].all()


def test_a_figure_prices_only_its_missing_runs(monkeypatch, tmp_path):
    """One of the figure's two runs is finished (a shipped quick run), the other missing: only the
    missing one is priced, and the error gives its projection."""
    import shutil

    from goalgan_core.errors import GoalGANError
    from goalgan_core.study import budget
    from goalgan_core.study.figures import runs
    from goalgan_core.study.grid import RunSpec

    shutil.copytree(repo_root() / "results" / "quick" / "code" / "point-nd-2" / "uniform" / "seed_0",
                    tmp_path / "quick" / "code" / "point-nd-2" / "uniform" / "seed_0")
    priced = []

    def projection(specs, *args):
        priced.extend(specs)
        return {s: 3600.0 for s in specs}, {s: "test" for s in specs}

    monkeypatch.setattr(budget, "projection", projection)
    specs = [RunSpec("point-nd", "uniform", seed, 2) for seed in (0, 1)]
    with pytest.raises(GoalGANError, match=r"1 of 2 runs .*first point-nd-2/uniform/seed_1.*projected 100.0 h"):
        runs(specs, "quick", "code", tmp_path)
    assert priced == [specs[1]]


@pytest.mark.slow
def test_multipath_curves_draw_runs_in_progress_and_say_which_are_missing(tmp_path):
    """supp12 with ``unfinished``: a Goal GAN run halfway through is drawn as far as it got, the
    uniform runs not started are left out, and the sidecar says both."""
    from goalgan_core.experiment import run_experiment
    from goalgan_core.profiles import build_config
    from goalgan_core.study.notebook_runner import run_figures
    from goalgan_core.study.grid import RunSpec
    from goalgan_core.study.results_tree import run_path

    cfg = build_config("multi-path-maze", "goal-gan", 0, "smoke", "code")
    run_experiment(cfg, run_path(tmp_path / "results", "smoke", "code", RunSpec("multi-path-maze", "goal-gan", 0)),
                   until_iteration=2)
    failures = run_figures("smoke", ["supp12_multipath_curves"], results_dir=tmp_path / "results",
                           figure_dir=tmp_path / "out", compute=False, unfinished=True, log=lambda _: None)
    assert failures == []
    meta = json.loads((tmp_path / "out" / "supp12_multipath_curves.json").read_text())
    total = cfg.run.outer_iterations
    assert meta["in_progress"] == {"multi-path-maze/goal-gan/seed_0": f"2/{total}"}
    assert meta["not_started"] == ["uniform"] and meta["outer_iterations"] == 2


COMMITTED = {  # the executed notebooks in git, and the parameters of the command that writes them
    "paper_figures": {"scale": "quick", "results_dir": "results", "figure_dir": "paper_figures", "compute": True,
                      "jobs": 2},  # make figures: goalgan figures --scale quick --jobs 2
    "paper_figures/paper": {"scale": "paper", "results_dir": "results", "figure_dir": "paper_figures/paper",
                            "compute": False, "unfinished": True},  # docs/ant.md's paper-scale redraw
}


@pytest.mark.parametrize("folder", list(COMMITTED))
def test_the_committed_executed_notebooks_are_what_their_command_writes(folder):
    """Each committed executed notebook holds its source notebook's code and records the
    parameters its command passes, so that rerunning the command on a fresh clone leaves git
    status clean (the images are held by test_the_shipped_form_of_the_runs_redraws_...)."""
    import papermill

    executed = sorted((repo_root() / folder).glob("*.ipynb"))
    assert executed
    for path in executed:
        source = repo_root() / "notebooks" / path.name
        declared = papermill.inspect_notebook(str(source))
        given = notebook_parameters(path.stem, COMMITTED[folder]["scale"], COMMITTED[folder])
        expected = {k: v for k, v in given.items() if k in declared}
        ran = nbformat.read(path, as_version=4)
        assert ran.metadata["papermill"]["parameters"] == expected, path.name
        code = [c.source for c in ran.cells if c.cell_type == "code" and "injected-parameters" not in c.metadata.get("tags", [])]
        assert code == [c.source for c in nbformat.read(source, as_version=4).cells if c.cell_type == "code"], path.name


def test_the_quick_ant_panels_draw_only_runs_the_archive_holds_finished():
    """fig02's and supp08's Ant runs at the quick scale are finished in the shipped archive, so
    ``make figures`` on a fresh clone computes none of them (an Ant run there costs 10-40 min)."""
    from goalgan_core.study import figure_specs
    from goalgan_core.study.budget import dry_run

    specs = [s for s in figure_specs.drawn_runs("quick", ["fig02_ant_learning_curves", "supp08_variants"])
             if s.env in figure_specs.ANT_TASKS]
    assert {s.method for s in specs} >= set(figure_specs.VARIANTS)
    table, _ = dry_run(specs, "quick", "code", repo_root() / "results")
    assert len(table) == len(specs) and set(table["state"]) == {"done"}, table[table["state"] != "done"]


def test_fig02_sidecar_names_each_task_s_methods_that_have_no_run_drawn():
    """At the paper scale the queue has run some methods on one Ant task only: the sidecar must
    say, task by task, which of the figure's methods are drawn from the paper's curves alone
    (and never ask for SAGG-RIAC on Free Ant, which the paper's figure does not have)."""
    import pandas as pd

    from goalgan_core.study.figure_specs import absent_ant_methods

    drawn = [("free-ant", "goal-gan"), ("free-ant", "uniform")] + [
        ("ant-maze", m) for m in ("goal-gan", "uniform", "uniform-l2", "self-play", "sagg-riac", "oracle")]
    metrics = pd.DataFrame(drawn, columns=["env", "method"])
    assert absent_ant_methods(metrics) == {"free-ant": ["uniform-l2", "self-play", "gan-fit-all", "oracle"],
                                           "ant-maze": ["gan-fit-all"]}
    everything = pd.DataFrame(drawn + [("free-ant", m) for m in ("uniform-l2", "self-play", "gan-fit-all", "oracle")]
                              + [("ant-maze", "gan-fit-all")], columns=["env", "method"])
    assert absent_ant_methods(everything) == {}


def test_goalgan_figures_writes_where_it_is_told_and_refuses_before_writing_anything(tmp_path, monkeypatch):
    from goalgan_core.errors import ConfigError
    from goalgan_core.study import figures
    from goalgan_core.study.notebook_runner import output_dir, run_figures

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("GOALGAN_FIGURES", "figs")  # what the notebooks read too
    assert output_dir("quick") == tmp_path / "figs"  # relative: from the working directory
    assert output_dir("quick", "elsewhere") == tmp_path / "elsewhere"
    monkeypatch.delenv("GOALGAN_FIGURES")
    assert output_dir("smoke") == figures.repo_root() / "paper_figures" / "smoke"
    with pytest.raises(ConfigError, match="is missing; run goalgan figures from a goalgan checkout"):
        run_figures("smoke", notebook_dir=tmp_path / "no-notebooks", figure_dir=tmp_path / "out")
    assert not (tmp_path / "out").exists()
