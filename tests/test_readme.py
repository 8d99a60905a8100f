"""The README is a user's entry: at most 120 lines, and its results table is what the committed
summaries give (``study.readme_table``), so it cannot go stale."""


def test_the_readmes_results_table_is_what_the_committed_summaries_give():
    from goalgan_core.study import readme_table
    from goalgan_core.study.figures import repo_root

    text = (repo_root() / "README.md").read_text()
    block = text.split(readme_table.BEGIN)[1].split(readme_table.END)[0].strip()
    assert block == readme_table.table(repo_root() / "paper_figures")
    assert len(text.splitlines()) <= 120  # a user's entry, not a journal


def test_docs_results_tables_are_what_the_committed_reports_give():
    from goalgan_core.study import results_doc
    from goalgan_core.study.figures import repo_root

    text = (repo_root() / "docs" / "results.md").read_text()
    tables = results_doc.tables(repo_root() / "paper_figures")
    for name, body in tables.items():
        assert results_doc.begin(name) in text, f"docs/results.md lost the markers of its {name} table"
        assert text.split(results_doc.begin(name))[1].split(results_doc.end(name))[0].strip() == body, name


def test_docs_ant_tables_of_the_seeds_are_what_the_committed_reports_give():
    from goalgan_core.study import results_doc
    from goalgan_core.study.figures import repo_root

    text = (repo_root() / "docs" / "ant.md").read_text()
    for name, body in results_doc.ant_tables(repo_root() / "paper_figures").items():
        assert results_doc.begin(name) in text, f"docs/ant.md lost the markers of its {name} table"
        assert text.split(results_doc.begin(name))[1].split(results_doc.end(name))[0].strip() == body, name
        assert not body.startswith("(no "), name  # the committed reports hold every table


def test_docs_benchmark_tables_are_what_the_committed_benchmark_jsons_give(tmp_path):
    from goalgan_core.study import benchmark_tables, results_doc
    from goalgan_core.study.figures import repo_root

    for page in ("performance.md", "ant.md"):
        text = (repo_root() / "docs" / page).read_text()
        for name, body in benchmark_tables.tables(repo_root() / "benchmarks", page).items():
            begin = results_doc.begin(name, benchmark_tables.BY)
            assert begin in text, f"docs/{page} lost the markers of its {name} table"
            assert text.split(begin)[1].split(results_doc.end(name))[0].strip() == body, name
    # a JSON that is not there says so instead of a table
    assert benchmark_tables.tables(tmp_path)["bench-ant"] == "(no ant_results.json: run its benchmark)"


def test_docs_fidelity_says_how_each_ablations_runs_were_computed():
    from goalgan_core.study import results_doc
    from goalgan_core.study.figures import repo_root

    text = (repo_root() / "docs" / "fidelity.md").read_text()
    body = text.split(results_doc.begin("ablations"))[1].split(results_doc.end("ablations"))[0].strip()
    assert body == results_doc.ablation_rows(repo_root() / "results" / "ablations")


def test_docs_fidelity_tables_the_ant_seeds_offsets_from_the_committed_report():
    from goalgan_core.study import results_doc
    from goalgan_core.study.figures import repo_root

    text = (repo_root() / "docs" / "fidelity.md").read_text()
    body = text.split(results_doc.begin("ant-paper-offsets"))[1].split(results_doc.end("ant-paper-offsets"))[0]
    assert body.strip() == results_doc.ant_offset_rows(repo_root() / "paper_figures")
    assert "| ant-maze | goal-gan |" in body


def test_the_offsets_table_averages_each_methods_seeds_and_gives_their_spread(tmp_path):
    import pandas as pd

    from goalgan_core.study.results_doc import ant_offset_rows

    (tmp_path / "paper").mkdir()
    pd.DataFrame({"task": ["ant-maze"] * 4, "method": ["goal-gan", "goal-gan", "goal-gan", "oracle"],
                  "seed": ["0", "1", "2", "0"], "above": ["+0.100", "+0.050", "-0.030", "-"]}
                 ).to_csv(tmp_path / "paper" / "ANT_SEEDS.csv", index=False)
    rows = ant_offset_rows(tmp_path).splitlines()
    # (0.10 + 0.05 - 0.03) / 3 = +0.040, spread 0.10 - (-0.03) = 0.130; the oracle row has no offset
    assert rows[2:] == ["| ant-maze | goal-gan | 0, 1, 2 | +0.100, +0.050, -0.030 | +0.040 | 0.130 |"]
    assert ant_offset_rows(tmp_path / "nothing") == "(no finished paper-budget Ant run)"


def test_the_ablations_table_groups_runs_by_ablation_and_scale(tmp_path):
    from goalgan_core.cli import main
    from goalgan_core.study.results_doc import ablation_rows

    for seed in (1, 0):
        assert main(["run", "--env", "point-nd", "--dim", "2", "--method", "uniform", "--scale", "smoke", "--seed",
                     str(seed), "--out", str(tmp_path / "my_switch/smoke/code/point-nd-2/uniform" / f"seed_{seed}"),
                     "--until-iteration", "0", "--no-progress"]) == 0
    rows = ablation_rows(tmp_path).splitlines()
    assert len(rows) == 3  # header, rule, one row: this process computes under the pin, on the chunked route
    assert rows[2].startswith("| my_switch | smoke | point-nd-2 | uniform | 2 | 0, 1 | pin ")
    assert "chunked" in rows[2]


def test_the_moved_table_sets_each_change_beside_the_seeds_spread():
    import pandas as pd

    from goalgan_core.study.results_doc import moved_table

    moved = pd.DataFrame({"scale": "quick", "task": "point-maze", "method": "goal-gan", "seed": [0, 1],
                          "stored_numerics": "native", "stored_route": "whole batch",
                          "stored_final": [0.9, 0.5], "stored_last10": [0.8, 0.5],
                          "recomputed_final": [0.8, 0.7], "recomputed_last10": [0.8, 0.6]})
    row = moved_table(moved).splitlines()[2]
    # means 0.700 -> 0.750: +0.050; seed 1 moved most (+0.2); recomputed seeds 0.70-0.80; last 10 +0.050
    assert row == ("| quick | point-maze | goal-gan | 0, 1 | native, whole batch | 0.700 -> 0.750 | +0.050 | +0.200 | "
                   "0.70-0.80 | +0.050 |")
    # a rerun under a changed default says so beside the numerics and route it was computed with
    moved["stored_defaults"] = ["teacher.riac_empty_mutation teacher.riac_progress", ""]
    assert moved_table(moved).splitlines()[2].split(" | ")[4] == (
        "native, whole batch; native, whole batch, older teacher.riac_empty_mutation, teacher.riac_progress")
