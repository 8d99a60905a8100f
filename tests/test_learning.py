"""Learning happens: a short run raises coverage well above the initial policy's."""

import pytest

from goalgan_core.profiles import build_config
from goalgan_core.experiment import run_experiment


@pytest.mark.slow
def test_goal_gan_raises_point_maze_coverage():
    cfg = build_config("point-maze", "goal-gan", seed=0, scale="smoke",
                       overrides={"run.outer_iterations": "8", "trpo.inner_iterations": "5"})
    df = run_experiment(cfg)
    assert df["coverage"].iloc[-3:].mean() > df["coverage"].iloc[0] + 0.1
