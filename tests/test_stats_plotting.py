import numpy as np
import pandas as pd

from goalgan_core.study.stats import bootstrap_ci


def test_bootstrap_ci_brackets_the_mean_and_is_reproducible():
    scores = np.array([[0.0, 1.0], [1.0, 1.0], [0.5, 1.0], [0.25, 1.0]])
    point, lo, hi = bootstrap_ci(scores, random_state=3)
    np.testing.assert_allclose(point, [0.4375, 1.0])
    assert lo[0] < point[0] < hi[0] and lo[1] == hi[1] == 1.0
    again = bootstrap_ci(scores, random_state=3)
    np.testing.assert_array_equal(lo, again[1])
    single = bootstrap_ci(scores[:1])
    np.testing.assert_array_equal(single[1], single[0])


def test_coverage_figures_from_a_results_table(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from goalgan_core.study.pointmass import point_mass_figures

    rows = []
    for env, dim in (("point-maze", 2), ("point-nd", 3)):
        for method in ("goal-gan", "uniform"):
            for seed in (0, 1):
                for it in range(4):
                    rows.append({"env": env, "task": env if env != "point-nd" else f"{env}-{dim}", "dim": dim,
                                 "method": method, "seed": seed, "outer_iteration": it,
                                 "coverage": it / 4 if method == "goal-gan" else 0.1})
    paths = point_mass_figures(pd.DataFrame(rows), "smoke", "code", tmp_path / "results", tmp_path / "figs")
    names = sorted(p.name for p in paths)
    assert names == [f"{n}.{ext}" for n in ("coverage_point_maze", "coverage_vs_dim_point_nd") for ext in ("json", "pdf", "png")]
    import json

    side = json.loads((tmp_path / "figs" / "coverage_point_maze.json").read_text())
    assert side["seeds"] == [0, 1] and side["scale"] == "smoke" and len(side["runs"]) == 4


def test_legend_follows_the_papers_method_order_and_reference_curves_share_one_entry():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from goalgan_core.study import plotting

    rows = [{"method": m, "seed": s, "dim": d, "coverage": 0.5}
            for m in ("uniform", "oracle-feasible", "gan-fit-all", "goal-gan") for s in (0, 1) for d in (2, 3)]
    final = pd.DataFrame(rows)
    ax = plotting.plot_coverage_vs_dim(final)
    paper = final.assign(coverage=0.9)
    for method in final["method"].unique():
        plotting.plot_reference_curve(ax, paper, method, x="dim", label=None)
    plotting.reference_legend_entry(ax, "dashed: paper")
    labels = ax.get_legend_handles_labels()[1]
    assert labels == ["Goal GAN (ours)", "GAN fit all", "Uniform Sampling", "Oracle (uniform feasible)",
                      "dashed: paper"]
    plt.close(ax.figure)


def test_a_labelled_reference_curve_names_the_papers_method_without_its_ours():
    """The paper's legends call Goal GAN "(ours)"; its dashed curve beside our solid run is the
    paper's, so its entry reads "Goal GAN (paper)" while every other method keeps its name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from goalgan_core.study import plotting

    curves = pd.DataFrame([{"method": m, "outer_iteration": i, "coverage": 0.1 * i}
                           for m in ("goal-gan", "uniform") for i in (0, 1, 2)])
    _, ax = plt.subplots()
    for method in ("goal-gan", "uniform"):
        plotting.plot_reference_curve(ax, curves, method)
    assert ax.get_legend_handles_labels()[1] == ["Goal GAN (paper)", "Uniform Sampling (paper)"]
    plt.close(ax.figure)


def test_saving_an_unchanged_figure_again_changes_no_file(tmp_path, monkeypatch):
    import json
    import time

    import matplotlib.pyplot as plt

    from goalgan_core.study import figure_files, figures

    def draw():
        fig, ax = plt.subplots()
        ax.plot([0, 1, 2], [0.1, 0.5, 0.4])
        return fig

    monkeypatch.setattr(figure_files, "git_revision", lambda: "a-revision")  # a committed tree's (not -dirty)
    figures.save(draw(), "f", tmp_path, {"what": "a curve"})
    before = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in tmp_path.iterdir()}
    time.sleep(1.1)  # a PDF creation date would differ now
    monkeypatch.setattr(figure_files, "git_revision", lambda: "another-revision")
    figures.save(draw(), "f", tmp_path, {"what": "a curve"})
    assert {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in tmp_path.iterdir()} == before
    figures.save(draw(), "f", tmp_path, {"what": "another curve"})  # a real change is written
    assert b"another curve" in (tmp_path / "f.json").read_bytes()
    fig, ax = plt.subplots()  # the same sidecar over a changed image names the revision that drew it
    ax.plot([0, 1, 2], [0.1, 0.2, 0.4])
    monkeypatch.setattr(figure_files, "git_revision", lambda: "a-third-revision")
    figures.save(fig, "f", tmp_path, {"what": "another curve"})
    assert json.loads((tmp_path / "f.json").read_text())["git_revision"] == "a-third-revision"
    # a sidecar recorded from an uncommitted tree gives way to a committed revision, image unchanged
    monkeypatch.setattr(figure_files, "git_revision", lambda: "a-third-revision-dirty")
    figures.save(fig, "f", tmp_path, {"what": "a dirty record"})
    monkeypatch.setattr(figure_files, "git_revision", lambda: "a-clean-revision")
    figures.save(fig, "f", tmp_path, {"what": "a dirty record"})
    assert json.loads((tmp_path / "f.json").read_text())["git_revision"] == "a-clean-revision"
