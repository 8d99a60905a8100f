"""Hyperparameters: frozen, validated dataclasses, one per component, composed into ExperimentConfig.

Every field has a docstring and is checked on construction, so a wrong value fails at once with
one line naming the key, the value and the allowed range. Profiles (``supplement``, ``code``) and
scales (``smoke``, ``quick``, ``paper``) that fill these fields live in ``profiles.py``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import typing
from dataclasses import dataclass, field
from typing import Any, Optional

from goalgan_core.errors import ConfigError
from goalgan_core.methods import METHOD_SPECS

ENVS = ("point-maze", "multi-path-maze", "maze", "point-nd", "free-ant", "ant-maze")
"""The built-in tasks (``goalgan_core.tasks``; user tasks: register_task, module:factory, gym:ENV_ID)."""
METHODS = tuple(spec.name for spec in METHOD_SPECS)
"""Goal generators of the paper (``goalgan_core.methods``; ``goals.GENERATORS`` builds them)."""
PROFILES = ("supplement", "code")
SCALES = ("smoke", "quick", "paper")


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise ConfigError(message)


@dataclass(frozen=True)
class EnvConfig:
    """The goal-reaching task."""

    name: str = "point-maze"
    """Task id: point-maze (U-maze), multi-path-maze, maze (with maze_file), point-nd, free-ant,
    ant-maze (the Ant in the U-maze, or in maze_file), a registered task (register_task), a plugin
    module:factory, or gym:ENV_ID (``goalgan_core.tasks``)."""
    dim: int = 2
    """Dimension N of the point mass (point-nd only; mazes are 2-D)."""
    maze_file: Optional[str] = None
    """Path of a maze text file (envs 'maze' and 'ant-maze'): '#' wall, '.' free, 'S' start."""
    horizon: int = 400
    """Training episode length T in steps (the episode also ends on success)."""
    eval_horizon: int = 400
    """Episode length used by the coverage evaluation."""
    accel_max: float = 5.0
    """Largest acceleration per dimension in m/s^2 (policy output in [-1, 1] is scaled by it)."""
    v_max: float = 5.0
    """Speed limit per dimension in m/s."""
    epsilon: Optional[float] = None
    """Success radius in goal space; None = the task's default (0.3 maze, 0.3*sqrt(N/2) N-dim)."""
    dist_reward_weight: float = 0.0
    """w of the dense shaping reward -w * ||f(s) - g|| added at every step (method uniform-l2;
    the code's extend_dist_rew). The success reward and termination are kept."""
    obs_extras: str = "rllab"
    """Ant policy input: 'rllab' = observation + goal (Free Ant: + CoM x, y, the code's
    append_transformed_obs); 'supplement' = observation + goal + vector CoM->goal + distance (B.1)."""
    contact_forces: bool = False
    """Ant: also observe the bodies' external contact forces clipped to [-1, 1] (90 values), as the
    rllab observation does; costs a forward pass per episode and step (see benchmarks/ant.py)."""

    def __post_init__(self) -> None:
        # which names exist, and what each task takes, is the task registry's (tasks.check_env)
        _check(isinstance(self.name, str) and bool(self.name), f"env.name={self.name!r} must name a task")
        _check(2 <= self.dim <= 10, f"env.dim={self.dim} is out of range; use 2..10")
        _check(self.obs_extras in ("rllab", "supplement"),
               f"env.obs_extras={self.obs_extras!r} is unknown; use 'rllab' or 'supplement'")
        _check(self.horizon >= 1, f"env.horizon={self.horizon} must be >= 1")
        _check(self.eval_horizon >= 1, f"env.eval_horizon={self.eval_horizon} must be >= 1")
        _check(self.accel_max > 0, f"env.accel_max={self.accel_max} must be > 0")
        _check(self.v_max > 0, f"env.v_max={self.v_max} must be > 0")
        _check(self.epsilon is None or self.epsilon > 0, f"env.epsilon={self.epsilon} must be > 0")
        _check(self.dist_reward_weight >= 0, f"env.dist_reward_weight={self.dist_reward_weight} must be >= 0")


@dataclass(frozen=True)
class PolicyConfig:
    """Gaussian MLP policy pi(a | s, g); the goal is appended to the observation."""

    hidden_sizes: tuple[int, ...] = (32, 32)
    """Hidden layer widths (tanh units)."""
    init_std: float = 1.0
    """Initial standard deviation of the state-independent Gaussian."""
    learn_std: bool = True
    """Learn the log-std (False keeps it at init_std, as some of the authors' runs)."""

    def __post_init__(self) -> None:
        _check(len(self.hidden_sizes) >= 1 and all(h >= 1 for h in self.hidden_sizes),
               f"policy.hidden_sizes={self.hidden_sizes} must be one or more positive widths")
        _check(self.init_std > 0, f"policy.init_std={self.init_std} must be > 0")


@dataclass(frozen=True)
class TRPOConfig:
    """TRPO with GAE (rllab defaults where the paper is silent)."""

    max_kl: float = 0.01
    """KL step size delta: mean KL(old || new) <= max_kl after each update."""
    cg_iters: int = 10
    """Conjugate-gradient iterations for the natural-gradient direction."""
    cg_damping: float = 1e-5
    """Damping added to the Fisher-vector product (rllab reg_coeff)."""
    backtrack_ratio: float = 0.8
    """Line-search shrink factor."""
    max_backtracks: int = 15
    """Line-search steps before the update is rolled back."""
    gamma: float = 0.998
    """Discount factor."""
    gae_lambda: float = 0.995
    """GAE lambda."""
    batch_size: int = 100
    """Size of one TRPO batch, complete episodes only, in units of batch_unit."""
    batch_unit: str = "episodes"
    """'episodes' (supplement: 100 episodes) or 'steps' (code: 20 000 steps)."""
    inner_iterations: int = 5
    """TRPO iterations per outer iteration ('update_policy')."""
    n_envs: int = 128
    """Episodes stepped side by side in the batched collector (speed only, not results-relevant
    beyond the random stream)."""
    overshoot: str = "slots"
    """How a 'steps' batch ends. 'slots': episodes start while fewer than batch_size steps were
    taken (up to one partial episode per slot over the budget); 'episode': they start only while
    the steps taken plus the running episodes' remaining horizons are below it (less than one
    episode over, as rllab's sampler; ``rollouts.collect``)."""
    chunk_rows: int = 0
    """0: TRPO's passes over a batch run on the whole batch at once; N > 0: in chunks of N rows
    on the run's threads with the hand-written Fisher-vector product (``learner.chunked``; same
    mathematics, float32 sums in another order; results do not depend on the thread count)."""

    def __post_init__(self) -> None:
        _check(0 < self.max_kl < 1, f"trpo.max_kl={self.max_kl} must be in (0, 1)")
        _check(self.cg_iters >= 1, f"trpo.cg_iters={self.cg_iters} must be >= 1")
        _check(self.cg_damping >= 0, f"trpo.cg_damping={self.cg_damping} must be >= 0")
        _check(0 < self.backtrack_ratio < 1, f"trpo.backtrack_ratio={self.backtrack_ratio} must be in (0, 1)")
        _check(self.max_backtracks >= 1, f"trpo.max_backtracks={self.max_backtracks} must be >= 1")
        _check(0 < self.gamma <= 1, f"trpo.gamma={self.gamma} must be in (0, 1]")
        _check(0 <= self.gae_lambda <= 1, f"trpo.gae_lambda={self.gae_lambda} must be in [0, 1]")
        _check(self.batch_unit in ("episodes", "steps"),
               f"trpo.batch_unit={self.batch_unit!r} is unknown; use 'episodes' or 'steps'")
        _check(self.batch_size >= 2, f"trpo.batch_size={self.batch_size} must be >= 2")
        _check(self.inner_iterations >= 1, f"trpo.inner_iterations={self.inner_iterations} must be >= 1")
        _check(self.n_envs >= 1, f"trpo.n_envs={self.n_envs} must be >= 1")
        _check(self.overshoot in ("slots", "episode"),
               f"trpo.overshoot={self.overshoot!r} is unknown; use 'slots' or 'episode'")
        _check(self.chunk_rows >= 0, f"trpo.chunk_rows={self.chunk_rows} must be >= 0 (0: whole batch)")


@dataclass(frozen=True)
class GoalsConfig:
    """Goal generation: Goal GAN (paper §4, supplement A), labels, replay; shared by all generators."""

    n_new_goals: int = 200
    """Goals drawn from the generator per outer iteration (2/3 of the list)."""
    n_old_goals: int = 100
    """Goals drawn from the replay buffer per outer iteration (1/3 of the list)."""
    r_min: float = 0.1
    """GOID lower bound on the estimated success probability."""
    r_max: float = 0.9
    """GOID upper bound."""
    min_attempts: int = 2
    """A goal is labelled only if it was attempted at least this often."""
    label_source: str = "trpo"
    """'trpo': labels from the policy-update rollouts (supplement C, "ours");
    'rollouts': from label_rollouts new rollouts of the updated policy ("true label")."""
    label_rollouts: int = 3
    """Rollouts per goal when label_source='rollouts'."""
    noise_dim: int = 4
    """Dimension of the generator's standard-normal input z."""
    generator_hidden: tuple[int, ...] = (128, 128)
    """Generator hidden widths (ReLU), tanh output."""
    discriminator_hidden: tuple[int, ...] = (256, 256)
    """Discriminator hidden widths, linear scalar output."""
    discriminator_leaky_slope: float = 0.0
    """Negative slope of the discriminator's leaky ReLU (0 = ReLU; the code uses 0.1)."""
    lr: float = 1e-3
    """RMSProp learning rate for both networks."""
    gan_batch_size: int = 64
    """Labelled goals (and as many generated goals) per discriminator step."""
    gan_iterations: int = 200
    """GAN iterations (1 D step + 1 G step) per outer iteration."""
    pretrain_iterations: int = 200
    """GAN iterations on the states visited by the initial policy (all labels 1)."""
    init_states: int = 10000
    """Goal-space states of the initial policy collected for the GAN initialisation."""
    goal_noise: float = 1.0
    """Std of the Gaussian noise added to each generated goal (supplement: unit variance)."""
    lsgan_a: float = -1.0
    """LSGAN target of D for generated and non-GOID goals."""
    lsgan_b: float = 1.0
    """LSGAN target of D for GOID goals."""
    lsgan_c: float = 0.0
    """LSGAN target the generator pushes D(G(z)) to (paper 0, code 1)."""
    replay_radius: Optional[float] = None
    """Novelty radius delta of the replay buffer; None = the task's success epsilon."""
    replay_on_policy: int = 0
    """Goal-space states visited by the current policy added to the replay each iteration
    (code: 10 000 in mazes; 0 = off)."""
    progress_threshold: float = 0.1
    """goal-gan-progress: label 1 when |R̄_after - R̄_before| >= this (supplement C, eps_LP)."""
    progress_rollouts: int = 3
    """goal-gan-progress: new rollouts per goal for each of the two success estimates."""
    gan_scale: str = "2r"
    """How goals are normalised for the GAN: x = (g - centre) / (2 r) ('2r', the authors' code
    since its commit 62e663a9, "allow state_bounds") or (g - centre) / r ('r', before it), with r
    the goal box's half-width (docs/fidelity.md)."""
    rmsprop_init: float = 0.0
    """Initial value of RMSProp's squared-gradient accumulator for both GAN networks: 0 as in
    torch, 1 as in TF1's RMSPropOptimizer, which the authors' code used (their first GAN steps
    were far smaller)."""
    init_state_order: str = "time"
    """Order in which the GAN pretraining sees the initial policy's visited states: 'time' (all
    parallel episodes step by step) or 'episode' (each episode's steps in a row, as the authors'
    generate_initial_goals ran episodes one after another)."""
    replay_state_source: str = "trpo"
    """Where the replay_on_policy states come from: 'trpo' (the last TRPO batch, whose goals are
    the curriculum's) or 'uniform' (new rollouts towards goals uniform over the goal box, as the
    authors' generate_initial_goals; teacher steps)."""

    def __post_init__(self) -> None:
        _check(self.n_new_goals >= 1, f"goals.n_new_goals={self.n_new_goals} must be >= 1")
        _check(self.n_old_goals >= 0, f"goals.n_old_goals={self.n_old_goals} must be >= 0")
        _check(0 <= self.r_min < self.r_max <= 1,
               f"goals.r_min={self.r_min}, goals.r_max={self.r_max}: need 0 <= r_min < r_max <= 1")
        _check(self.min_attempts >= 1, f"goals.min_attempts={self.min_attempts} must be >= 1")
        _check(self.label_source in ("trpo", "rollouts"),
               f"goals.label_source={self.label_source!r} is unknown; use 'trpo' or 'rollouts'")
        _check(self.label_rollouts >= 1, f"goals.label_rollouts={self.label_rollouts} must be >= 1")
        _check(self.noise_dim >= 1, f"goals.noise_dim={self.noise_dim} must be >= 1")
        for name in ("generator_hidden", "discriminator_hidden"):
            sizes = getattr(self, name)
            _check(len(sizes) >= 1 and all(h >= 1 for h in sizes),
                   f"goals.{name}={sizes} must be one or more positive widths")
        _check(0 <= self.discriminator_leaky_slope < 1,
               f"goals.discriminator_leaky_slope={self.discriminator_leaky_slope} must be in [0, 1)")
        _check(self.lr > 0, f"goals.lr={self.lr} must be > 0")
        _check(self.gan_batch_size >= 1, f"goals.gan_batch_size={self.gan_batch_size} must be >= 1")
        _check(self.gan_iterations >= 0, f"goals.gan_iterations={self.gan_iterations} must be >= 0")
        _check(self.pretrain_iterations >= 0, f"goals.pretrain_iterations={self.pretrain_iterations} must be >= 0")
        _check(self.init_states >= 1, f"goals.init_states={self.init_states} must be >= 1")
        _check(self.goal_noise >= 0, f"goals.goal_noise={self.goal_noise} must be >= 0")
        _check(self.lsgan_a != self.lsgan_b, "goals.lsgan_a and goals.lsgan_b must differ")
        _check(self.replay_radius is None or self.replay_radius > 0,
               f"goals.replay_radius={self.replay_radius} must be > 0")
        _check(self.replay_on_policy >= 0, f"goals.replay_on_policy={self.replay_on_policy} must be >= 0")
        _check(0 < self.progress_threshold <= 1, f"goals.progress_threshold={self.progress_threshold} must be in (0, 1]")
        _check(self.progress_rollouts >= 1, f"goals.progress_rollouts={self.progress_rollouts} must be >= 1")
        _check(self.gan_scale in ("2r", "r"), f"goals.gan_scale={self.gan_scale!r} is unknown; use '2r' or 'r'")
        _check(self.rmsprop_init >= 0, f"goals.rmsprop_init={self.rmsprop_init} must be >= 0")
        _check(self.init_state_order in ("time", "episode"),
               f"goals.init_state_order={self.init_state_order!r} is unknown; use 'time' or 'episode'")
        _check(self.replay_state_source in ("trpo", "uniform"),
               f"goals.replay_state_source={self.replay_state_source!r} is unknown; use 'trpo' or 'uniform'")


@dataclass(frozen=True)
class OracleConfig:
    """Rejection-sampling oracle (docs/methods.md): label uniform feasible goals with new rollouts, keep
    the GOID ones. Its labelling rollouts are counted as teacher steps, not training steps."""

    candidates: int = 300
    """Uniform feasible goals labelled per round (Free Ant code: 300; Ant Maze: 10 per free cell)."""
    keep: int = 50
    """GOID goals wanted per outer iteration (Free Ant code: 50; Ant Maze: 40)."""
    rollouts: int = 3
    """New rollouts per candidate goal."""
    max_rounds: int = 20
    """Rounds before giving up with fewer goals (the code loops forever; when none is GOID the
    last round's candidates are used, and the shortfall is logged)."""

    def __post_init__(self) -> None:
        _check(self.candidates >= 1, f"oracle.candidates={self.candidates} must be >= 1")
        _check(self.keep >= 1, f"oracle.keep={self.keep} must be >= 1")
        _check(self.rollouts >= 1, f"oracle.rollouts={self.rollouts} must be >= 1")
        _check(self.max_rounds >= 1, f"oracle.max_rounds={self.max_rounds} must be >= 1")


COMPETENCES = ("distance_ratio", "success")
INTERESTS = ("window", "rllab_compat")
MODE_DRAWS = ("per_goal", "fixed_counts")


@dataclass(frozen=True)
class SaggRiacConfig:
    """SAGG-RIAC (Baranes & Oudeyer 2013; docs/methods.md). Defaults: the supplement column of §2.7 and the [A] choices."""

    n_goals: int = 300
    """Goals self-generated per outer iteration (N_new; code 300, N-dim 200)."""
    zeta: int = 100
    """Window of competences over which a region's interest is computed."""
    gmax: int = 100
    """A region holding more entries than this is split (supplement 100; launchers 250/500)."""
    p_modes: tuple[float, ...] = (0.7, 0.2, 0.1)
    """Probabilities of mode 1 (interesting region), 2 (uniform), 3 (revisit worst goal)."""
    mode_draw: str = "per_goal"
    """'per_goal': each goal draws its mode (paper); 'fixed_counts': floor(N p_i) goals per mode (code)."""
    mode3_sigma: float = 0.31622776601683794
    """Std of mode 3's Gaussian noise in goal units: sqrt(0.1) (supplement: variance 0.1); code 0.1."""
    competence: str = "distance_ratio"
    """'distance_ratio': -||y_g - y_f|| / ||y_start - y_g|| clipped to [-1, 0], 0 on success;
    'success': the episode's 0/1 success (every shipped launcher)."""
    interest: str = "window"
    """'window': 0.5 |mean(older) - mean(newer)| over the last min(n, zeta) entries;
    'rllab_compat': the authors' slicing, divided by n (docs/methods.md)."""
    split_candidates: int = 50
    """Random (dimension, cut) candidates scored per split."""
    split_when_score_zero: bool = True
    """Split a full region even when every candidate scores 0 (the code; needed for Fig. 14's counts)."""
    insert_reached: bool = True
    """Also insert each episode's reached point y_f with top competence (supplement F.2)."""

    def __post_init__(self) -> None:
        _check(self.n_goals >= 1, f"sagg.n_goals={self.n_goals} must be >= 1")
        _check(self.zeta >= 2, f"sagg.zeta={self.zeta} must be >= 2")
        _check(self.gmax >= 1, f"sagg.gmax={self.gmax} must be >= 1")
        _check(len(self.p_modes) == 3 and all(p >= 0 for p in self.p_modes)
               and math.isclose(sum(self.p_modes), 1.0, abs_tol=1e-6),
               f"sagg.p_modes={self.p_modes} must be three non-negative numbers summing to 1, e.g. 0.7,0.2,0.1")
        _check(self.mode_draw in MODE_DRAWS,
               f"sagg.mode_draw={self.mode_draw!r} is unknown; choose one of {', '.join(MODE_DRAWS)}")
        _check(self.mode3_sigma >= 0, f"sagg.mode3_sigma={self.mode3_sigma} must be >= 0")
        _check(self.competence in COMPETENCES,
               f"sagg.competence={self.competence!r} is unknown; choose one of {', '.join(COMPETENCES)}")
        _check(self.interest in INTERESTS,
               f"sagg.interest={self.interest!r} is unknown; choose one of {', '.join(INTERESTS)}")
        _check(self.split_candidates >= 1, f"sagg.split_candidates={self.split_candidates} must be >= 1")


@dataclass(frozen=True)
class SelfPlayConfig:
    """Asymmetric self-play adapted to goal reaching (docs/methods.md, the code's repeat variant)."""

    n_goals: int = 200
    """Alice final points drawn (with replacement) as Bob's goals per outer iteration."""
    horizon_factor: int = 2
    """Alice's horizon is this times the task horizon (the budget is shared with Bob)."""
    stop_threshold: float = 0.99
    """Alice stops when tanh(a_stop) exceeds this."""
    reward_scale: float = 1.0
    """gamma in R_A = gamma * max(0, t_B - t_A)."""
    min_bob_horizon: int = 5
    """Bob's budget towards Alice's point is max(this, Alice's horizon - t_A)."""
    alice_iterations: int = 1
    """TRPO iterations of Alice per outer iteration (each on one TRPO batch)."""
    alice_hidden: tuple[int, ...] = (64, 64)
    """Alice's Gaussian MLP hidden widths."""
    alice_init_std: float = 1.0
    """Alice's initial action std (learned)."""

    def __post_init__(self) -> None:
        _check(self.n_goals >= 1, f"selfplay.n_goals={self.n_goals} must be >= 1")
        _check(self.horizon_factor >= 1, f"selfplay.horizon_factor={self.horizon_factor} must be >= 1")
        _check(0 < self.stop_threshold < 1, f"selfplay.stop_threshold={self.stop_threshold} must be in (0, 1)")
        _check(self.reward_scale > 0, f"selfplay.reward_scale={self.reward_scale} must be > 0")
        _check(self.min_bob_horizon >= 1, f"selfplay.min_bob_horizon={self.min_bob_horizon} must be >= 1")
        _check(self.alice_iterations >= 1, f"selfplay.alice_iterations={self.alice_iterations} must be >= 1")
        _check(len(self.alice_hidden) >= 1 and all(h >= 1 for h in self.alice_hidden),
               f"selfplay.alice_hidden={self.alice_hidden} must be one or more positive widths")
        _check(self.alice_init_std > 0, f"selfplay.alice_init_std={self.alice_init_std} must be > 0")


@dataclass(frozen=True)
class EvalConfig:
    """Coverage evaluation (supplement B.2; authors' maze_evaluate.py)."""

    cell_resolution: int = 4
    """Mazes: test goals at the centres of a k x k grid inside each free cell."""
    n_goals: int = 100
    """N-dim point mass: number of fixed test goals drawn uniformly from the feasible region.
    Free Ant: a k x k grid over the goal box with k = floor(sqrt(n_goals)) (100: supplement B.2's 10 x 10)."""
    n_rollouts: int = 3
    """Rollouts per test goal (stochastic policy)."""
    fresh_goals: bool = False
    """Draw n_goals new feasible goals at every evaluation (the authors' N-dim estimator, with
    n_rollouts = 1) instead of one fixed set of test goals."""

    def __post_init__(self) -> None:
        _check(self.cell_resolution >= 1, f"eval.cell_resolution={self.cell_resolution} must be >= 1")
        _check(self.n_goals >= 1, f"eval.n_goals={self.n_goals} must be >= 1")
        _check(self.n_rollouts >= 1, f"eval.n_rollouts={self.n_rollouts} must be >= 1")


@dataclass(frozen=True)
class RunConfig:
    """The outer loop and its bookkeeping."""

    method: str = "goal-gan"
    """Goal generator, one of METHODS (docs/methods.md)."""
    seed: int = 0
    """Seed of every random stream of the run."""
    outer_iterations: int = 300
    """Outer iterations (the x-axis of every learning curve)."""
    checkpoint_every: int = 10
    """Keep a policy checkpoint every this many outer iterations (and at the last one)."""
    profile: str = "supplement"
    """Hyperparameter profile the config was built from (informational)."""
    scale: str = "paper"
    """Budget scale the config was built from (informational)."""

    def __post_init__(self) -> None:
        _check(self.method in METHODS, f"run.method={self.method!r} is unknown; choose one of {', '.join(METHODS)}")
        _check(0 <= self.seed < 2**63, f"run.seed={self.seed} must be a non-negative integer")
        _check(self.outer_iterations >= 1, f"run.outer_iterations={self.outer_iterations} must be >= 1")
        _check(self.checkpoint_every >= 1, f"run.checkpoint_every={self.checkpoint_every} must be >= 1")
        _check(self.profile in PROFILES, f"run.profile={self.profile!r} is unknown; choose one of {', '.join(PROFILES)}")
        _check(self.scale in SCALES, f"run.scale={self.scale!r} is unknown; choose one of {', '.join(SCALES)}")


@dataclass(frozen=True)
class ExperimentConfig:
    """Everything a run needs; stored in full in each run directory's config.json."""

    env: EnvConfig = field(default_factory=EnvConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    trpo: TRPOConfig = field(default_factory=TRPOConfig)
    goals: GoalsConfig = field(default_factory=GoalsConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    run: RunConfig = field(default_factory=RunConfig)
    oracle: OracleConfig = field(default_factory=OracleConfig)
    sagg: SaggRiacConfig = field(default_factory=SaggRiacConfig)
    selfplay: SelfPlayConfig = field(default_factory=SelfPlayConfig)

    def __post_init__(self) -> None:
        method = self.run.method
        _check(method != "goal-gan-true-label" or self.goals.label_source == "rollouts",
               "method goal-gan-true-label labels from new rollouts; drop --set goals.label_source=trpo")
        _check(method != "uniform-l2" or self.env.dist_reward_weight > 0,
               "method uniform-l2 needs env.dist_reward_weight > 0 (its default is 1)")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "ExperimentConfig":
        """Rebuild (and re-validate) a config from ``to_dict`` output."""
        sections = {}
        for f in dataclasses.fields(cls):
            section_cls = _section_class(f.name)
            raw = data.get(f.name, {})
            if not isinstance(raw, dict):
                raise ConfigError(f"config section {f.name!r} must be a mapping, got {type(raw).__name__}")
            known = {sf.name for sf in dataclasses.fields(section_cls)}
            unknown = set(raw) - known
            if unknown:
                raise ConfigError(f"unknown key {f.name}.{sorted(unknown)[0]}; known keys: {', '.join(sorted(known))}")
            hints = typing.get_type_hints(section_cls)
            values = {k: _from_json(v, hints[k], f"{f.name}.{k}") for k, v in raw.items()}
            sections[f.name] = section_cls(**values)
        return cls(**sections)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)


def _section_class(name: str) -> type:
    return typing.get_type_hints(ExperimentConfig)[name]


def _from_json(value: Any, tp: Any, key: str) -> Any:
    """Convert a JSON value (lists for tuples) to the field type, with a clear error."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is typing.Union:  # Optional[X]
        if value is None:
            return None
        return _from_json(value, [a for a in args if a is not type(None)][0], key)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key}={value!r} must be a list of integers, e.g. {key}=64,64")
        return tuple(_from_json(v, args[0], key) for v in value)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}={value!r} must be true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{key}={value!r} must be an integer")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{key}={value!r} must be a finite number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}={value!r} must be a string")
        return value
    raise ConfigError(f"{key}: unsupported type {tp}")  # pragma: no cover - programming error


def parse_value(text: str, tp: Any, key: str) -> Any:
    """Parse a ``--set section.key=value`` string into the field's type."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is typing.Union:
        if text.lower() in ("none", "null", ""):
            return None
        return parse_value(text, [a for a in args if a is not type(None)][0], key)
    if origin is tuple:
        parts = [p for p in text.replace("(", "").replace(")", "").split(",") if p.strip()]
        return tuple(parse_value(p.strip(), args[0], key) for p in parts)
    if tp is bool:
        if text.lower() in ("true", "1", "yes"):
            return True
        if text.lower() in ("false", "0", "no"):
            return False
        raise ConfigError(f"{key}={text!r} must be true or false")
    if tp is int:
        try:
            return int(text)
        except ValueError:
            raise ConfigError(f"{key}={text!r} must be an integer") from None
    if tp is float:
        try:
            value = float(text)
        except ValueError:
            raise ConfigError(f"{key}={text!r} must be a number") from None
        if not math.isfinite(value):
            raise ConfigError(f"{key}={text!r} must be a finite number")
        return value
    return text


def resolve_key(key: str) -> tuple[str, str, Any]:
    """Check a dotted ``section.key`` and return (section, key, field type)."""
    sections = {f.name for f in dataclasses.fields(ExperimentConfig)}
    if key.count(".") != 1:
        raise ConfigError(f"--set key {key!r} must look like section.key, e.g. trpo.max_kl "
                          f"(sections: {', '.join(sorted(sections))})")
    section, name = key.split(".")
    if section not in sections:
        raise ConfigError(f"--set key {key!r}: unknown section {section!r}; choose one of {', '.join(sorted(sections))}")
    hints = typing.get_type_hints(_section_class(section))
    if name not in hints:
        raise ConfigError(f"--set key {key!r}: unknown key {name!r}; known keys of {section}: {', '.join(sorted(hints))}")
    return section, name, hints[name]


def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each field of a config dataclass (read from its source)."""
    import ast
    import inspect
    import textwrap

    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for node, nxt in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and isinstance(nxt, ast.Expr) \
                and isinstance(getattr(nxt, "value", None), ast.Constant) and isinstance(nxt.value.value, str):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def config_keys() -> list[dict[str, str]]:
    """Every ``--set`` key: section.key, type, default (before profiles and scales) and its doc."""
    rows = []
    for section in dataclasses.fields(ExperimentConfig):
        cls = _section_class(section.name)
        hints, docs = typing.get_type_hints(cls), field_docs(cls)
        for f in dataclasses.fields(cls):
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            tp = hints[f.name]
            name = getattr(tp, "__name__", None) if typing.get_origin(tp) is None else None
            rows.append({"key": f"{section.name}.{f.name}", "type": name or str(tp).replace("typing.", ""),
                         "default": repr(default), "doc": docs.get(f.name, "")})
    return rows
