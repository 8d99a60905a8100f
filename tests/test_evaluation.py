import numpy as np
import pytest

from goalgan_core.envs.maze import parse_maze
from goalgan_core.envs.point_mass import PointMassTask
from goalgan_core.evaluation import evaluate_coverage


def _one_cell_task(epsilon, horizon=20):
    maze = parse_maze("###\n#S#\n###\n")
    return PointMassTask("cell", 2, maze.low, maze.high, epsilon, horizon=horizon, eval_horizon=horizon,
                         accel_max=5.0, v_max=5.0, maze=maze, eval_cell_resolution=4)


def test_coverage_on_a_hand_made_grid():
    # 4 x 4 test goals in the 2 m start cell at offsets +-0.25, +-0.75; a policy that never moves
    # reaches exactly the 4 inner goals (distance 0.354) when epsilon = 0.5
    task = _one_cell_task(epsilon=0.5)
    still = lambda inputs, rng: np.zeros((len(inputs), 2))
    cov = evaluate_coverage(task, still, np.random.default_rng(0), n_rollouts=3)
    assert cov.test_goals.shape == (16, 2)
    assert cov.coverage == pytest.approx(4 / 16)
    inner = np.all(np.abs(cov.test_goals) < 0.5, axis=1)
    np.testing.assert_array_equal(cov.success_rate, inner.astype(float))
    assert cov.env_steps == 3 * (4 * 1 + 12 * 20)  # successes end after one step


def test_coverage_of_a_goal_seeking_policy_is_one():
    task = _one_cell_task(epsilon=0.3, horizon=100)

    def seek(inputs, rng):  # PD controller towards the goal (inputs: x, y, vx, vy, gx, gy)
        return np.clip(4 * (inputs[:, 4:6] - inputs[:, :2]) - 1.5 * inputs[:, 2:4], -1, 1)

    cov = evaluate_coverage(task, seek, np.random.default_rng(0), n_rollouts=2)
    assert cov.coverage == 1.0
