"""Sweeps: a tiny grid completes, survives SIGKILL of the parent and a worker, stops its workers
when interrupted (SIGINT, or SIGTERM to the job), tolerates a second concurrent sweep on the same
directory, reports a failing run, and gives the same results on Ray."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from goalgan_core.cli import main
from goalgan_core.errors import ConfigError
from goalgan_core.results import BOOKKEEPING_FILES, RunStore
from goalgan_core.study.budget import budget_table, dry_run
from goalgan_core.study.grid import expand_grid, parse_seeds
from goalgan_core.study.results_tree import run_path
from goalgan_core.study.sweep import run_sweep

SCALE, PROFILE = "smoke", "code"
GRID = expand_grid(["point-nd"], ["goal-gan", "uniform"], [0, 1], dims=[2])
pytestmark = pytest.mark.xdist_group("sweep_reference")  # one worker computes the reference sweep

VOLATILE = {"timing.parquet", ".lock", ".progress.json", *BOOKKEEPING_FILES}


def result_files(root: Path) -> dict:
    """Every results file of every run (bytes), without the files that measure the machine."""
    files = {}
    for spec in GRID:
        path = run_path(root, SCALE, PROFILE, spec)
        for f in sorted(path.rglob("*")):
            if f.is_file() and f.name not in VOLATILE:
                files[str(f.relative_to(root))] = f.read_bytes()
    return files


def sweep_command(out: Path, jobs: int = 2) -> list[str]:
    return [sys.executable, "-m", "goalgan_core.cli", "sweep", "--envs", "point-nd", "--dims", "2",
            "--methods", "goal-gan", "uniform", "--seeds", "0-1", "--scale", SCALE, "--profile", PROFILE,
            "--out", str(out), "--jobs", str(jobs), "--no-progress"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    report = run_sweep(GRID, SCALE, PROFILE, out, jobs=2, progress=False, log=lambda _: None)
    assert len(report.done) == len(GRID) and not report.failed
    return out


def test_seed_ranges_and_grid():
    assert parse_seeds("0-3,7") == [0, 1, 2, 3, 7] and parse_seeds("5") == [5]
    with pytest.raises(ConfigError, match="range like 0-9"):
        parse_seeds("three")
    with pytest.raises(ConfigError, match="unknown"):
        expand_grid(["moon"], ["goal-gan"], [0])
    assert len(expand_grid(["point-maze", "point-nd"], ["goal-gan", "uniform"], [0, 1], dims=[2, 3])) == 12


@pytest.mark.slow
def test_tiny_sweep_completes_with_budget_and_a_second_call_skips_everything(reference, capsys):
    for spec in GRID:
        metrics = RunStore(run_path(reference, SCALE, PROFILE, spec)).read_metrics()
        assert metrics["outer_iteration"].max() == 4
    table = budget_table(GRID, SCALE, PROFILE, reference)
    total = table[table["env"] == "total"].iloc[0]
    assert total["runs"] == 4 and total["env_steps"] > 0 and total["cpu_s"] > 0 and total["wall_s"] > 0
    report = run_sweep(GRID, SCALE, PROFILE, reference, jobs=2, progress=False, log=lambda _: None)
    assert len(report.skipped) == len(GRID) and not report.done
    plan, seconds = dry_run(GRID, SCALE, PROFILE, reference)
    assert set(plan["state"]) == {"done"} and seconds == 0


def worker_mid_run(parent: subprocess.Popen, out: Path, first: int = 1) -> tuple[int, Path]:
    """(pid, run directory) of a sweep worker in the middle of a run: stored iterations first..3 of 4."""
    deadline = time.time() + 120
    while time.time() < deadline and parent.poll() is None:
        for spec in GRID:
            path = run_path(out, SCALE, PROFILE, spec)
            try:
                progress = json.loads((path / ".progress.json").read_text())
                pid = json.loads((path / ".lock").read_text())["pid"]
            except (FileNotFoundError, json.JSONDecodeError, KeyError):
                continue
            if first <= progress["iteration"] < progress["total"]:
                return pid, path
        time.sleep(0.05)
    raise AssertionError("no run was caught mid-way")


@pytest.mark.slow
def test_killed_sweep_resumes_to_identical_results(reference, tmp_path):
    out = tmp_path / "killed"
    parent = subprocess.Popen(sweep_command(out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    victim, _ = worker_mid_run(parent, out)
    os.kill(parent.pid, signal.SIGKILL)
    os.kill(victim, signal.SIGKILL)
    parent.wait()
    rerun = subprocess.run(sweep_command(out), capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    assert result_files(out) == result_files(reference)


@pytest.mark.slow
@pytest.mark.parametrize("how", ["SIGINT to the sweep", "SIGTERM to its process group"])
def test_an_interrupted_sweep_stops_its_workers_mid_run_and_resumes_to_identical_results(reference, tmp_path, how):
    out = tmp_path / "interrupted"
    # SIGINT at its default in the sweep, even where the suite runs with it ignored (a shell's
    # background job without job control), so that Python turns it into KeyboardInterrupt; a
    # session of its own, so that the group is the sweep and its workers
    parent = subprocess.Popen(sweep_command(out, jobs=1), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), start_new_session=True)
    worker, path = worker_mid_run(parent, out, first=0)
    if how == "SIGINT to the sweep":
        os.kill(parent.pid, signal.SIGINT)  # the sweep's process alone, as `kill -INT PID` does
    else:
        os.killpg(parent.pid, signal.SIGTERM)  # every process of the job, as a batch scheduler does
    stderr = parent.communicate(timeout=60)[1]
    assert parent.returncode == 130 and "continue with the same command" in stderr, stderr
    with pytest.raises(ProcessLookupError):  # the worker ended with the sweep ...
        os.kill(worker, 0)
    stored = RunStore(path).read_metrics()["outer_iteration"].max()
    assert stored < 4  # ... before finishing its run,
    assert not (path / "error.txt").exists() and "interrupted" in (path / "run.log").read_text()  # not an error
    assert json.loads((path / "budget.json").read_text())["attempts"] == 1  # the attempt is booked
    rerun = subprocess.run(sweep_command(out), capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    assert result_files(out) == result_files(reference)


@pytest.mark.slow
def test_two_concurrent_sweeps_on_one_directory(reference, tmp_path):
    out = tmp_path / "shared"
    first = subprocess.Popen(sweep_command(out, jobs=1), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    second = subprocess.Popen(sweep_command(out, jobs=1), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert first.wait(timeout=600) == 0 and second.wait(timeout=600) == 0
    assert result_files(out) == result_files(reference)
    for spec in GRID:  # each run was executed exactly once
        log = (run_path(out, SCALE, PROFILE, spec) / "run.log").read_text()
        assert log.count("--- ") == 1


@pytest.mark.slow
def test_a_failing_run_is_reported_and_the_others_finish(tmp_path, capsys):
    broken = run_path(tmp_path, SCALE, PROFILE, GRID[0])
    broken.mkdir(parents=True)
    (broken / "config.json").write_text("{not json")
    code = main(sweep_command(tmp_path)[3:])
    err = capsys.readouterr().err
    assert code == 1 and "run failed: point-nd-2/goal-gan/seed_0" in err and "corrupt" in err
    assert "config.json is corrupt" in (broken / "error.txt").read_text()
    assert (broken / "run.log").exists()
    for spec in GRID[1:]:
        assert RunStore(run_path(tmp_path, SCALE, PROFILE, spec)).read_metrics()["outer_iteration"].max() == 4


@pytest.mark.slow
def test_ray_executor_gives_the_local_results(reference, tmp_path):
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        report = run_sweep(GRID, SCALE, PROFILE, tmp_path, executor="ray", jobs=2, progress=False, log=lambda _: None)
    finally:
        ray.shutdown()
    assert len(report.done) == len(GRID) and not report.failed
    assert result_files(tmp_path) == result_files(reference)


@pytest.mark.slow
def test_a_sweep_stopped_by_its_stop_condition_continues_to_the_uninterrupted_results(reference, tmp_path, capsys):
    assert main(sweep_command(tmp_path)[3:] + ["--until-iteration", "2"]) == 0
    assert "4 stopped by the stop condition" in capsys.readouterr().out
    for spec in GRID:
        assert RunStore(run_path(tmp_path, SCALE, PROFILE, spec)).read_metrics()["outer_iteration"].max() == 2
    assert main(sweep_command(tmp_path)[3:]) == 0
    assert result_files(tmp_path) == result_files(reference)


@pytest.mark.slow
def test_a_sweep_past_its_deadline_starts_nothing(tmp_path):
    report = run_sweep(GRID, SCALE, PROFILE, tmp_path, jobs=1, progress=False, log=lambda _: None,
                       deadline=time.time() - 1)
    assert len(report.stopped) == len(GRID) and not report.done and not list(tmp_path.rglob("config.json"))


@pytest.mark.slow
def test_ray_tasks_get_the_cpus_and_threads_they_ask_for(monkeypatch):
    ray = pytest.importorskip("ray")
    from goalgan_core.study.executors import ray_task_options
    from goalgan_core.threads import THREADS_VAR

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        @ray.remote
        def probe():
            return ray.get_runtime_context().get_assigned_resources().get("CPU"), os.environ.get(THREADS_VAR)

        assert ray.get(probe.options(**ray_task_options(2)).remote()) == (2.0, "2")
        assert ray.get(probe.options(**ray_task_options(1)).remote()) == (1.0, "1")
        monkeypatch.setenv("PYTHONPATH", "/some/where")  # a module:factory task's module travels along
        assert ray_task_options(1)["runtime_env"]["env_vars"]["PYTHONPATH"] == "/some/where"
    finally:
        ray.shutdown()


@pytest.mark.slow
def test_progress_lines_count_runs_and_project_the_time_left(reference, tmp_path):
    """Two finished runs copied in, two to go: the status lines say k/4 done and the time left,
    projected from the finished runs' measured seconds per iteration."""
    import shutil

    for spec in GRID[:2]:
        shutil.copytree(run_path(reference, SCALE, PROFILE, spec), run_path(tmp_path, SCALE, PROFILE, spec))
    lines = []
    report = run_sweep(GRID, SCALE, PROFILE, tmp_path, jobs=1, log=lines.append, refresh=0.0)
    assert len(report.skipped) == 2 and len(report.done) == 2
    status = [line for line in lines if " running, " in line]
    assert status and all(line.split(" done,")[0] in ("2/4", "3/4") for line in status)
    assert all(re.search(r", about \d+ min left", line) for line in status)


def test_a_new_run_projects_its_first_training_iteration_at_the_sweeps_projection(tmp_path):
    """A new run's iteration 0 only evaluates, so its duration says nothing of the training
    iterations: with a minute to its deadline and the sweep's projection of an hour an iteration,
    the worker stores iteration 0 and starts no other; without a projection it trains on."""
    from goalgan_core.study.worker import execute_run

    spec = GRID[0]
    stopped = execute_run(spec, SCALE, PROFILE, str(tmp_path / "a"), deadline=time.time() + 60,
                          expected_seconds=3600.0)
    assert (stopped["status"], stopped["by"]) == ("stopped", "deadline")
    assert list(RunStore(run_path(tmp_path / "a", SCALE, PROFILE, spec)).read_metrics()["outer_iteration"]) == [0]
    trained = execute_run(spec, SCALE, PROFILE, str(tmp_path / "b"), until_iteration=2, deadline=time.time() + 60)
    assert (trained["status"], trained["by"]) == ("stopped", "until_iteration")
    assert list(RunStore(run_path(tmp_path / "b", SCALE, PROFILE, spec)).read_metrics()["outer_iteration"]) == [0, 1, 2]


def test_a_sweep_starts_no_run_whose_next_iteration_would_end_after_the_deadline(tmp_path, monkeypatch):
    """The first run, projected at an hour an iteration, does not fit in the minute left: it is not
    started, and neither is any run after it, though they would fit (the grid keeps its order); no
    run directory is made, and every run is reported as stopped by the stop condition."""
    import goalgan_core.study.sweep as sweep_module

    monkeypatch.setattr(sweep_module, "seconds_per_iteration",
                        lambda specs, *a: {s: 3600.0 if s == specs[0] else 0.0 for s in specs})
    report = run_sweep(GRID, SCALE, PROFILE, tmp_path, jobs=1, progress=False, log=lambda _: None,
                       deadline=time.time() + 60)
    assert len(report.stopped) == len(GRID) and not report.done and not list(tmp_path.rglob("config.json"))


class _ScriptedPool:
    """An in-process stand-in for the sweep's executor: each submitted run at once returns the
    next scripted result, and the specs submitted are recorded."""

    def __init__(self, results: list[dict]) -> None:
        self.results, self.submitted = list(results), []

    def submit(self, spec, *args):
        self.submitted.append(spec)
        return len(self.submitted) - 1

    def wait(self, handles, timeout):
        return list(handles), []

    def result(self, handle):
        return self.results[handle]

    def interrupt(self, handles):
        pass

    def close(self):
        pass


def test_a_sweep_starts_no_run_after_one_the_deadline_stopped(tmp_path, monkeypatch):
    """Every run is projected to fit (0 s an iteration), but the first one comes back stopped by
    the deadline: the runs after it are not started, though a new run's first iteration might
    fit in what is left, and all are reported as stopped. A run stopped by ``until_iteration``
    leaves the rest of the grid to run."""
    import goalgan_core.study.sweep as sweep_module

    monkeypatch.setattr(sweep_module, "seconds_per_iteration", lambda specs, *a: {s: 0.0 for s in specs})
    by_deadline = _ScriptedPool([{"status": "stopped", "by": "deadline"}])
    monkeypatch.setattr(sweep_module, "LocalExecutor", lambda jobs, threads: by_deadline)
    report = run_sweep(GRID, SCALE, PROFILE, tmp_path, jobs=1, progress=False, log=lambda _: None,
                       deadline=time.time() + 600)
    assert by_deadline.submitted == GRID[:1]
    assert report.stopped == GRID and not report.done

    by_count = _ScriptedPool([{"status": "stopped", "by": "until_iteration"}] * len(GRID))
    monkeypatch.setattr(sweep_module, "LocalExecutor", lambda jobs, threads: by_count)
    report = run_sweep(GRID, SCALE, PROFILE, tmp_path, jobs=1, progress=False, log=lambda _: None,
                       until_iteration=1, deadline=time.time() + 600)
    assert by_count.submitted == GRID and report.stopped == GRID
