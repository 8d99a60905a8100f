"""End-to-end runs at smoke scale: determinism, resume equivalence, learning, stored artefacts."""

import json

import numpy as np
import pandas as pd
import pytest

import goalgan_core
from goalgan_core.profiles import build_config
from goalgan_core.experiment import run_experiment
from goalgan_core.errors import ResultsError
from goalgan_core.results import RunStore

VOLATILE = ["wall_time_s"]


def _metrics(df):
    return df.drop(columns=VOLATILE).reset_index(drop=True)


@pytest.fixture(scope="module")
def smoke_cfg():
    return build_config("point-maze", "goal-gan", seed=3, scale="smoke", profile="supplement")


def _run_files(path):
    """Every file of a run directory (bytes), metrics without their wall-clock column."""
    files = {f.relative_to(path).as_posix(): f.read_bytes() for f in sorted(path.rglob("*"))
             if f.is_file() and f.name not in ("metrics.parquet", "timing.parquet")}
    return files, _metrics(RunStore(path).read_metrics())


@pytest.mark.slow
@pytest.mark.parametrize("env", ["point-maze", "ant-maze"])
def test_a_run_in_chunks_ends_bit_identical_to_an_uninterrupted_one(env, tmp_path, capsys):
    from goalgan_core.cli import main

    args = ["run", "--env", env, "--scale", "smoke", "--profile", "code", "--seed", "1", "--no-progress"]
    assert main(args + ["--out", str(tmp_path / "full")]) == 0
    assert main(args + ["--out", str(tmp_path / "cut"), "--until-iteration", "1"]) == 0
    assert "stopped at 1 of " in capsys.readouterr().out
    assert main(args + ["--out", str(tmp_path / "cut"), "--resume", "--until-iteration", "2"]) == 0
    assert main(args + ["--out", str(tmp_path / "cut"), "--resume"]) == 0
    full, cut = _run_files(tmp_path / "full"), _run_files(tmp_path / "cut")
    assert full[0].keys() == cut[0].keys() and all(full[0][k] == cut[0][k] for k in full[0] if k != "config.json")
    pd.testing.assert_frame_equal(full[1], cut[1])


@pytest.mark.slow
def test_a_run_resumes_with_the_route_it_started_with(tmp_path, capsys):
    """A run stored with the whole-batch TRPO path (``trpo.chunk_rows = 0``, a route key), resumed
    by the same command without that --set, goes on with its own path: it ends bit-identical to an
    uninterrupted whole-batch run, not to the chunked path it would get when new."""
    from goalgan_core.cli import main

    args = ["run", "--env", "point-nd", "--dim", "2", "--scale", "smoke", "--seed", "2", "--no-progress"]
    whole = ["--set", "trpo.chunk_rows=0"]
    assert main(args + whole + ["--out", str(tmp_path / "whole")]) == 0
    assert main(args + ["--out", str(tmp_path / "chunked")]) == 0
    assert main(args + whole + ["--out", str(tmp_path / "cut"), "--until-iteration", "1"]) == 0
    capsys.readouterr()
    assert main(args + ["--out", str(tmp_path / "cut"), "--resume"]) == 0
    assert "resumes with its own route (trpo.chunk_rows: stored 0, given 8192)" in capsys.readouterr().err
    whole_run, cut, chunked = (_run_files(tmp_path / name) for name in ("whole", "cut", "chunked"))
    pd.testing.assert_frame_equal(whole_run[1], cut[1])
    assert not whole_run[1].equals(chunked[1])  # the routes do give other numbers
    assert json.loads((tmp_path / "cut" / "config.json").read_text())["config"]["trpo"]["chunk_rows"] == 0


@pytest.mark.slow
def test_a_deadline_starts_no_iteration_that_would_end_after_it(smoke_cfg, tmp_path):
    import time

    metrics = run_experiment(smoke_cfg, tmp_path / "r", deadline=time.time() - 1)
    assert list(metrics["outer_iteration"]) == [0]  # iteration 0 is measured, no outer iteration started
    resumed = run_experiment(smoke_cfg, tmp_path / "r", resume=True)
    pd.testing.assert_frame_equal(_metrics(resumed), _metrics(run_experiment(smoke_cfg)))


@pytest.mark.slow
def test_resume_drops_metrics_rows_past_the_saved_state(smoke_cfg, tmp_path):
    run_experiment(smoke_cfg, tmp_path / "r", until_iteration=2)
    store = RunStore(tmp_path / "r")
    rows = store.read_metrics().to_dict("records")
    store.write_metrics(rows + [dict(rows[-1], outer_iteration=3, coverage=-1.0)])  # a row without state
    resumed = run_experiment(smoke_cfg, tmp_path / "r", resume=True)
    assert (resumed["coverage"] >= 0).all() and list(resumed["outer_iteration"]) == [0, 1, 2, 3, 4]


@pytest.mark.slow
def test_run_directory_holds_config_metrics_goals_maps_and_checkpoints(smoke_cfg, tmp_path):
    run_experiment(smoke_cfg, tmp_path / "run")
    store = RunStore(tmp_path / "run")
    manifest = json.loads((tmp_path / "run" / "config.json").read_text())
    assert goalgan_core.ExperimentConfig.from_dict(manifest["config"]) == smoke_cfg
    assert manifest["versions"]["torch"] and manifest["git_revision"]
    metrics = store.read_metrics()
    for col in ["outer_iteration", "coverage", "env_steps", "wall_time_s", "n_goals", "frac_low", "frac_goid",
                "frac_high", "replay_size"]:
        assert col in metrics
    assert list(metrics["outer_iteration"]) == list(range(smoke_cfg.run.outer_iterations + 1))
    goals = store.read_arrays("goals", 1)
    assert goals["goals"].shape[0] == metrics["n_goals"].iloc[1]
    assert set(goals) == {"goals", "attempts", "mean_return", "labelled", "goid"}
    cov = store.read_arrays("coverage", 0)
    assert cov["success_rate"].mean() == pytest.approx(metrics["coverage"].iloc[0])
    policy = goalgan_core.load_policy(tmp_path / "run")
    assert policy.act(np.zeros(4), np.array([1.0, 0.0])).shape == (2,)
    assert policy.act(np.zeros((5, 4)), np.zeros((5, 2))).shape == (5, 2)


@pytest.mark.slow
@pytest.mark.parametrize("env, method, dim", [("point-maze", "uniform", None), ("multi-path-maze", "goal-gan", None),
                                              ("point-nd", "goal-gan", 3)])
def test_smoke_runs_of_other_envs_and_methods(env, method, dim):
    from goalgan_core.tasks import make_task

    cfg = build_config(env, method, seed=0, scale="smoke", dim=dim)
    df = run_experiment(cfg)
    # coverage = mean over the test goals of k_g / n_rollouts: a multiple of 1 / (goals x rollouts)
    cells = len(make_task(cfg.env, cfg.eval).test_goals()) * cfg.eval.n_rollouts
    assert len(df) == 5
    np.testing.assert_allclose(df["coverage"] * cells, np.round(df["coverage"] * cells), atol=1e-9)


def _files(root):
    return {p.relative_to(root): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.mark.slow
def test_same_config_and_seed_give_byte_identical_run_directories(smoke_cfg, tmp_path):
    """Two runs of one config and seed (a resumed run: test_a_run_in_chunks_...), and another seed."""
    a = run_experiment(smoke_cfg, tmp_path / "a")
    run_experiment(smoke_cfg, tmp_path / "b")
    a_files, b_files = _files(tmp_path / "a"), _files(tmp_path / "b")
    assert set(a_files) == set(b_files)
    differing = sorted(str(k) for k in a_files if a_files[k] != b_files[k])
    assert differing == ["timing.parquet"]  # wall-clock times only
    metrics = RunStore(tmp_path / "b").read_metrics()
    assert "wall_time_s" in metrics and metrics["wall_time_s"].is_monotonic_increasing
    other = run_experiment(build_config("point-maze", "goal-gan", seed=4, scale="smoke", profile="supplement"))
    assert not np.allclose(a["env_steps"], other["env_steps"])


ENV_IDS_AND_RUNS = [("goalgan/PointMaze-v0", "point-maze", {}), ("goalgan/MultiPathMaze-v0", "multi-path-maze", {}),
                    ("goalgan/Maze-v0", "maze", {"maze_file": "MAZE"}), ("goalgan/PointND-v0", "point-nd", {"dim": 3}),
                    ("goalgan/FreeAnt-v0", "free-ant", {}), ("goalgan/AntMaze-v0", "ant-maze", {})]


@pytest.mark.slow
@pytest.mark.parametrize("env_id, env, kwargs", ENV_IDS_AND_RUNS, ids=[e[0] for e in ENV_IDS_AND_RUNS])
def test_a_trained_policy_steps_in_the_gymnasium_env_of_its_task(env_id, env, kwargs, tmp_path):
    """Under the supplement profile (the Ant observes the vector to the goal and its length too);
    the code profile's runs replay their stored coverage exactly (test_policy_env.py)."""
    profile = "supplement"
    if "maze_file" in kwargs:
        maze = tmp_path / "maze.txt"
        maze.write_text("#####\n#...#\n###.#\n#S..#\n#####\n")
        kwargs = {"maze_file": str(maze)}
    cfg = build_config(env, "uniform", seed=0, scale="smoke", profile=profile, overrides={"run.outer_iterations": "1"},
                       **kwargs)
    run_experiment(cfg, tmp_path / "run")
    policy = goalgan_core.load_policy(tmp_path / "run")
    gym_env = policy.make_env()
    obs, _ = gym_env.reset(seed=0)
    for _ in range(3):
        action = policy.act(obs["observation"], obs["desired_goal"])
        assert action.shape == gym_env.action_space.shape and np.isfinite(action).all()
        obs, *_ = gym_env.step(action)
    batch = policy.act(np.stack([obs["observation"]] * 4), np.stack([obs["desired_goal"]] * 4))
    assert batch.shape == (4, *gym_env.action_space.shape)


@pytest.mark.slow
def test_a_run_kept_without_checkpoints_gives_its_last_policy(tmp_path):
    import shutil

    cfg = build_config("point-nd", "uniform", seed=0, scale="smoke", dim=2, overrides={"run.outer_iterations": "2"})
    run_experiment(cfg, tmp_path / "run")
    obs, goal = np.full((5, 4), 0.3), np.full((5, 2), 1.0)
    rng = np.random.default_rng(0)
    obs[:, :2] += rng.standard_normal((5, 2))
    from_checkpoint = goalgan_core.load_policy(tmp_path / "run").act(obs, goal)  # the checkpoint of iteration 2
    shutil.rmtree(tmp_path / "run" / "checkpoints")  # as the stored runs of results/ are kept
    assert np.array_equal(goalgan_core.load_policy(tmp_path / "run").act(obs, goal), from_checkpoint)
    assert np.array_equal(goalgan_core.load_policy(tmp_path / "run", iteration=2).act(obs, goal), from_checkpoint)
    with pytest.raises(ResultsError, match="no policy checkpoint for iteration 1"):
        goalgan_core.load_policy(tmp_path / "run", iteration=1)


def test_pretraining_states_in_episode_order_follow_one_episode_at_a_time():
    from goalgan_core.experiment import Experiment

    seen = {}
    for order in ("time", "episode"):
        cfg = build_config("point-maze", "goal-gan", seed=0, scale="smoke", profile="code",
                           overrides={"goals.init_state_order": order})
        exp = Experiment(cfg)
        def record(visited, rng, order=order):
            seen[order] = visited
            return {}

        exp.generator.initialize = record
        exp.initialize()
    n_starts = 1000 // exp.task.horizon + 2  # the episodes' start points come first
    window = exp.task.horizon // 2  # within the first slot's first episode (the untrained policy rarely succeeds)
    for order, visited in seen.items():
        steps = np.linalg.norm(np.diff(visited[n_starts:n_starts + window], axis=0), axis=1)
        seen[order] = steps.max()
    max_step = exp.cfg.env.v_max * 0.02 * np.sqrt(2)  # v_max per axis for one 0.02 s step
    assert seen["episode"] <= max_step + 1e-9 < seen["time"]


def test_fresh_test_goals_and_uniform_replay_states_are_drawn_as_asked():
    from goalgan_core.experiment import Experiment

    cfg = build_config("point-nd", "goal-gan", seed=0, scale="smoke", profile="code", dim=3,
                       overrides={"eval.fresh_goals": "true", "eval.n_rollouts": "1", "goals.replay_on_policy": "300",
                                  "goals.replay_state_source": "uniform"})
    exp = Experiment(cfg)
    exp.start()
    first = exp.last_coverage.test_goals
    row = exp.step()
    second = exp.last_coverage.test_goals
    assert first.shape == second.shape == (cfg.eval.n_goals, 3) and not np.allclose(first, second)
    assert exp.task.is_feasible(second).all()
    assert row["teacher_env_steps_iter"] >= 300  # the replay's states came from rollouts of their own


@pytest.mark.slow
def test_blas_is_held_at_one_thread_during_a_run_and_left_alone_on_import(smoke_cfg):
    import subprocess
    import sys

    import threadpoolctl

    probe = ("import numpy, threadpoolctl; {extra}"
             "print(max(i['num_threads'] for i in threadpoolctl.threadpool_info() if i['user_api'] == 'blas'))")
    env = {k: v for k, v in __import__("os").environ.items() if not k.endswith("_NUM_THREADS")}
    without = subprocess.run([sys.executable, "-c", probe.format(extra="")], env=env, capture_output=True, text=True)
    with_import = subprocess.run([sys.executable, "-c", probe.format(extra="import goalgan_core; ")], env=env,
                                 capture_output=True, text=True)
    assert with_import.stdout == without.stdout and without.stdout.strip()

    seen = []

    class Probe:
        def on_iteration(self, row):
            seen.append(max(i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"))

    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        import dataclasses

        cfg = dataclasses.replace(smoke_cfg, run=dataclasses.replace(smoke_cfg.run, outer_iterations=1))
        run_experiment(cfg, callbacks=[Probe()])
        after = max(i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas")
    assert seen and set(seen) == {1}
    assert after == 2


def test_a_resumed_run_projects_its_next_iteration_from_its_last_stored_one():
    """The deadline's projection of a resumed run: the wall time between its last two stored outer
    iterations (by hand: 5.75 - 3.65 = 2.10 s); nothing to project from iteration 0 alone."""
    from goalgan_core.experiment import _last_iteration_seconds

    rows = [{"outer_iteration": 0, "wall_time_s": 0.03}, {"outer_iteration": 1, "wall_time_s": 3.65},
            {"outer_iteration": 2, "wall_time_s": 5.75}]
    assert _last_iteration_seconds(rows) == pytest.approx(2.10)
    assert _last_iteration_seconds(rows[:1]) == 0.0
    assert _last_iteration_seconds([*rows[:1], {"outer_iteration": 1, "wall_time_s": float("nan")}]) == 0.0
