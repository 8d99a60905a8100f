import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import goalgan_core  # noqa: F401  registers the ids
from goalgan_core.config import EnvConfig
from goalgan_core.envs import ENV_IDS
from goalgan_core.tasks import make_task
from goalgan_core.envs.point_mass import DT


def _kwargs(env_id, tmp_path):
    if env_id == "goalgan/Maze-v0":
        path = tmp_path / "maze.txt"
        path.write_text("#####\n#S..#\n#.#.#\n#...#\n#####\n")
        return {"maze_file": str(path)}
    if env_id == "goalgan/PointND-v0":
        return {"dim": 4}
    return {}


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_env_checker_passes_on_every_registered_env(env_id, tmp_path):
    env = gymnasium.make(env_id, **_kwargs(env_id, tmp_path))
    check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps == env.unwrapped.task.horizon
    assert isinstance(env.unwrapped.goal_space, gymnasium.spaces.Box)


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_step_reward_equals_compute_reward(env_id, tmp_path):
    env = gymnasium.make(env_id, **_kwargs(env_id, tmp_path)).unwrapped
    obs, _ = env.reset(seed=1)
    achieved, desired, rewards = [], [], []
    for _ in range(50):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        achieved.append(obs["achieved_goal"]); desired.append(obs["desired_goal"]); rewards.append(r)
        assert info["is_success"] == (r == 1.0)
        if term or trunc:
            obs, _ = env.reset()
    batch = env.compute_reward(np.array(achieved), np.array(desired), None)
    np.testing.assert_array_equal(batch, rewards)


def test_reset_goal_option_and_success_terminates():
    env = gymnasium.make("goalgan/PointMaze-v0").unwrapped
    obs, _ = env.reset(seed=0, options={"goal": [0.1, 0.0]})
    np.testing.assert_array_equal(obs["desired_goal"], [0.1, 0.0])
    np.testing.assert_array_equal(obs["observation"], [0, 0, 0, 0])  # start at rest at the origin
    obs, r, term, trunc, info = env.step(np.zeros(2))
    assert r == 1.0 and term and info["is_success"]  # already within epsilon 0.3


def test_infeasible_goal_never_counts_as_reached():
    env = gymnasium.make("goalgan/PointMaze-v0").unwrapped
    # (0, 1.1) is inside the inner wall block but within epsilon of the free point (0, 0.9)
    assert not env.is_feasible(np.array([[0.0, 1.1]]))[0]
    assert env.compute_reward(np.array([0.0, 0.9]), np.array([0.0, 1.1]), None) == 0.0


@pytest.mark.parametrize("only_feasible", [True, False])
def test_only_feasible_decides_whether_a_goal_beyond_the_face_is_reached(only_feasible):
    from goalgan_core.rollouts import FixedGoalOrder, run_episodes
    from goalgan_core.tasks import make_task

    task = make_task(EnvConfig(name="point-nd", dim=6, only_feasible=only_feasible))
    # 0.5 beyond the origin in a thin dimension: outside the feasible box (|x_2| <= 0.3), yet
    # within epsilon = 0.3 * sqrt(3) = 0.52 of the start, so a point at rest there is "within reach"
    goal = np.zeros((1, 6)); goal[0, 2] = 0.5
    assert not task.is_feasible(goal)[0]
    episodes = run_episodes(task, lambda inputs, rng: np.zeros((len(inputs), 6)), goal, FixedGoalOrder(np.zeros(1, int)),
                            np.random.default_rng(0), n_episodes=1, horizon=5)
    assert bool(episodes.success[0]) is (not only_feasible)
    assert episodes.length[0] == (5 if only_feasible else 1)
    assert bool(task.compute_success(np.zeros((1, 6)), goal)[0]) is (not only_feasible)


def test_double_integrator_known_answer():
    task = make_task(EnvConfig(name="point-nd", dim=3, accel_max=2.0, v_max=5.0))
    state = task.reset_batch(2, np.random.default_rng(0))
    action = np.array([[1.0, -0.5, 3.0], [0.0, 0.0, 0.0]])  # 3.0 is clipped to 1
    for _ in range(10):
        state, alive = task.step_batch(state, action)
    a = np.clip(action, -1, 1) * 2.0
    v = 10 * a * DT
    p = a * DT * DT * (10 * 11 / 2)  # sum_{k=1..10} k * a * dt^2
    p[0, 2] = min(p[0, 2], 0.3)  # feasible box face in the third dimension
    np.testing.assert_allclose(state[:, 3:], v)
    np.testing.assert_allclose(state[:, :3], p)
    assert alive.all()


def test_speed_limit():
    task = make_task(EnvConfig(name="point-nd", dim=2, accel_max=5.0, v_max=1.0))
    state = task.reset_batch(1, np.random.default_rng(0))
    for _ in range(100):
        state, _ = task.step_batch(state, np.array([[0.0, 1.0]]))
    assert state[0, 3] == pytest.approx(1.0)


def test_wall_undoes_the_step_and_keeps_position_out_of_walls():
    task = make_task(EnvConfig(name="point-maze"))
    state = task.reset_batch(1, np.random.default_rng(0))
    for _ in range(400):  # push up into the inner wall block (y >= 1) from the start cell
        state, _ = task.step_batch(state, np.array([[0.0, 1.0]]))
        assert task.maze.is_free(state[:, :2]).all()
    assert 0.8 < state[0, 1] < 1.0
    # moving right along the corridor still works
    for _ in range(200):
        state, _ = task.step_batch(state, np.array([[1.0, -1.0]]))
    assert state[0, 0] > 2.0


def test_ndim_feasible_region_and_epsilon():
    for n in range(2, 7):
        task = make_task(EnvConfig(name="point-nd", dim=n))
        assert task.epsilon == pytest.approx(0.3 * np.sqrt(n / 2))
        np.testing.assert_allclose(task.goal_low, -5)
        inside = np.zeros((1, n)); inside[0, :2] = [0.9, -4.9]
        outside = inside.copy(); outside[0, 0] = 1.5
        assert task.is_feasible(inside)[0] and not task.is_feasible(outside)[0]
        if n > 2:
            off = inside.copy(); off[0, 2] = 0.31
            assert not task.is_feasible(off)[0]
        assert task.is_feasible(task.test_goals()).all()


def test_vector_env_batches_and_autoresets():
    env = gymnasium.make_vec("goalgan/PointMaze-v0", num_envs=3)
    goals = np.array([[0.1, 0.0], [4.0, 4.0], [2.0, 0.0]])
    obs, _ = env.reset(seed=0, options={"goal": goals})
    assert obs["observation"].shape == (3, 4)
    obs, r, term, trunc, info = env.step(np.zeros((3, 2)))
    np.testing.assert_array_equal(r, [1.0, 0.0, 0.0])
    assert term[0] and not term[1:].any()
    assert info["_final_obs"][0] and not info["_final_obs"][1]
    np.testing.assert_array_equal(obs["observation"][0], 0)  # reset in the same step
    np.testing.assert_array_equal(env.unwrapped.compute_reward(obs["achieved_goal"], goals, None), [1, 0, 0])


def test_wall_contact_slides_along_the_wall_and_stops_the_normal_velocity():
    task = make_task(EnvConfig(name="point-maze"))
    # just below the inner wall block (y = 1), moving up and right
    state = np.array([[0.0, 0.95, 1.0, 4.0]])
    state, _ = task.step_batch(state, np.zeros((1, 2)))
    np.testing.assert_allclose(state[0, :2], [0.02, 0.95])  # x moved on, y undone
    np.testing.assert_allclose(state[0, 2:], [1.0, 0.0])  # velocity into the wall is gone
