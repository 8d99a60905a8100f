"""The figure notebooks: committed clean, parameterised, and executable headlessly at smoke scale
(through ``goalgan figures`` and, as a person opening them would, with no injected parameters)."""

import json

import nbformat
import pytest

from goalgan_core.cli import main
from goalgan_core.figures import FIGURES, repo_root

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
        for key in ("scale", "seeds", "results_dir", "figure_dir"):
            assert f"{key} =" in params[0].source, f"{name}: parameter {key} missing"


@pytest.fixture(scope="module")
def smoke_figures(tmp_path_factory):
    root = tmp_path_factory.mktemp("figs")
    code = main(["figures", "--scale", "smoke", "--results", str(root / "results"), "--figures", str(root / "out"),
                 "--jobs", "2"])
    return code, root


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
    assert "| N1 | point-nd | goal-gan | 2 |" in (out / "REPRODUCTION.md").read_text()
    assert "code profile" in (out / "SUMMARY.md").read_text()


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


def test_partial_reports_keep_the_rows_they_have_no_runs_for():
    from goalgan_core.reproduction import merge_reports
    from goalgan_core.study import merge_summaries

    head = "| check | env | method | N | iteration | paper | tol | ours, supplement profile | ok? | ours, code profile | ok? |"
    old = "\n".join([head, "| A1 | ant-maze | goal-gan |  | 300 | 0.57 | 0.06 | 0.50 (3 seeds) | no | no runs | - |",
                     "| N1 | point-nd | goal-gan | 2 | 100 | 1.00 | 0.06 | 0.98 (3 seeds) | yes | 0.99 (3 seeds) | yes |"])
    new = "\n".join([head, "| A1 | ant-maze | goal-gan |  | 300 | 0.57 | 0.06 | no runs | - | no runs | - |",
                     "| N1 | point-nd | goal-gan | 2 | 100 | 1.00 | 0.06 | no runs | - | 0.97 (5 seeds) | yes |"])
    broken = "| S1 | ant-maze | sagg-riac |  | 2|100 | 54|1442 |  | not run | - | not run | - |"  # split cells
    text = merge_reports(old + "\n" + broken, new + "\n| S1 | ant-maze | sagg-riac |  | 2 / 100 | 54 / 1442 |  | no runs | - | no runs | - |")
    assert broken not in text
    merged = [line for line in text.splitlines() if line.startswith("| ")]
    assert merged[1] == old.splitlines()[1]  # nothing measured now: the old row stays
    assert merged[2] == new.splitlines()[2]  # measured now (one profile): the new row
    assert "1 rows whose runs are not in the results tree" in text
    section = "# Final coverage of every run (quick scale, code profile)\n\n| task | method | x |\n| --- | --- | --- |\n"
    old_summary = section + "| point-maze | goal-gan | 1 |\n| point-maze | uniform | 2 |\n"
    new_summary = section + "| free-ant | goal-gan | 3 |\n| point-maze | uniform | 4 |\n"
    rows = [line for line in merge_summaries(old_summary, new_summary).splitlines() if line.startswith("| ")]
    assert rows[2:] == ["| free-ant | goal-gan | 3 |", "| point-maze | goal-gan | 1 |", "| point-maze | uniform | 4 |"]
    # a section of the old file only (here the first of two) keeps its table contiguous
    other = section.replace("code profile", "supplement profile") + "| point-nd-2 | uniform | 5 |\n"
    merged = merge_summaries(other + "\n" + old_summary, new_summary).splitlines()
    at = merged.index("| --- | --- | --- |")
    assert merged[at + 1] == "| point-nd-2 | uniform | 5 |"
    # a section of the new file only (a profile's first finished run) is added
    merged = merge_summaries(old_summary, new_summary + "\n" + other)
    assert "| point-nd-2 | uniform | 5 |" in merged.splitlines() and "| point-maze | goal-gan | 1 |" in merged


def test_notebook_paths_resolve_from_the_repository_whatever_the_working_directory(monkeypatch, tmp_path):
    from goalgan_core.figures import resolve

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
    from goalgan_core.figures import runs
    from goalgan_core.sweep import RunSpec

    specs = [RunSpec("point-nd", "uniform", 0, 2), RunSpec("point-nd", "uniform", 1, 2)]
    with pytest.raises(GoalGANError, match=r"2 of 2 runs .* set compute = True .*projected [0-9.]+ (h|min) of one core") as err:
        runs(specs, "smoke", "code", tmp_path)
    assert "\n" not in str(err.value) and not any(tmp_path.iterdir())  # nothing started
