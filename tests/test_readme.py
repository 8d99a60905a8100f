"""The README is a user's entry: at most 120 lines, and its results table is what the committed
summaries give (``study.readme_table``), so it cannot go stale."""


def test_the_readmes_results_table_is_what_the_committed_summaries_give():
    from goalgan_core.study import readme_table
    from goalgan_core.study.figures import repo_root

    text = (repo_root() / "README.md").read_text()
    block = text.split(readme_table.BEGIN)[1].split(readme_table.END)[0].strip()
    assert block == readme_table.table(repo_root() / "paper_figures")
    assert len(text.splitlines()) <= 120  # a user's entry, not a journal
