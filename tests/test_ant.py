"""MuJoCo Ant tasks (supplement B.1-B.2; the rllab ant): model, walls, goal space, observation, stepping, runs."""

import json

import mujoco
import numpy as np
import pytest

from goalgan_core.cli import main
from goalgan_core.config import EnvConfig, EvalConfig
from goalgan_core.envs.ant import INIT_QPOS, AntTask, build_spec, quat_to_matrix, wall_boxes
from goalgan_core.envs.maps import U_MAZE
from goalgan_core.envs.maze import parse_maze
from goalgan_core.tasks import make_task
from goalgan_core.profiles import build_config
from goalgan_core.tasks import check_env
from goalgan_core.errors import ConfigError
from goalgan_core.results import RunStore


@pytest.fixture(scope="module")
def free_ant():
    return make_task(EnvConfig(name="free-ant", horizon=500, eval_horizon=400))


@pytest.fixture(scope="module")
def ant_maze():
    return make_task(EnvConfig(name="ant-maze", horizon=500, eval_horizon=400))


def test_model_matches_the_rllab_ant():
    model = build_spec().compile()
    assert (model.nq, model.nv, model.nu) == (15, 14, 8)
    assert model.opt.timestep == 0.02 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    # torso + 4 x (hip capsule, thigh, shin) with density 5: 0.911 kg (0.93 with the rllab marker)
    assert model.body_subtreemass[model.body("torso").id] == pytest.approx(0.9109, abs=1e-3)
    np.testing.assert_array_equal(model.actuator_ctrlrange, np.tile([-150.0, 150.0], (8, 1)))
    hinge = model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE
    np.testing.assert_allclose(model.dof_armature[6:], 1.0)
    np.testing.assert_allclose(np.degrees(model.jnt_range[hinge][0::2]), np.tile([-30, 30], (4, 1)))
    np.testing.assert_allclose(np.degrees(model.jnt_range[hinge][1::2]), [[30, 70], [-70, -30], [-70, -30], [30, 70]])


def test_u_maze_walls_are_built_from_the_maze_text(ant_maze):
    maze = parse_maze(U_MAZE)
    boxes = wall_boxes(maze)
    assert len(boxes) == 18  # 16 border cells + the 2 cells of the inner wall
    assert {(0.0, 2.0), (2.0, 2.0)} <= {tuple(b) for b in boxes}  # inner wall x in [-1, 3], y in [1, 3]
    model = ant_maze.model
    walls = [i for i in range(model.ngeom) if model.geom(i).name.startswith("wall_")]
    assert len(walls) == 18
    np.testing.assert_allclose(model.geom_size[walls[0]], [1.0, 1.0, 0.5])
    # a maze without a wall border gets boxes just outside the grid
    open_maze = parse_maze("S.\n..\n")
    assert len(wall_boxes(open_maze)) == 12


def _pushed(task, velocity, steps=60):
    state = task.reset_batch(1, np.random.default_rng(0))
    state[0, 1 + task.nq:1 + task.nq + 2] = velocity  # torso linear velocity (x, y)
    for _ in range(steps):
        state, _ = task.step_batch(state, np.zeros((1, 8)))
    return state


def test_a_torso_pushed_into_a_wall_stays_outside_it(ant_maze, free_ant):
    # from the start cell at 6 m/s towards +y, where the inner wall begins at y = 1
    blocked = _pushed(ant_maze, [0.0, 6.0])
    y_torso = blocked[0, 2]
    assert y_torso < 1.0 - 0.2, y_torso  # the sphere (r = 0.25) stops at the wall face
    assert ant_maze.is_feasible(ant_maze.achieved_goal(blocked))[0]
    free = _pushed(free_ant, [0.0, 6.0])
    assert free[0, 2] > 1.5  # the same push on the open plane goes well past y = 1


@pytest.mark.parametrize("point, feasible", [
    ((0, 0), True), ((4, 2), True), ((0, 4), True), ((4.9, 4.9), True), ((2, 2), False), ((0.5, 1.5), False),
    ((-2, 0), False), ((6, 6), False), ((8, 0), False)])
def test_ant_maze_feasibility_on_known_points(ant_maze, point, feasible):
    assert ant_maze.is_feasible(np.array([point], dtype=float))[0] == feasible


def test_free_ant_goal_space(free_ant):
    assert free_ant.is_feasible(np.array([[4.9, -4.9], [5.1, 0.0]])).tolist() == [True, False]
    goals = free_ant.test_goals()
    assert goals.shape == (100, 2) and set(np.unique(goals)) == set(np.arange(-4.5, 5.0, 1.0))
    assert free_ant.epsilon == 0.5


def test_ant_maze_goal_space(ant_maze):
    np.testing.assert_array_equal(ant_maze.goal_low, [-3, -3])
    np.testing.assert_array_equal(ant_maze.goal_high, [7, 7])
    goals = ant_maze.test_goals()
    assert goals.shape == (112, 2) and ant_maze.is_feasible(goals).all()
    assert ant_maze.epsilon == 1.0


def test_observation_layout(free_ant, ant_maze):
    state = free_ant.reset_batch(2, np.random.default_rng(0))
    obs = free_ant.observe(state)
    assert obs.shape == (2, 41)
    np.testing.assert_array_equal(obs[0, :15], INIT_QPOS)
    np.testing.assert_array_equal(obs[0, 15:29], 0.0)
    np.testing.assert_allclose(obs[0, 29:38], np.eye(3).ravel())
    com = obs[0, 38:41]
    assert np.linalg.norm(com[:2]) < 1e-9 and 0.3 < com[2] < 0.6  # symmetric pose over the origin
    np.testing.assert_array_equal(free_ant.achieved_goal(state), obs[:, 38:40])
    goal = np.array([[3.0, 4.0], [0.0, 0.0]])
    assert free_ant.policy_input(state, goal).shape == (2, 45) == (2, free_ant.policy_input_dim)
    assert ant_maze.policy_input(state, goal).shape == (2, 43) == (2, ant_maze.policy_input_dim)
    supp = AntTask("free-ant", [-5, -5], [5, 5], 0.5, 500, 400, obs_extras="supplement")
    x = supp.policy_input(state, goal)
    assert x.shape == (2, 46) == (2, supp.policy_input_dim)
    np.testing.assert_allclose(x[0, 41:], [3.0, 4.0, 3.0, 4.0, 5.0])  # goal, CoM->goal, distance


def test_quaternion_to_matrix_matches_mujoco(rng):
    quat = rng.normal(size=(20, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    ours = quat_to_matrix(quat)
    for q, m in zip(quat, ours):
        ref = np.zeros(9)
        mujoco.mju_quat2Mat(ref, q)
        np.testing.assert_allclose(m, ref, atol=1e-12)


def test_batched_step_equals_mj_step_from_the_stored_state(free_ant, rng):
    state = free_ant.reset_batch(3, rng)
    actions = rng.uniform(-1, 1, size=(40, 3, 8))
    model, data = free_ant.model, mujoco.MjData(free_ant.model)
    ref = state.copy()
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    n = mujoco.mj_stateSize(model, spec)
    for a in actions:
        state, alive = free_ant.step_batch(state, a)
        for i in range(3):
            mujoco.mj_setState(model, data, ref[i, :n], spec)
            data.qacc_warmstart[:] = 0.0
            data.ctrl[:] = a[i] * 150.0
            mujoco.mj_step(model, data)
            mujoco.mj_getState(model, data, ref[i, :n], spec)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            ref[i, n:] = data.subtree_com[1]
    np.testing.assert_array_equal(state, ref)


def test_thread_count_does_not_change_the_physics(rng):
    tasks = [AntTask("free-ant", [-5, -5], [5, 5], 0.5, 500, 400, threads=k) for k in (1, 2, 3)]
    states = [t.reset_batch(17, rng) for t in tasks]
    for _ in range(30):
        action = rng.normal(size=(17, 8))
        states = [t.step_batch(s, action)[0] for t, s in zip(tasks, states)]
    np.testing.assert_array_equal(states[0], states[1])
    np.testing.assert_array_equal(states[0], states[2])


def test_falling_over_ends_the_episode(free_ant):
    state = free_ant.reset_batch(1, np.random.default_rng(0))
    state[0, 3] = 0.2  # torso below 0.3 m
    _, alive = free_ant.step_batch(state, np.zeros((1, 8)))
    assert not alive[0]


@pytest.mark.slow
def test_ant_smoke_runs_spend_their_batch_budget_and_are_deterministic(tmp_path, capsys):
    for env in ("free-ant", "ant-maze"):
        outs = []
        for k in range(2):
            out = tmp_path / f"{env}-{k}"
            assert main(["run", "--env", env, "--method", "goal-gan", "--scale", "smoke", "--profile", "code",
                         "--out", str(out), "--no-progress"]) == 0
            outs.append(out)
        a, b = (RunStore(o).read_metrics().drop(columns=["wall_time_s"]) for o in outs)
        cfg = json.loads((outs[0] / "config.json").read_text())["config"]
        trpo, horizon = cfg["trpo"], cfg["env"]["horizon"]
        assert cfg["env"]["name"] == env and trpo["overshoot"] == "episode"
        # each TRPO batch holds its budget and less than one episode more (rllab's whole paths)
        per_iteration = a["env_steps"].diff().dropna()
        low, high = trpo["inner_iterations"] * trpo["batch_size"], trpo["inner_iterations"] * (trpo["batch_size"] + horizon)
        assert len(a) == 4 and per_iteration.between(low, high - 1).all(), (per_iteration.tolist(), low, high)
        # coverage is the mean success over the stored map, whose rates are k / n_rollouts
        cov = RunStore(outs[0]).read_arrays("coverage", 3)
        assert a["coverage"].iloc[3] == pytest.approx(cov["success_rate"].mean())
        n = cfg["eval"]["n_rollouts"]
        np.testing.assert_allclose(cov["success_rate"] * n, np.round(cov["success_rate"] * n))
        assert a.equals(b)


@pytest.mark.slow
def test_ant_config_errors_are_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.txt"
    bad.write_text("#####\n#S.x#\n#####\n")
    assert main(["run", "--env", "ant-maze", "--maze-file", str(bad), "--scale", "smoke", "--out",
                 str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert "bad.txt:2" in err and "\n" not in err
    assert not (tmp_path / "r").exists()
    with pytest.raises(ConfigError, match="obs_extras"):
        EnvConfig(name="free-ant", obs_extras="both")
    with pytest.raises(ConfigError, match="maze_file"):  # what a task takes is the registry's
        check_env(EnvConfig(name="free-ant", maze_file="x.txt"))


def test_ant_maze_from_a_user_maze_file(tmp_path):
    path = tmp_path / "corridor.txt"
    path.write_text("cell_size = 3.0\n#####\n#S..#\n#####\n")
    task = make_task(EnvConfig(name="ant-maze", maze_file=str(path), horizon=50, eval_horizon=50),
                     EvalConfig(cell_resolution=2))
    assert task.name == "ant-corridor"
    assert len(task.test_goals()) == 12 and task.is_feasible(np.array([[6.0, 0.0]]))[0]
    assert not task.is_feasible(np.array([[0.0, 3.0]]))[0]


def test_ant_panel_falls_back_to_the_model_geometry_without_opengl(ant_maze, monkeypatch):
    import matplotlib.pyplot as plt

    from goalgan_core.study import plotting
    from goalgan_core.envs import ant

    def no_gl(*args, **kwargs):
        raise RuntimeError("offscreen rendering unavailable (test)")

    monkeypatch.setattr(ant, "render", no_gl)
    fig, ax = plt.subplots()
    how = plotting.draw_ant_task(ax, ant_maze, goal=(0.0, 4.0))
    assert how.startswith("drawn from the model geometry") and "unavailable (test)" in how
    assert len(ax.patches) >= 18  # the maze's wall cells, the goal box and the torso
    plt.close(fig)


def test_registered_ant_envs_make_vectors(tmp_path):
    import gymnasium

    env = gymnasium.make_vec("goalgan/AntMaze-v0", num_envs=3)
    obs, _ = env.reset(seed=0, options={"goal": [[0.0, 4.0]] * 3})
    assert obs["observation"].shape == (3, 41) and obs["desired_goal"].shape == (3, 2)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert reward.shape == (3,) and info["is_success"].shape == (3,)


@pytest.mark.slow
def test_bad_physics_threads_variable_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("GOALGAN_THREADS", "two")
    assert main(["run", "--env", "free-ant", "--scale", "smoke", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert "GOALGAN_THREADS='two'" in err and "\n" not in err
    assert not (tmp_path / "r").exists()


def test_contact_forces_are_observed_on_request_and_leave_the_physics_alone(rng):
    plain = AntTask("free-ant", [-5, -5], [5, 5], 0.5, 500, 400)
    touch = AntTask("free-ant", [-5, -5], [5, 5], 0.5, 500, 400, contact_forces=True)
    assert touch.obs_dim == 41 + 6 * 15 == 131 and touch.policy_input_dim == 135  # rllab's 131 + CoM x, y + goal
    a, b = plain.reset_batch(4, rng), touch.reset_batch(4, rng)
    for _ in range(40):
        action = rng.uniform(-1, 1, size=(4, 8))
        a, _ = plain.step_batch(a, action)
        b, _ = touch.step_batch(b, action)
    n = plain._n_state
    np.testing.assert_array_equal(a[:, :n], b[:, :n])  # same physics
    np.testing.assert_array_equal(plain.achieved_goal(a), touch.achieved_goal(b))
    obs = touch.observe(b)
    np.testing.assert_array_equal(obs[:, :29], plain.observe(a)[:, :29])
    np.testing.assert_array_equal(obs[:, -12:], plain.observe(a)[:, -12:])
    assert np.abs(obs[:, 29:29 + 90]).max() <= 1.0
    rest = touch.reset_batch(1, rng)
    for _ in range(30):  # no torque: the ant settles onto its feet
        rest, _ = touch.step_batch(rest, np.zeros((1, 8)))
    forces = touch.observe(rest)[0, 29:29 + 90].reshape(15, 6)
    assert (forces[0] == 0).all() and (forces[touch.model.body("goal").id] == 0).all()  # world, marker
    feet = [touch.model.body(f"foot_{k}").id for k in range(1, 5)]
    assert (np.abs(forces[feet]).sum(axis=1) > 0).all()
    cfg = EnvConfig(name="ant-maze", contact_forces=True)
    assert make_task(cfg).obs_dim == 131
    with pytest.raises(ConfigError, match="contact_forces"):
        check_env(EnvConfig(name="point-maze", contact_forces=True))
    with pytest.raises(ConfigError, match="contact_forces"):
        build_config("point-maze", overrides={"env.contact_forces": "true"})


ANT_METHODS_WITHOUT_OTHER_ANT_TESTS = ("uniform-l2", "oracle", "gan-fit-all", "goal-gan-true-label",
                                       "goal-gan-progress", "self-play", "sagg-riac")
TEACHER_ROLLOUTS = ("oracle", "goal-gan-true-label", "goal-gan-progress", "self-play")
"""Methods that roll out episodes of their own (labels, candidates, Alice): docs/methods.md."""


@pytest.mark.slow
@pytest.mark.parametrize("env", ["ant-maze", "free-ant"])
@pytest.mark.parametrize("method", ANT_METHODS_WITHOUT_OTHER_ANT_TESTS)
def test_every_method_runs_on_both_ant_tasks_within_its_budget(method, env):
    """Each method end to end on the Ant at smoke scale: every TRPO batch holds its budget (rllab's
    whole paths: less than one episode over), coverage is a success rate, and exactly the methods
    with rollouts of their own count teacher steps."""
    from goalgan_core import build_config, run_experiment

    cfg = build_config(env, method, seed=0, scale="smoke", profile="code")
    df = run_experiment(cfg)
    per_iteration = df["env_steps"].diff().dropna()
    low = cfg.trpo.inner_iterations * cfg.trpo.batch_size
    assert len(df) == cfg.run.outer_iterations + 1 and df["coverage"].between(0, 1).all()
    assert per_iteration.between(low, low + cfg.trpo.inner_iterations * cfg.env.horizon - 1).all(), per_iteration.tolist()
    teacher = df["teacher_env_steps_iter"].iloc[1:]
    assert (teacher > 0).all() if method in TEACHER_ROLLOUTS else (teacher == 0).all()
