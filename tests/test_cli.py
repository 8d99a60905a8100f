"""CLI: bad input exits non-zero with one line (no traceback) and leaves existing results intact."""

import os
import subprocess
import sys

import pytest

from goalgan_core.cli import main


def _run(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.err.strip()


@pytest.mark.parametrize("argv, message", [
    (["run", "--env", "moon", "--out", "x"], "env 'moon' is unknown; choose one of point-maze"),
    (["run", "--env", "nosuchmodule:make", "--out", "x"], "cannot import 'make' from module 'nosuchmodule'"),
    (["run", "--env", "point-maze", "--method", "magic", "--out", "x"], "run.method='magic' is unknown"),
    (["run", "--env", "point-maze", "--method", "nosuchmodule:make", "--out", "x"], "cannot import 'make'"),
    (["run", "--env", "point-maze", "--seed", "one", "--out", "x"], "invalid int value: 'one'"),
    (["run", "--env", "point-maze", "--set", "trpo.max_kl=5", "--out", "x"], "trpo.max_kl=5.0 must be in (0, 1)"),
    (["run", "--env", "point-maze", "--set", "trpo.bogus=1", "--out", "x"], "unknown key 'bogus'"),
    (["run", "--env", "point-maze", "--set", "novalue", "--out", "x"], "must look like section.key=value"),
    (["run", "--env", "point-maze", "--set", "policy.hidden_sizes=a,b", "--out", "x"], "must be an integer"),
    (["run", "--env", "point-nd", "--dim", "11", "--out", "x"], "env.dim=11 must be in [2, 10]"),
    (["run", "--env", "maze", "--out", "x"], "needs a maze file"),
    (["run", "--env", "point-maze"], "the following arguments are required: --out"),
    (["run", "--env", "point-maze", "--seed", "-3", "--out", "x"], "run.seed=-3 must be a non-negative integer"),
])
def test_bad_arguments_give_one_line_errors(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, err = _run(capsys, *argv)
    assert code == 2
    assert err.startswith("goalgan: error:") and message in err and "\n" not in err
    assert not (tmp_path / "x").exists()  # nothing created for a rejected command


def test_malformed_maze_file_is_reported_with_file_and_line(capsys, tmp_path):
    maze = tmp_path / "my_maze.txt"
    maze.write_text("#####\n#S..#\n#..\n#####\n")
    code, err = _run(capsys, "run", "--env", "maze", "--maze-file", str(maze), "--out", str(tmp_path / "run"))
    assert code == 2 and f"{maze}:3:" in err and "\n" not in err
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
def test_user_maze_file_runs(capsys, tmp_path):
    maze = tmp_path / "my_maze.txt"
    maze.write_text("; a small loop\ncell_size = 1.5\n#####\n#...#\n#.#.#\n#S..#\n#####\n")
    code, _ = _run(capsys, "run", "--env", "maze", "--maze-file", str(maze), "--scale", "smoke",
                   "--set", "run.outer_iterations=1", "--out", str(tmp_path / "run"), "--no-progress")
    assert code == 0 and (tmp_path / "run" / "metrics.parquet").exists()


@pytest.mark.slow
def test_existing_run_needs_resume_and_is_not_damaged(capsys, tmp_path):
    out = str(tmp_path / "run")
    args = ["run", "--env", "point-maze", "--scale", "smoke", "--set", "run.outer_iterations=1", "--out", out,
            "--no-progress"]
    assert _run(capsys, *args)[0] == 0
    before = {p: os.path.getmtime(os.path.join(out, p)) for p in ("config.json", "metrics.parquet")}
    code, err = _run(capsys, *args)
    assert code == 2 and "already holds a run; pass --resume" in err
    code, err = _run(capsys, *args[:-3], "--set", "run.seed=5", "--out", out, "--resume")
    assert code == 2 and "different config" in err
    after = {p: os.path.getmtime(os.path.join(out, p)) for p in before}
    assert before == after
    assert _run(capsys, *args, "--resume")[0] == 0  # finished run: resume is a no-op


def test_unwritable_output_directory(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    code, err = _run(capsys, "run", "--env", "point-maze", "--scale", "smoke", "--out", str(blocker / "run"))
    assert code == 2 and "choose a writable --out" in err
    code, err = _run(capsys, "run", "--env", "point-maze", "--scale", "smoke", "--out", str(blocker))
    assert code == 2 and "is a file, not a directory" in err
    assert blocker.read_text() == "not a directory"


def test_corrupt_results_file_is_reported(capsys, tmp_path):
    out = tmp_path / "run"
    assert _run(capsys, "run", "--env", "point-maze", "--scale", "smoke", "--set", "run.outer_iterations=1",
                "--out", str(out), "--no-progress")[0] == 0
    (out / "state.pt").write_bytes(b"garbage")
    code, err = _run(capsys, "run", "--env", "point-maze", "--scale", "smoke", "--set", "run.outer_iterations=1",
                     "--out", str(out), "--resume")
    assert code == 2 and "state.pt is corrupt" in err
    (out / "config.json").write_text("{not json")
    code, err = _run(capsys, "show", str(out))
    assert code == 2 and "config.json is corrupt" in err


@pytest.mark.slow
def test_console_script_entry_point_exits_nonzero_without_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "goalgan_core.cli", "run", "--env", "nope", "--out", "x"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_an_unknown_value_of_a_method_setting_is_a_one_line_error(capsys, tmp_path):
    code, err = _run(capsys, "run", "--env", "point-maze", "--method", "sagg-riac", "--set", "sagg.competence=dist",
                     "--out", str(tmp_path / "x"))
    assert code == 2 and "sagg.competence='dist' is unknown" in err and "\n" not in err


@pytest.mark.slow
def test_reproduce_recomputes_a_run_bit_for_bit_and_names_the_first_differing_iteration(capsys, tmp_path):
    from goalgan_core.results import RunStore

    run = tmp_path / "run"
    assert main(["run", "--env", "point-nd", "--dim", "2", "--scale", "smoke", "--profile", "code", "--seed", "2",
                 "--out", str(run), "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["reproduce", str(run), "--out", str(tmp_path / "again"), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "same numerics (" in out and "identical: the metrics of outer iterations 0-4 match bit for bit" in out
    import shutil

    shutil.copytree(run, tmp_path / "unaltered")
    store = RunStore(run)  # a stored run from "another machine": coverage differs from iteration 3
    rows = store.read_metrics().to_dict("records")
    rows[3]["coverage"] += 1e-12
    store.write_metrics(rows)
    assert main(["reproduce", str(run), "--no-progress"]) == 1
    out = capsys.readouterr().out
    assert "differs from outer iteration 3 on (of 0-4): coverage" in out and "on the same kind of machine" in out
    # two runs side by side (--jobs 2, one spawned process each): each verdict as alone, in the order given
    assert main(["reproduce", str(run), str(tmp_path / "unaltered"), "--jobs", "2", "--no-progress"]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith(f"{run}: ") and "differs from outer iteration 3 on" in lines[0]
    assert lines[1].startswith(f"{tmp_path / 'unaltered'}: ") and "identical" in lines[1]
    assert lines[2] == "reproduced 2 runs: 1 identical, 1 differ"


@pytest.mark.slow
def test_spot_check_of_the_cheapest_shipped_goal_gan_run_prints_a_verdict(capsys, tmp_path):
    """What `make figures` ends with, on the runs committed in results/: the first outer
    iteration of the cheapest Goal GAN run recomputed from its seed. The verdict says first
    whether it was stored with this process's numerics; bit for bit where they and the CPU kind
    match, elsewhere it names the iteration, the seeds' spread and both machines."""
    import re

    from goalgan_core.study.figures import repo_root
    from goalgan_core.study.reproduce import shipped_runs

    shipped = shipped_runs(repo_root() / "results", "goal-gan")
    assert shipped, "results/ holds no Goal GAN run"
    code = main(["reproduce", "--shipped", str(repo_root() / "results"), "--method", "goal-gan", "--cheapest", "1",
                 "--until-iteration", "0", "--out", str(tmp_path), "--no-progress"])
    out = capsys.readouterr().out
    assert out.startswith(f"{shipped[0]}: ") and "goal-gan" in str(shipped[0])
    verdict = re.search(r": (same|other) numerics \(.*\); (identical: the metrics of outer iterations 0-0 match bit for "
                        r"bit|differs from outer iteration 0 on \(of 0-0\): .*(stored on .* recomputed on|does not "
                        r"record its machine|on the same kind of machine))", out)
    assert verdict and code == (0 if verdict.group(2).startswith("identical") else 1)
