"""The library as a user meets it: the public API of ``goalgan_core`` and the metric loggers."""

import csv
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import goalgan_core
from goalgan_core.logging import CSVLogger, TensorBoardLogger


@pytest.mark.slow
def test_a_study_through_the_public_api_only(tmp_path):
    for seed in (1, 2):
        out = tmp_path / "results" / "smoke" / "code" / "point-nd-2" / "goal-gan" / f"seed_{seed}"
        goalgan_core.run_experiment(goalgan_core.build_config("point-nd", "goal-gan", seed=seed, scale="smoke",
                                                              profile="code", dim=2), out)
    unfinished = tmp_path / "results" / "smoke" / "code" / "point-nd-2" / "uniform" / "seed_1"
    goalgan_core.run_experiment(goalgan_core.build_config("point-nd", "uniform", seed=1, scale="smoke",
                                                          profile="code", dim=2), unfinished, until_iteration=2)
    runs = goalgan_core.load_runs(tmp_path / "results")
    per_run = runs.groupby(["method", "seed"]).agg(last=("outer_iteration", "max"), finished=("finished", "first"))
    assert per_run.to_dict("index") == {("goal-gan", 1): {"last": 4, "finished": True},
                                        ("goal-gan", 2): {"last": 4, "finished": True},
                                        ("uniform", 1): {"last": 2, "finished": False}}
    assert set(runs["env"]) == {"point-nd"} and set(runs["dim"]) == {2} and set(runs["scale"]) == {"smoke"}
    assert len(goalgan_core.load_runs(tmp_path / "results", finished_only=True)["seed"].unique()) == 2
    policy = goalgan_core.load_policy(runs["run_dir"].iloc[0])
    env = policy.make_env()
    obs, _ = env.reset(seed=0)
    assert policy.act(obs["observation"], obs["desired_goal"]).shape == env.action_space.shape == (2,)


@pytest.mark.slow
def test_csv_and_tensorboard_loggers_hold_every_metrics_row_also_after_a_resume(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    cfg = goalgan_core.build_config("point-maze", "goal-gan", seed=0, scale="smoke", profile="code")
    out = tmp_path / "run"

    def callbacks():
        return [CSVLogger(out / "metrics.csv"), TensorBoardLogger(out / "tensorboard")]

    goalgan_core.run_experiment(cfg, out, until_iteration=2, callbacks=callbacks())
    metrics = goalgan_core.run_experiment(cfg, out, resume=True, callbacks=callbacks())
    with open(out / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["outer_iteration"]) for r in rows] == list(range(5))
    np.testing.assert_allclose([float(r["coverage"]) for r in rows], metrics["coverage"])
    events = EventAccumulator(str(out / "tensorboard"))
    events.Reload()
    scalars = {e.step: e.value for e in events.Scalars("coverage")}
    assert sorted(scalars) == list(range(5))
    np.testing.assert_allclose([scalars[i] for i in range(5)], metrics["coverage"], rtol=1e-6)  # float32


@pytest.mark.slow
def test_cli_log_option_and_version(tmp_path, capsys):
    from goalgan_core.cli import main

    out = tmp_path / "run"
    assert main(["run", "--env", "point-nd", "--dim", "2", "--scale", "smoke", "--profile", "code", "--out", str(out),
                 "--no-progress", "--log", "csv"]) == 0
    assert len(pd.read_csv(out / "metrics.csv")) == 5 and not (out / "tensorboard").exists()
    result = subprocess.run([sys.executable, "-m", "goalgan_core.cli", "--version"], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.strip() == f"goalgan {goalgan_core.__version__}"
    capsys.readouterr()
    assert main(["run", "--env", "point-nd", "--scale", "smoke", "--out", str(tmp_path / "x"), "--log", "wandb"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--log 'wandb' is unknown" in err and "\n" not in err and not (tmp_path / "x").exists()
