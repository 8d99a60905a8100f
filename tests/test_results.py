"""The run store, directly: atomic writes, what config.json records, array and metrics round trips,
and the one-line refusals that keep a run directory from being mixed up."""

import json
import shutil
import subprocess

import numpy as np
import pytest

from goalgan_core.errors import ResultsError
from goalgan_core.profiles import build_config
from goalgan_core.results import RunStore, _atomic_via_tmp, atomic_write_bytes, git_revision


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary_behind(tmp_path):
    path = tmp_path / "f.bin"
    atomic_write_bytes(path, b"old")

    def crash(tmp):
        with open(tmp, "wb") as handle:
            handle.write(b"half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _atomic_via_tmp(path, crash)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["f.bin"]


def test_config_json_records_the_config_versions_revision_and_machine(tmp_path):
    cfg = build_config("point-nd", dim=3, scale="smoke")
    store = RunStore(tmp_path / "run")
    stored, resuming = store.create(cfg, resume=False)
    assert stored == cfg and not resuming
    manifest = json.loads((tmp_path / "run" / "config.json").read_text())
    assert manifest["config"]["env"]["dim"] == 3 and store.read_config() == cfg
    assert {"python", "numpy", "torch", "mujoco"} <= set(manifest["versions"])
    assert manifest["git_revision"] and {"cpu", "cpu_kind", "blas", "torch_cpu_capability"} <= set(manifest["machine"])


@pytest.mark.slow
def test_a_run_recorded_without_its_cpu_kind_gets_a_resumed_entry_naming_it(tmp_path):
    """Two CPUs of one model name (an AVX2 and an AVX-512 AMD EPYC) read the same under the pin
    but for ``cpu_kind``, so a record without it cannot tell that a resume stayed on its machine."""
    from goalgan_core import numerics, run_experiment

    cfg = build_config("point-nd", dim=2, scale="smoke", profile="code")
    run_experiment(cfg, tmp_path / "run", until_iteration=1)
    store = RunStore(tmp_path / "run")
    manifest = store.read_manifest()
    del manifest["machine"]["cpu_kind"]
    (store.dir / "config.json").write_text(json.dumps(manifest))
    run_experiment(cfg, tmp_path / "run", resume=True, until_iteration=2)
    resumed = store.read_manifest()["resumed"]
    assert [(r["from_outer_iteration"], r["machine"]["cpu_kind"]) for r in resumed] == [(2, numerics.cpu_kind())]
    run_experiment(cfg, tmp_path / "run", resume=True, until_iteration=3)  # on the same kind: nothing more
    assert len(store.read_manifest()["resumed"]) == 1


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_a_checkout_is_dirty_for_changed_code_but_not_for_changed_docs_or_results(tmp_path):
    def git(*args):
        subprocess.run(["git", *args], cwd=tmp_path, check=True, capture_output=True)

    files = {"goalgan_core/envs/maze.py": "code", "docs/tasks.md": "prose", "README.md": "prose",
             "results/run/metrics.csv": "1", "paper_figures/fig.json": "{}", ".gitignore": "*.pt"}
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    git("init", "-q")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "c")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tmp_path, capture_output=True, text=True).stdout.strip()
    assert git_revision(tmp_path) == head
    for name in files:
        if not name.startswith("goalgan_core"):
            (tmp_path / name).write_text("changed")
    assert git_revision(tmp_path) == head
    (tmp_path / "goalgan_core/envs/maze.py").write_text("changed code")
    assert git_revision(tmp_path) == head + "-dirty"


def test_a_run_directory_is_not_overwritten_or_resumed_with_another_config(tmp_path):
    cfg = build_config("point-nd", dim=3, scale="smoke")
    store = RunStore(tmp_path / "run")
    store.create(cfg, resume=False)
    with pytest.raises(ResultsError, match="already holds a run; pass --resume"):
        RunStore(tmp_path / "run").create(cfg, resume=False)
    other = build_config("point-nd", dim=3, scale="smoke", overrides={"trpo.max_kl": "0.02"})
    with pytest.raises(ResultsError, match="different config") as err:
        RunStore(tmp_path / "run").create(other, resume=True)
    assert "trpo.max_kl" in str(err.value) and "\n" not in str(err.value)
    both = build_config("point-nd", dim=3, scale="smoke", overrides={"trpo.max_kl": "0.02", "trpo.chunk_rows": "0"})
    with pytest.raises(ResultsError, match="different config .trpo.max_kl"):  # not the route key sorted first
        RunStore(tmp_path / "run").create(both, resume=True)
    # the same config resumes; with no state saved yet, from the beginning
    assert RunStore(tmp_path / "run").create(cfg, resume=True) == (cfg, False)


def test_arrays_round_trip_exactly_and_the_same_contents_give_the_same_bytes(tmp_path):
    rng = np.random.default_rng(0)
    arrays = {"goals": rng.normal(size=(7, 2)), "labelled": rng.random(7) > 0.5, "attempts": np.arange(7)}
    a, b = RunStore(tmp_path / "a"), RunStore(tmp_path / "b")
    a.write_arrays("goals", 3, **arrays)
    b.write_arrays("goals", 3, **arrays)
    back = a.read_arrays("goals", 3)
    assert set(back) == set(arrays) and all(np.array_equal(back[k], arrays[k]) for k in arrays)
    assert back["labelled"].dtype == bool
    assert (tmp_path / "a/goals/iter_0003.npz").read_bytes() == (tmp_path / "b/goals/iter_0003.npz").read_bytes()
    with pytest.raises(ResultsError, match="not found; this iteration was not recorded"):
        a.read_arrays("goals", 4)


def test_metrics_keep_wall_time_apart_and_join_it_back(tmp_path):
    store = RunStore(tmp_path / "run")
    rows = [{"outer_iteration": i, "coverage": 0.1 * i, "wall_time_s": 5.0 + i} for i in range(3)]
    store.write_metrics(rows)
    assert "wall_time_s" not in __import__("pandas").read_parquet(store.metrics_path)
    back = store.read_metrics()
    assert back["coverage"].tolist() == [0.0, 0.1, 0.2] and back["wall_time_s"].tolist() == [5.0, 6.0, 7.0]
    rows[1]["wall_time_s"] = 99.0  # another machine's timing: the results file does not change
    before = store.metrics_path.read_bytes()
    store.write_metrics(rows)
    assert store.metrics_path.read_bytes() == before


def test_damaged_files_are_one_line_errors_that_say_what_to_do(tmp_path):
    store = RunStore(tmp_path / "run")
    store.create(build_config("point-nd", dim=2, scale="smoke"), resume=False)
    store.write_metrics([{"outer_iteration": 0, "coverage": 0.5}])
    store.metrics_path.write_bytes(b"not parquet")
    with pytest.raises(ResultsError, match="is corrupt .*rerun with --resume"):
        store.read_metrics()
    (tmp_path / "run" / "config.json").write_text("{")
    with pytest.raises(ResultsError, match="is corrupt \\(not valid JSON\\)"):
        store.read_config()


def test_a_config_stored_before_a_route_key_existed_reads_as_the_route_it_was_computed_with(tmp_path, capsys):
    """config.json written before ``trpo.products`` existed was computed on torch's products, not
    on today's default; resumed by today's command it keeps them (``config.ROUTE_KEYS``)."""
    cfg = build_config("point-nd", dim=2, scale="smoke")
    assert cfg.trpo.products == cfg.trpo.forward == "numpy"
    store = RunStore(tmp_path / "run")
    store.create(cfg, resume=False)
    manifest = json.loads((tmp_path / "run" / "config.json").read_text())
    del manifest["config"]["trpo"]["products"], manifest["config"]["trpo"]["forward"]
    (tmp_path / "run" / "config.json").write_text(json.dumps(manifest))
    assert store.read_config().trpo.products == store.read_config().trpo.forward == "torch"
    stored, _ = RunStore(tmp_path / "run").create(cfg, resume=True)
    assert stored.trpo.products == stored.trpo.forward == "torch"
    err = capsys.readouterr().err
    assert ("resumes with its own route (trpo.forward: stored 'torch', given 'numpy'; "
            "trpo.products: stored 'torch', given 'numpy')") in err


def test_a_resume_ignores_a_section_its_method_never_reads_and_not_one_it_does(tmp_path):
    """A teacher default changed between two stretches of a Goal GAN or uniform run does not stop
    it (its generator never reads the teacher section); for a teacher it does."""
    import json

    import goalgan_core
    from goalgan_core.errors import ResultsError

    for method, refused in (("uniform", False), ("covar-gmm", True)):
        cfg = goalgan_core.build_config("point-nd", method, dim=2, scale="smoke", profile="code")
        out = tmp_path / method
        goalgan_core.run_experiment(cfg, out, until_iteration=1)
        manifest = json.loads((out / "config.json").read_text())
        manifest["config"]["teacher"]["covar_components"] = [5, 6, 7]  # as stored under an older default
        (out / "config.json").write_text(json.dumps(manifest))
        if refused:
            with pytest.raises(ResultsError, match="teacher.covar_components"):
                RunStore(out).create(cfg, resume=True)
        else:
            kept, _ = RunStore(out).create(cfg, resume=True)
            assert kept.teacher.covar_components == (5, 6, 7)  # the run goes on with its own record
