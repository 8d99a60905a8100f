"""Batched MuJoCo Ant: Free Ant and the Ant Maze (supplement B.1-B.2; the rllab ant) on the ``mujoco`` package.

The model is built in code with MuJoCo's model-editing API (``mujoco.MjSpec``), from the rllab
ant's numbers (supplement B.1; the rllab ant model): torso sphere r = 0.25, four legs of capsules r = 0.08 with a hip
(+-30 deg) and an ankle hinge (30..70 deg or -70..-30 deg), joint armature 1 and damping 1,
friction (1, 0.5, 0.5), density 5, 8 motors with ctrlrange +-150, timestep 0.02 s with RK4.
The authors' goal-marker body (two slide joints, non-colliding, excluded from the observation) is
a mocap body here: no degrees of freedom, no part in the physics, drawn in renders. In a maze every wall cell next to a free cell becomes a
colliding box ``cell_size x cell_size x 1 m`` built from the same ``Maze`` the point mass uses, so
one maze text describes the task for both agents.

Batched stepping: the task state is an array, one row per episode, holding MuJoCo's full physics
state (``mjSTATE_FULLPHYSICS``: time, qpos, qvel) and the ant's centre of mass. ``step_batch``
advances all rows in one call of ``mujoco.batch.Batch.step`` on its thread pool, which also runs
the position stage at the new states, so the centre of mass comes out of the same C call. Every
step starts from the stored state with a zero solver warm start, so results do not depend on the
number of threads or on which thread ran a row (a test checks). ``benchmarks/ant.py`` compares
this with raw ``mujoco.rollout``, a per-episode ``mj_step`` loop and gymnasium's ``Ant-v5``.

Observation (41 values): qpos (15: torso position, quaternion, 8 joint angles), qvel (14), the
torso rotation matrix (9) and the ant's centre of mass (3; ``f(s)`` is its x, y). The rllab
observation also carries the external contact forces ``cfrc_ext`` clipped to [-1, 1] (6 per body,
15 bodies with the world and the marker: 90 values). MuJoCo's batched step does not compute
them, so by default they are not observed (gymnasium's ``Ant-v5`` leaves them out by default
too); ``contact_forces=True`` observes them (131 values as rllab, in its order: qpos, qvel,
cfrc_ext, rotation, CoM), computed after each step by ``mj_forward`` + ``mj_rnePostConstraint``
at the new state with the control just applied (the rllab env read them one step late), at a
cost the benchmark measures. Policy input (``obs_extras``): ``rllab`` = observation + goal, and
for Free Ant the CoM x, y once more (the code's ``append_transformed_obs``); ``supplement`` =
observation + goal + the vector CoM -> goal + its length (supplement B.1).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering (renders only); set it to override
import mujoco  # noqa: E402
import mujoco.batch  # noqa: E402
import numpy as np  # noqa: E402

from goalgan_core.envs.base import FeasibleSet, GoalTask  # noqa: E402
from goalgan_core.envs.maze import Maze  # noqa: E402
from goalgan_core.threads import run_threads  # noqa: E402

TIMESTEP = 0.02
"""Simulation step (s); one env step is one RK4 step, so 500 steps are 10 s (supplement B.1; the rllab ant model)."""

CTRL_LIMIT = 150.0
"""Motor torque limit; policy outputs in [-1, 1] are scaled to [-150, 150] (rllab normalize)."""

INIT_QPOS = np.array([0.0, 0.0, 0.55, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0])
"""Reset pose (rllab init_qpos): torso at height 0.55, upright, (hip, ankle) per leg; no noise."""

TORSO_Z_RANGE = (0.3, 1.0)
"""The episode ends (a failure) when the torso height leaves this range (supplement B.1; the rllab ant model)."""

WALL_HEIGHT = 1.0
"""Height of a maze wall box (m); boxes stand on the floor."""

LEGS = ((1, 1, (30.0, 70.0)), (-1, 1, (-70.0, -30.0)), (-1, -1, (-70.0, -30.0)), (1, -1, (30.0, 70.0)))
"""Per leg: x and y sign of its direction, ankle range in degrees (front-left, front-right, back,
right-back as in the rllab XML)."""

MOTOR_ORDER = ("hip_4", "ankle_4", "hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3")
"""Actuator order of the rllab XML (the policy's action layout)."""

OBS_EXTRAS = ("rllab", "supplement")

_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


def build_spec(maze: Maze | None = None) -> mujoco.MjSpec:
    """The ant (and, given a maze, its walls) as an ``MjSpec``; ``.compile()`` gives the MjModel."""
    spec = mujoco.MjSpec()
    spec.modelname = "ant" if maze is None else f"ant_{maze.name}"
    spec.compiler.degree = True
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    joint, geom = spec.default.joint, spec.default.geom
    joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    joint.armature = 1.0
    joint.damping = [1.0, 1.0, 1.0]
    geom.condim, geom.conaffinity, geom.margin = 3, 0, 0.01
    geom.friction = [1.0, 0.5, 0.5]
    geom.solref = [0.02, 1.0]
    geom.solimp = [0.8, 0.8, 0.01, 0.5, 2.0]
    geom.density = 5.0
    geom.rgba = [0.8, 0.6, 0.4, 1.0]

    world = spec.worldbody
    world.add_light(pos=[0, 0, 6], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[40, 40, 40], conaffinity=1,
                   rgba=[0.8, 0.9, 0.8, 1.0])
    capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
    torso = world.add_body(name="torso", pos=[0, 0, 0.75])
    torso.add_geom(name="torso_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.25, 0, 0])
    torso.add_freejoint(name="root")
    for k, (sx, sy, ankle_range) in enumerate(LEGS, start=1):
        leg = torso.add_body(name=f"leg_{k}")
        leg.add_geom(type=capsule, size=[0.08, 0, 0], fromto=[0, 0, 0, 0.2 * sx, 0.2 * sy, 0])
        hip = leg.add_body(name=f"aux_{k}", pos=[0.2 * sx, 0.2 * sy, 0])
        hip.add_joint(name=f"hip_{k}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1], range=[-30, 30])
        hip.add_geom(type=capsule, size=[0.08, 0, 0], fromto=[0, 0, 0, 0.2 * sx, 0.2 * sy, 0])
        foot = hip.add_body(name=f"foot_{k}", pos=[0.2 * sx, 0.2 * sy, 0])
        foot.add_joint(name=f"ankle_{k}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[-sx * sy, 1, 0],
                       range=list(ankle_range))
        foot.add_geom(type=capsule, size=[0.08, 0, 0], fromto=[0, 0, 0, 0.4 * sx, 0.4 * sy, 0])
    for name in MOTOR_ORDER:
        spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE, ctrlrange=[-CTRL_LIMIT, CTRL_LIMIT])
    # The goal marker: a mocap body (no degrees of freedom, no collisions) for rendering only.
    marker = world.add_body(name="goal", mocap=True, pos=[0, 0, 0.1])
    marker.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.15, 0, 0], contype=0, conaffinity=0,
                    rgba=[0.9, 0.2, 0.2, 0.8])
    if maze is not None:
        half = maze.cell_size / 2
        for i, (x, y) in enumerate(wall_boxes(maze)):
            world.add_geom(name=f"wall_{i}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[x, y, WALL_HEIGHT / 2],
                           size=[half, half, WALL_HEIGHT / 2], conaffinity=1, rgba=[0.4, 0.4, 0.45, 1.0])
    return spec


def wall_boxes(maze: Maze) -> np.ndarray:
    """Centres of the wall cells that touch a free cell (8-neighbourhood), including cells just
    outside the grid: the rest can never be reached and would only cost collision checks."""
    free = np.pad(maze.free, 1, constant_values=False)
    near = np.zeros_like(free)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            near |= np.roll(np.roll(free, di, axis=0), dj, axis=1)
    rows, cols = np.nonzero(near & ~free)
    return maze.low + maze.cell_size * np.stack([cols - 1 + 0.5, rows - 1 + 0.5], axis=1)


class _Physics:
    """Compiled model and its batched simulator (a ``mujoco.batch.Batch``, grown as needed).

    A step loads each row's (time, qpos, qvel) and control into the batch, zeroes the solver
    warm start, runs ``mj_step`` and then MuJoCo's position stage at the new state, which makes
    ``subtree_com`` (the ant's centre of mass) current in the same C call: no per-row Python.
    Batch runs every simulation from its own state row, so results are bit-identical at any
    thread count, and equal to ``mj_step`` on one MjData from the stored state (tests check).
    """

    def __init__(self, model: mujoco.MjModel, threads: int) -> None:
        self.model = model
        self.threads = threads
        self.kin_data = mujoco.MjData(model)
        self.n_state = mujoco.mj_stateSize(model, _STATE_SPEC)
        self._batch: mujoco.batch.Batch | None = None
        self._views: tuple = ()

    def close(self) -> None:
        self._batch, self._views = None, ()

    def _reserve(self, n: int) -> None:
        """A batch of at least n simulations (the collector's slots; fewer rows use the first n)."""
        if self._batch is None or self._batch.nsim < n:
            self._batch = mujoco.batch.Batch(self.model, n, nthread=self.threads)
            self._views = tuple(self._batch.bind(name) for name in
                                ("time", "qpos", "qvel", "ctrl", "qacc_warmstart", "subtree_com"))

    def step(self, state: np.ndarray, ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One ``mj_step`` per row from its FULLPHYSICS state: the new states and the ant's
        centre of mass (torso subtree) at them."""
        n = len(state)
        self._reserve(n)
        time, qpos, qvel, control, warmstart, com = self._views
        nq, nv = self.model.nq, self.model.nv
        time[:n] = state[:, 0]
        qpos[:n] = state[:, 1:1 + nq]
        qvel[:n] = state[:, 1 + nq:1 + nq + nv]
        control[:n] = ctrl
        warmstart[:n] = 0.0
        self._batch.step(ids=None if n == self._batch.nsim else np.arange(n), stage=mujoco.mjtStage.mjSTAGE_POS)
        out = np.empty((n, self.n_state))
        out[:, 0], out[:, 1:1 + nq], out[:, 1 + nq:1 + nq + nv] = time[:n], qpos[:n], qvel[:n]
        return out, com[:n, 1].copy()

    def contacts_and_com(self, state: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
        """Per row: external contact forces clipped to [-1, 1] (6 per body) and the ant's centre of
        mass, from ``mj_forward`` + ``mj_rnePostConstraint`` at the state with its control."""
        d, m = self.kin_data, self.model
        out = np.empty((len(state), 6 * m.nbody + 3))
        for i in range(len(state)):
            mujoco.mj_setState(m, d, state[i], _STATE_SPEC)
            d.qacc_warmstart[:] = 0.0
            d.ctrl[:] = ctrl[i]
            mujoco.mj_forward(m, d)
            mujoco.mj_rnePostConstraint(m, d)
            out[i, :-3] = d.cfrc_ext.ravel()
            out[i, -3:] = d.subtree_com[1]
        np.clip(out[:, :-3], -1.0, 1.0, out=out[:, :-3])
        return out


class AntTask(GoalTask):
    """Free Ant (``maze=None``, goals in a box, all feasible) or the Ant in a maze."""

    def __init__(self, name: str, goal_low: np.ndarray, goal_high: np.ndarray, epsilon: float, horizon: int,
                 eval_horizon: int, maze: Maze | None = None, obs_extras: str = "rllab",
                 eval_grid: int = 10, eval_cell_resolution: int = 4, threads: int = 0,
                 contact_forces: bool = False) -> None:
        if obs_extras not in OBS_EXTRAS:
            raise ValueError(f"obs_extras={obs_extras!r}; use one of {', '.join(OBS_EXTRAS)}")
        self.name = name
        self.maze = maze
        self.goal_dim, self.action_dim = 2, len(MOTOR_ORDER)
        self.goal_low = np.asarray(goal_low, dtype=np.float64)
        self.goal_high = np.asarray(goal_high, dtype=np.float64)
        self.feasible = FeasibleSet(maze) if maze is not None else FeasibleSet(None, self.goal_low, self.goal_high)
        self.epsilon, self.horizon, self.eval_horizon = float(epsilon), int(horizon), int(eval_horizon)
        self.obs_extras = obs_extras
        self.eval_grid, self.eval_cell_resolution = eval_grid, eval_cell_resolution
        self.threads = threads or run_threads()
        self.spec = build_spec(maze)
        self.model = self.spec.compile()
        self.nq, self.nv = self.model.nq, self.model.nv
        self.contact_forces = bool(contact_forces)
        self.n_contact = 6 * self.model.nbody if self.contact_forces else 0
        self.obs_dim = self.nq + self.nv + self.n_contact + 9 + 3
        self._physics: _Physics | None = None
        self._initial_row = self._make_initial_row()

    # ------------------------------------------------------------------ physics
    @property
    def physics(self) -> _Physics:
        if self._physics is None:  # created on first use: tasks are cheap to build and to pickle
            self._physics = _Physics(self.model, self.threads)
        return self._physics

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_physics"], state["spec"] = None, None
        return state

    def _make_initial_row(self) -> np.ndarray:
        data = mujoco.MjData(self.model)
        data.qpos[:] = INIT_QPOS
        n_state = mujoco.mj_stateSize(self.model, _STATE_SPEC)
        row = np.zeros(n_state + self.n_contact + 3)
        mujoco.mj_getState(self.model, data, row[:n_state], _STATE_SPEC)
        if self.contact_forces:
            row[n_state:] = self.physics.contacts_and_com(row[None, :n_state], np.zeros((1, self.model.nu)))[0]
            return row
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)
        row[-3:] = data.subtree_com[1]
        return row

    @property
    def _n_state(self) -> int:
        return len(self._initial_row) - 3 - self.n_contact

    def qpos(self, state: np.ndarray) -> np.ndarray:
        return state[:, 1:1 + self.nq]

    def qvel(self, state: np.ndarray) -> np.ndarray:
        return state[:, 1 + self.nq:1 + self.nq + self.nv]

    def reset_batch(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return np.tile(self._initial_row, (n, 1))

    def step_batch(self, state: np.ndarray, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ctrl = np.minimum(np.maximum(action, -1.0), 1.0) * CTRL_LIMIT
        n_state = self._n_state
        out = np.empty_like(state)
        out[:, :n_state], com = self.physics.step(state[:, :n_state], ctrl)
        if self.contact_forces:
            out[:, n_state:] = self.physics.contacts_and_com(out[:, :n_state], ctrl)
        else:
            out[:, n_state:] = com
        z = out[:, 3]
        alive = (z >= TORSO_Z_RANGE[0]) & (z <= TORSO_Z_RANGE[1])
        return out, alive

    # ------------------------------------------------------------------ observation
    def observe(self, state: np.ndarray) -> np.ndarray:
        qpos, qvel = self.qpos(state), self.qvel(state)
        parts = [qpos, qvel]
        if self.contact_forces:
            parts.append(state[:, -3 - self.n_contact:-3])
        return np.concatenate(parts + [quat_to_matrix(qpos[:, 3:7]), state[:, -3:]], axis=1)

    def achieved_goal(self, state: np.ndarray) -> np.ndarray:
        return state[:, -3:-1]

    @property
    def policy_input_dim(self) -> int:
        extra = 3 if self.obs_extras == "supplement" else (2 if self.maze is None else 0)
        return self.obs_dim + self.goal_dim + extra

    def observation_input(self, observation: np.ndarray, goal: np.ndarray) -> np.ndarray:
        achieved = observation[:, -3:-1]  # the centre of mass's x, y: f(s), the observation's end
        parts = [observation, goal]
        if self.obs_extras == "supplement":
            to_goal = goal - achieved
            parts += [to_goal, np.linalg.norm(to_goal, axis=1, keepdims=True)]
        elif self.maze is None:
            parts.append(achieved)
        return np.concatenate(parts, axis=1)

    # ------------------------------------------------------------------ goal space
    def is_feasible(self, goals: np.ndarray) -> np.ndarray:
        return self.feasible.contains(goals)

    def test_goals(self) -> np.ndarray:
        if self.maze is not None:
            return self.maze.cell_grid(self.eval_cell_resolution)
        axes = [np.linspace(lo, hi, 2 * self.eval_grid + 1)[1::2] for lo, hi in zip(self.goal_low, self.goal_high)]
        gx, gy = np.meshgrid(*axes, indexing="xy")
        return np.stack([gx.ravel(), gy.ravel()], axis=1)

    def sample_feasible(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.feasible.sample(n, rng)


def render(task: AntTask, state: np.ndarray | None = None, goal: np.ndarray | None = None, size: int = 480,
           distance: float | None = None, elevation: float = -55.0) -> np.ndarray:
    """An offscreen RGB image (size x size x 3) of the task: the ant at ``state`` (one row; default
    the reset pose) and the goal marker at ``goal``. Needs an OpenGL context (MUJOCO_GL=egl on a
    headless machine); raises RuntimeError naming the cause when there is none."""
    data = mujoco.MjData(task.model)
    row = task.reset_batch(1, None)[0] if state is None else np.asarray(state)
    data.qpos[:] = task.qpos(row[None])[0]
    if goal is not None:
        data.mocap_pos[0, :2] = goal
    mujoco.mj_forward(task.model, data)
    camera = mujoco.MjvCamera()
    centre = (task.goal_low + task.goal_high) / 2 if task.maze is not None else np.zeros(2)
    camera.lookat[:] = [centre[0], centre[1], 0.0]
    camera.distance = distance or (1.35 * float(np.max(task.goal_high - task.goal_low)) if task.maze is not None else 6.0)
    camera.elevation, camera.azimuth = elevation, 90.0
    try:
        with mujoco.Renderer(task.model, size, size) as renderer:
            renderer.update_scene(data, camera)
            return renderer.render().copy()
    except Exception as err:  # no GL context: mujoco raises several types
        raise RuntimeError(f"offscreen rendering unavailable (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): "
                           f"{type(err).__name__}: {err}") from None


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (row-major, flattened to 9) of unit quaternions (w, x, y, z), batched."""
    w, x, y, z = (quat[:, i] for i in range(4))
    return np.stack([
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
    ], axis=1)
