"""Hyperparameters: frozen, validated dataclasses, one per component, composed into ExperimentConfig.

Every field has a docstring and a rule in its metadata (``knob``), checked on construction, so a
wrong value fails at once with one line naming the key, the value and the allowed range; values
arrive as JSON or as ``--set`` text and pass through one converter (``coerce``). Profiles (``supplement``, ``code``) and
scales (``smoke``, ``quick``, ``paper``) that fill these fields live in ``profiles.py``.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import types
import typing
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar, Optional

from goalgan_core.errors import ConfigError
from goalgan_core.methods import METHOD_SPECS, UNKNOWN, is_method

METHODS = tuple(spec.name for spec in METHOD_SPECS)
"""Goal generators of the paper and the teachers after it (``goalgan_core.methods``;
``goals.GENERATORS`` builds them)."""
PROFILES = ("supplement", "code")
DEFAULT_PROFILE = "code"
"""The profile of every committed run, figure and report, so a command without ``--profile`` gives
numbers that match the pages (the supplement's values differ: docs/profiles.md)."""
SCALES = ("smoke", "quick", "paper")


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise ConfigError(message)


def _check_p_modes(key: str, p_modes: tuple[float, ...]) -> None:
    """SAGG-RIAC's and RIAC's three mode probabilities (region, uniform, low-level) are a
    distribution."""
    _check(len(p_modes) == 3 and all(p >= 0 for p in p_modes) and math.isclose(sum(p_modes), 1.0, abs_tol=1e-6),
           f"{key}={p_modes} must be three non-negative numbers summing to 1, e.g. 0.7,0.2,0.1")


@dataclass(frozen=True)
class Rule:
    """What a field's value must satisfy, and the words that say so in its one-line error."""

    holds: Callable[[Any], bool]
    says: str


def at_least(low: float) -> Rule:
    return Rule(lambda v: v >= low, f"must be >= {low}")


def above(low: float) -> Rule:
    return Rule(lambda v: v > low, f"must be > {low}")


def within(low: float, high: float, brackets: str = "[]") -> Rule:
    """low..high; brackets '()' '(]' '[)' '[]' say which ends are open."""
    def holds(v: Any) -> bool:
        return (v > low if brackets[0] == "(" else v >= low) and (v < high if brackets[1] == ")" else v <= high)
    return Rule(holds, f"must be in {brackets[0]}{low}, {high}{brackets[1]}")


def one_of(*names: str) -> Rule:
    listed = " or ".join(repr(n) for n in names) if len(names) == 2 else "one of " + ", ".join(names)
    return Rule(lambda v: v in names, f"is unknown; use {listed}")


WIDTHS = Rule(lambda v: len(v) >= 1 and all(h >= 1 for h in v), "must be one or more positive widths, e.g. 64,64")
SIZES = Rule(lambda v: len(v) >= 1 and all(k >= 1 for k in v), "must be one or more positive mixture sizes, e.g. 2,3,4")


def knob(default: Any, rule: Optional[Rule] = None) -> Any:
    """A config field with its default and the rule its value must satisfy (None always passes
    an Optional field)."""
    return field(default=default, metadata={"rule": rule} if rule is not None else {})


class Section:
    """Base of the config sections: checks every field against the rule in its metadata."""

    SECTION: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            rule, value = f.metadata.get("rule"), getattr(self, f.name)
            if rule is not None and value is not None and not rule.holds(value):
                raise ConfigError(f"{self.SECTION}.{f.name}={value!r} {rule.says}")
        self.check()

    def check(self) -> None:
        """Rules between fields (one-line ConfigError)."""


@dataclass(frozen=True)
class EnvConfig(Section):
    """The goal-reaching task."""

    SECTION: ClassVar[str] = "env"

    name: str = "point-maze"
    """Task id: point-maze (U-maze), multi-path-maze, maze (with maze_file), point-nd, free-ant,
    ant-maze (the Ant in the U-maze, or in maze_file), a registered task (register_task), a plugin
    module:factory, or gym:ENV_ID (``goalgan_core.tasks``)."""
    dim: int = knob(2, within(2, 10))
    """Dimension N of the point mass (point-nd only; mazes are 2-D)."""
    maze_file: Optional[str] = None
    """Path of a maze text file (envs 'maze' and 'ant-maze'): '#' wall, '.' free, 'S' start."""
    horizon: int = knob(400, at_least(1))
    """Training episode length T in steps (the episode also ends on success)."""
    eval_horizon: int = knob(400, at_least(1))
    """Episode length used by the coverage evaluation."""
    accel_max: float = knob(5.0, above(0))
    """Largest acceleration per dimension in m/s^2 (policy output in [-1, 1] is scaled by it)."""
    v_max: float = knob(5.0, above(0))
    """Speed limit per dimension in m/s."""
    epsilon: Optional[float] = knob(None, above(0))
    """Success radius in goal space; None = the task's default (0.3 maze, 0.3*sqrt(N/2) N-dim)."""
    only_feasible: bool = True
    """A goal within epsilon counts as reached only if it is feasible (the authors'
    GoalExplorationEnv ``only_feasible``, on in their launchers from 2017-05-13 on). False counts
    every goal within epsilon, as their code before that: goals just outside the feasible set are
    then reached from its edge (docs/fidelity.md item 11)."""
    dist_reward_weight: float = knob(0.0, at_least(0))
    """w of the dense shaping reward -w * ||f(s) - g|| added at every step (method uniform-l2;
    the code's extend_dist_rew). The success reward and termination are kept."""
    obs_extras: str = knob("rllab", one_of("rllab", "supplement"))
    """Ant policy input: 'rllab' = observation + goal (Free Ant: + CoM x, y, the code's
    append_transformed_obs); 'supplement' = observation + goal + vector CoM->goal + distance (B.1)."""
    contact_forces: bool = False
    """Ant: also observe the bodies' external contact forces clipped to [-1, 1] (90 values), as the
    rllab observation does; costs a forward pass per episode and step (see benchmarks/ant.py)."""

    def check(self) -> None:
        # which names exist, and what each task takes, is the task registry's (tasks.check_env)
        _check(isinstance(self.name, str) and bool(self.name), f"env.name={self.name!r} must name a task")


@dataclass(frozen=True)
class PolicyConfig(Section):
    """Gaussian MLP policy pi(a | s, g); the goal is appended to the observation."""

    SECTION: ClassVar[str] = "policy"

    hidden_sizes: tuple[int, ...] = knob((32, 32), WIDTHS)
    """Hidden layer widths (tanh units)."""
    init_std: float = knob(1.0, above(0))
    """Initial standard deviation of the state-independent Gaussian."""
    learn_std: bool = True
    """Learn the log-std (False keeps it at init_std, as some of the authors' runs)."""


GOAL_DRAWS = ("first-pass", "iid")


@dataclass(frozen=True)
class TRPOConfig(Section):
    """TRPO with GAE (rllab defaults where the paper is silent)."""

    SECTION: ClassVar[str] = "trpo"

    max_kl: float = knob(0.01, within(0, 1, "()"))
    """KL step size delta: mean KL(old || new) <= max_kl after each update."""
    cg_iters: int = knob(10, at_least(1))
    """Conjugate-gradient iterations for the natural-gradient direction."""
    cg_damping: float = knob(1e-5, at_least(0))
    """Damping added to the Fisher-vector product (rllab reg_coeff)."""
    backtrack_ratio: float = knob(0.8, within(0, 1, "()"))
    """Line-search shrink factor."""
    max_backtracks: int = knob(15, at_least(1))
    """Line-search steps before the update is rolled back."""
    gamma: float = knob(0.998, within(0, 1, "(]"))
    """Discount factor."""
    gae_lambda: float = knob(0.995, within(0, 1))
    """GAE lambda."""
    batch_size: int = knob(100, at_least(2))
    """Size of one TRPO batch, complete episodes only, in units of batch_unit."""
    batch_unit: str = knob("episodes", one_of("episodes", "steps"))
    """'episodes' (supplement: 100 episodes) or 'steps' (code: 20 000 steps)."""
    inner_iterations: int = knob(5, at_least(1))
    """TRPO iterations per outer iteration ('update_policy')."""
    n_envs: int = knob(128, at_least(1))
    """Episodes stepped side by side in the batched collector. It changes results: it decides
    which goal each slot's episodes get and the order in which the random stream is drawn, so a
    run is reproducible for its own n_envs and another value is another run (of the same
    distribution). Larger is faster, up to the batch's episode count."""
    overshoot: str = knob("slots", one_of("slots", "episode"))
    """How a 'steps' batch ends. 'slots': episodes start while fewer than batch_size steps were
    taken (up to one partial episode per slot over the budget); 'episode': they start only while
    the steps taken plus the running episodes' remaining horizons are below it (less than one
    episode over, as rllab's sampler; ``rollouts.collect``)."""
    goal_draw: str = knob("first-pass", one_of(*GOAL_DRAWS))
    """How each episode of an outer iteration's batches gets its goal from the goal list:
    'first-pass' (the maze and Ant launchers) or 'iid' (the N-dim launcher); ``rollouts.GoalSchedule``."""
    chunk_rows: int = knob(8192, at_least(0))
    """N > 0: TRPO's passes over a batch run in chunks of N rows on the run's threads with the
    hand-written Fisher-vector product (``learner.chunked``; results do not depend on the thread
    count); 0: on the whole batch at once through autograd, the same mathematics with float32
    sums in another order and 1.3-1.4x slower on the point-mass tasks (docs/performance.md). A
    route key (``ROUTE_KEYS``): runs stored with 0 resume with 0."""
    products: str = knob("numpy", one_of("numpy", "torch"))
    """Whose matrix products the chunked Fisher-vector product runs on (``chunk_rows`` > 0; the
    conjugate gradient's products are most of TRPO's time): 'numpy', OpenBLAS, whose kernels the
    numerics pin fixes at ``Haswell``, which run at full speed on every AVX2 CPU; or 'torch', MKL,
    whose reproducible ``COMPATIBLE`` branch under the pin is about twice as slow on these skinny
    products (``benchmarks/blas_products.py``, docs/performance.md). The activations they reuse
    come from ``forward``. A route key: runs stored before it existed computed with 'torch'."""
    forward: str = knob("numpy", one_of("numpy", "torch"))
    """Where the chunked route's other passes run (``chunk_rows`` > 0): the old policy's values
    and the activations the Fisher-vector product reuses, the surrogate's gradient and the line
    search's surrogate and KL. 'numpy': float32 on numpy (the gradient written out as J^T of the
    loss's derivative in the mean, like the Fisher-vector product, and the log-std's closed
    form); 'torch': torch's forward passes and autograd. A route key: runs stored before it
    existed computed with 'torch'."""


FIT_ALL_RULES = ("attempted", "attempted-goid-replay", "visited")


@dataclass(frozen=True)
class GoalsConfig(Section):
    """Goal generation: Goal GAN (paper §4, supplement A), labels, replay; shared by all generators."""

    SECTION: ClassVar[str] = "goals"

    n_new_goals: int = knob(200, at_least(1))
    """Goals drawn from the generator per outer iteration (2/3 of the list)."""
    n_old_goals: int = knob(100, at_least(0))
    """Goals drawn from the replay buffer per outer iteration (1/3 of the list)."""
    r_min: float = knob(0.1, within(0, 1))
    """GOID lower bound on the estimated success probability."""
    r_max: float = knob(0.9, within(0, 1))
    """GOID upper bound."""
    min_attempts: int = knob(2, at_least(1))
    """A goal is labelled only if it was attempted at least this often."""
    label_source: str = knob("trpo", one_of("trpo", "rollouts"))
    """'trpo': labels from the policy-update rollouts (supplement C, "ours");
    'rollouts': from label_rollouts new rollouts of the updated policy ("true label")."""
    label_rollouts: int = knob(3, at_least(1))
    """Rollouts per goal when label_source='rollouts'."""
    noise_dim: int = knob(4, at_least(1))
    """Dimension of the generator's standard-normal input z."""
    generator_hidden: tuple[int, ...] = knob((128, 128), WIDTHS)
    """Generator hidden widths (ReLU), tanh output."""
    discriminator_hidden: tuple[int, ...] = knob((256, 256), WIDTHS)
    """Discriminator hidden widths, linear scalar output."""
    discriminator_leaky_slope: float = knob(0.0, within(0, 1, "[)"))
    """Negative slope of the discriminator's leaky ReLU (0 = ReLU; the code uses 0.1)."""
    lr: float = knob(1e-3, above(0))
    """RMSProp learning rate for both networks."""
    gan_batch_size: int = knob(64, at_least(1))
    """Labelled goals (and as many generated goals) per discriminator step."""
    gan_iterations: int = knob(200, at_least(0))
    """GAN iterations (1 D step + 1 G step) per outer iteration."""
    pretrain_iterations: int = knob(200, at_least(0))
    """GAN iterations on the states visited by the initial policy (all labels 1)."""
    init_states: int = knob(10000, at_least(1))
    """Goal-space states of the initial policy collected for the GAN initialisation."""
    goal_noise: float = knob(1.0, at_least(0))
    """Std of the Gaussian noise added to each generated goal (supplement: unit variance)."""
    lsgan_a: float = -1.0
    """LSGAN target of D for generated and non-GOID goals."""
    lsgan_b: float = 1.0
    """LSGAN target of D for GOID goals."""
    lsgan_c: float = 0.0
    """LSGAN target the generator pushes D(G(z)) to (paper 0, code 1)."""
    replay_radius: Optional[float] = knob(None, above(0))
    """Novelty radius delta of the replay buffer; None = the task's success epsilon."""
    replay_on_policy: int = knob(0, at_least(0))
    """Goal-space states visited by the current policy added to the replay each iteration
    (code: 10 000 in mazes; 0 = off)."""
    progress_threshold: float = knob(0.1, within(0, 1, "(]"))
    """goal-gan-progress: label 1 when |R̄_after - R̄_before| >= this (supplement C, eps_LP)."""
    progress_rollouts: int = knob(3, at_least(1))
    """goal-gan-progress: new rollouts per goal for each of the two success estimates."""
    gan_scale: str = knob("2r", one_of("2r", "r"))
    """How goals are normalised for the GAN: x = (g - centre) / (2 r) ('2r', the authors' code
    since its commit 62e663a9, "allow state_bounds") or (g - centre) / r ('r', before it), with r
    the goal box's half-width (docs/fidelity.md)."""
    rmsprop_init: float = knob(0.0, at_least(0))
    """Initial value of RMSProp's squared-gradient accumulator for both GAN networks: 0 as in
    torch, 1 as in TF1's RMSPropOptimizer, which the authors' code used (their first GAN steps
    were far smaller)."""
    init_state_order: str = knob("time", one_of("time", "episode"))
    """Order in which the GAN pretraining sees the initial policy's visited states: 'time' (all
    parallel episodes step by step) or 'episode' (each episode's steps in a row, as the authors'
    generate_initial_goals ran episodes one after another)."""
    replay_state_source: str = knob("trpo", one_of("trpo", "uniform"))
    """Where the replay_on_policy states come from: 'trpo' (the last TRPO batch, whose goals are
    the curriculum's) or 'uniform' (new rollouts towards goals uniform over the goal box, as the
    authors' generate_initial_goals; teacher steps)."""
    fit_all_rule: str = knob("attempted", one_of(*FIT_ALL_RULES))
    """What GAN fit all (``--method gan-fit-all``) fits, every point labelled 1: 'attempted' (the
    goals tried this iteration, all into the replay: the Free Ant launcher's GAN_all),
    'attempted-goid-replay' (the same GAN targets, only the GOID goals into the replay), or
    'visited' (as many states visited in the last TRPO batch as there are goals, into the replay
    too: the pretraining's rule every iteration)."""

    def check(self) -> None:
        _check(self.r_min < self.r_max,
               f"goals.r_min={self.r_min}, goals.r_max={self.r_max}: need 0 <= r_min < r_max <= 1")
        _check(self.lsgan_a != self.lsgan_b, "goals.lsgan_a and goals.lsgan_b must differ")


@dataclass(frozen=True)
class OracleConfig(Section):
    """Rejection-sampling oracle (docs/methods.md): label uniform feasible goals with new rollouts, keep
    the GOID ones. Its labelling rollouts are counted as teacher steps, not training steps."""

    SECTION: ClassVar[str] = "oracle"

    candidates: int = knob(300, at_least(1))
    """Uniform feasible goals labelled per round (Free Ant code: 300; Ant Maze: 10 per free cell)."""
    keep: int = knob(50, at_least(1))
    """GOID goals wanted per outer iteration (Free Ant code: 50; Ant Maze: 40)."""
    rollouts: int = knob(3, at_least(1))
    """New rollouts per candidate goal."""
    max_rounds: int = knob(20, at_least(1))
    """Rounds before giving up with fewer goals (the code loops forever; when none is GOID the
    last round's candidates are used, and the shortfall is logged)."""


COMPETENCES = ("distance_ratio", "success")
INTERESTS = ("window", "rllab_compat")
MODE_DRAWS = ("per_goal", "fixed_counts")


@dataclass(frozen=True)
class SaggRiacConfig(Section):
    """SAGG-RIAC (Baranes & Oudeyer 2013; docs/methods.md). Defaults: the supplement column of §2.7 and the [A] choices."""

    SECTION: ClassVar[str] = "sagg"

    n_goals: int = knob(300, at_least(1))
    """Goals self-generated per outer iteration (N_new; code 300, N-dim 200)."""
    zeta: int = knob(100, at_least(2))
    """Window of competences over which a region's interest is computed."""
    gmax: int = knob(100, at_least(1))
    """A region holding more entries than this is split (supplement 100; launchers 250/500)."""
    p_modes: tuple[float, ...] = (0.7, 0.2, 0.1)
    """Probabilities of mode 1 (interesting region), 2 (uniform), 3 (revisit worst goal)."""
    mode_draw: str = knob("per_goal", one_of(*MODE_DRAWS))
    """'per_goal': each goal draws its mode (paper); 'fixed_counts': floor(N p_i) goals per mode (code)."""
    mode3_sigma: float = knob(0.31622776601683794, at_least(0))
    """Std of mode 3's Gaussian noise in goal units: sqrt(0.1) (supplement: variance 0.1); code 0.1."""
    competence: str = knob("distance_ratio", one_of(*COMPETENCES))
    """'distance_ratio': -||y_g - y_f|| / ||y_start - y_g|| clipped to [-1, 0], 0 on success;
    'success': the episode's 0/1 success (every shipped launcher)."""
    interest: str = knob("window", one_of(*INTERESTS))
    """'window': 0.5 |mean(older) - mean(newer)| over the last min(n, zeta) entries;
    'rllab_compat': the authors' slicing, divided by n (docs/methods.md)."""
    split_candidates: int = knob(50, at_least(1))
    """Random (dimension, cut) candidates scored per split."""
    split_when_score_zero: bool = True
    """Split a full region even when every candidate scores 0 (the code; needed for Fig. 14's counts)."""
    insert_reached: bool = True
    """Also insert each episode's reached point y_f with top competence (supplement F.2)."""

    def check(self) -> None:
        _check_p_modes("sagg.p_modes", self.p_modes)


@dataclass(frozen=True)
class SelfPlayConfig(Section):
    """Asymmetric self-play adapted to goal reaching (docs/methods.md, the code's repeat variant)."""

    SECTION: ClassVar[str] = "selfplay"

    n_goals: int = knob(200, at_least(1))
    """Alice final points drawn (with replacement) as Bob's goals per outer iteration."""
    horizon_factor: int = knob(2, at_least(1))
    """Alice's horizon is this times the task horizon (the budget is shared with Bob)."""
    stop_threshold: float = knob(0.99, within(0, 1, "()"))
    """Alice stops when tanh(a_stop) exceeds this."""
    reward_scale: float = knob(1.0, above(0))
    """gamma in R_A = gamma * max(0, t_B - t_A)."""
    min_bob_horizon: int = knob(5, at_least(1))
    """Bob's budget towards Alice's point is max(this, Alice's horizon - t_A)."""
    alice_iterations: int = knob(1, at_least(1))
    """TRPO iterations of Alice per outer iteration (each on one TRPO batch)."""
    alice_hidden: tuple[int, ...] = knob((64, 64), WIDTHS)
    """Alice's Gaussian MLP hidden widths."""
    alice_init_std: float = knob(1.0, above(0))
    """Alice's initial action std (learned)."""


@dataclass(frozen=True)
class TeacherConfig(Section):
    """The curriculum teachers that came after Goal GAN (methods alp-gmm, covar-gmm, riac, mega;
    docs/methods.md, "Beyond the paper"). Defaults: the reference implementations' (teachDeepRL's
    alp_gmm.py, covar_gmm.py and riac.py; mrl's density curriculum), with one outer iteration's
    goal list where they count single episodes."""

    SECTION: ClassVar[str] = "teacher"

    n_goals: Optional[int] = knob(None, at_least(1))
    """Goals per outer iteration; None = Goal GAN's list length (goals.n_new_goals + goals.n_old_goals),
    so each teacher trains on as many goals as the methods it is compared with."""
    random_ratio: float = knob(0.2, within(0, 1))
    """ALP-GMM, Covar-GMM: share of goals drawn at random (``random_source``)."""
    random_source: str = knob("box", one_of("box", "achieved"))
    """ALP-GMM, Covar-GMM, RIAC: where their random share comes from: 'box', uniform over the
    goal box (the references'); 'achieved', the goals the policy achieved, the pool MEGA draws from
    (``mega_per_iteration``, ``mega_buffer``): the informed variants (``alp-gmm-informed``,
    ``riac-informed``), which separate knowing where the agent has been from a better teacher."""
    alp_window: int = knob(1, at_least(1))
    """ALP-GMM: the mixture is fitted on the (goal, ALP) pairs of the last this many outer
    iterations, refitted every iteration (reference: the last 250 episodes, every 250; here one
    outer iteration's list, 300 goals in the point-mass tasks). Uniform goals until then."""
    alp_components: tuple[int, ...] = knob(tuple(range(2, 11)), SIZES)
    """ALP-GMM: the mixture sizes tried at each fit; the lowest AIC wins."""
    covar_window: int = knob(3, at_least(2))
    """Covar-GMM: the mixture is fitted on the (goal, time, return) triples of the last this many
    outer iterations, so that time varies within a fit (within one iteration every goal was
    trained on at once). Uniform goals until then."""
    covar_components: tuple[int, ...] = knob(tuple(range(2, 11)), SIZES)
    """Covar-GMM: the mixture sizes tried at each fit (teachDeepRL's and TeachMyAgent's
    covar_gmm.py: 2-10)."""
    riac_max_region: int = knob(200, at_least(2))
    """RIAC: a region holding more (goal, return) pairs than this is split; also its ALP window."""
    riac_split_attempts: int = knob(50, at_least(1))
    """RIAC: random (dimension, cut) candidates per split."""
    riac_min_width: float = knob(1 / 15, within(0, 0.5))
    """RIAC: a child region is at least this share of the goal box along every axis."""
    riac_discard: float = knob(0.25, within(0, 1, "[)"))
    """RIAC: share of a full region's oldest pairs dropped when no cut is valid."""
    riac_p_modes: tuple[float, ...] = (0.7, 0.2, 0.1)
    """RIAC: probabilities of a goal uniform in a region drawn by ALP, uniform over the box, and
    the worst goal of a region drawn by ALP, mutated."""
    riac_mutation: float = knob(0.1, at_least(0))
    """RIAC: std of the mutation, in goal units."""
    riac_progress: str = knob("iterations", one_of("iterations", "pairs"))
    """RIAC: how a node's ALP splits its window into older and newer pairs: 'iterations', at the
    boundary between two outer iterations nearest the halves (0 while it holds one iteration);
    'pairs', at the halves (the reference's, which sees one episode at a time: here a node that
    receives a whole iteration's pairs at once would compare pairs of one policy)."""
    riac_empty_mutation: str = knob("region", one_of("region", "box"))
    """RIAC: the mutation mode's goal for a node with no pair yet: uniform in the node ('region'),
    or uniform over the whole box ('box', the rule of the runs before this key)."""
    mega_bandwidth: float = knob(0.1, above(0))
    """MEGA: Gaussian kernel bandwidth, on achieved goals standardised per axis."""
    mega_fit_samples: int = knob(10000, at_least(2))
    """MEGA: achieved goals (drawn from the buffer) the density is fitted on at each iteration."""
    mega_candidates: int = knob(10, at_least(1))
    """MEGA: achieved goals drawn per goal; the one of lowest density is chosen. mrl draws 100 for
    the one goal of an episode in its MEGA launcher (train_mega.py's ``--num_sampled_ags``; its
    curiosity module's own default is 500); for a list of 300 goals 10 keeps each goal from about
    the least dense tenth of the buffer (docs/methods.md: 10 against 100 is measured)."""
    mega_buffer: int = knob(100000, at_least(1))
    """MEGA: achieved goals kept (first in, first out)."""
    mega_per_iteration: int = knob(1000, at_least(1))
    """MEGA: achieved goals added per outer iteration, drawn from the states the policy visited."""

    def check(self) -> None:
        _check_p_modes("teacher.riac_p_modes", self.riac_p_modes)


@dataclass(frozen=True)
class EvalConfig(Section):
    """Coverage evaluation (supplement B.2; authors' maze_evaluate.py)."""

    SECTION: ClassVar[str] = "eval"

    cell_resolution: int = knob(4, at_least(1))
    """Mazes: test goals at the centres of a k x k grid inside each free cell."""
    n_goals: int = knob(100, at_least(1))
    """N-dim point mass: number of fixed test goals drawn uniformly from the feasible region.
    Free Ant: a k x k grid over the goal box with k = floor(sqrt(n_goals)) (100: supplement B.2's 10 x 10)."""
    n_rollouts: int = knob(3, at_least(1))
    """Rollouts per test goal (stochastic policy)."""
    fresh_goals: bool = False
    """Draw n_goals new feasible goals at every evaluation (the authors' N-dim estimator, with
    n_rollouts = 1) instead of one fixed set of test goals."""


@dataclass(frozen=True)
class RunConfig(Section):
    """The outer loop and its bookkeeping."""

    SECTION: ClassVar[str] = "run"

    method: str = knob("goal-gan", Rule(is_method, UNKNOWN))
    """Goal generator: one of METHODS, a method registered with ``register_method``, or a plugin
    ``module:factory`` (docs/methods.md)."""
    seed: int = knob(0, Rule(lambda v: 0 <= v < 2**63, "must be a non-negative integer"))
    """Seed of every random stream of the run."""
    outer_iterations: int = knob(300, at_least(1))
    """Outer iterations (the x-axis of every learning curve)."""
    checkpoint_every: int = knob(10, at_least(1))
    """Keep a policy checkpoint every this many outer iterations (and at the last one)."""
    profile: str = knob("none", one_of("none", *PROFILES))
    """Hyperparameter profile the config was built from (informational); 'none': the field
    defaults of ``ExperimentConfig()``, which are neither profile's (``build_config`` applies one)."""
    scale: str = knob("none", one_of("none", *SCALES))
    """Budget scale the config was built from (informational); 'none': no scale applied."""


ROUTE_KEYS: dict[str, Any] = {"trpo.chunk_rows": 0, "trpo.products": "torch", "trpo.forward": "torch"}
"""Config keys that choose how a run computes, not what: the same mathematics with float32 sums
in another order. A run keeps the value it started with when it resumes (``RunStore.create``)
and is compared with its siblings regardless of them (``goalgan reproduce``'s spread), so a
default can change for new runs without stopping, or setting apart, the runs under way. Each
maps to the value a stored config that lacks the key was computed with (``with_stored_route``)."""


def without_route(config: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``to_dict`` output without the route keys."""
    out = {section: dict(values) for section, values in config.items()}
    for key in ROUTE_KEYS:
        section, name = key.split(".")
        out.get(section, {}).pop(name, None)
    return out


def with_stored_route(config: dict[str, Any]) -> dict[str, Any]:
    """A stored config (``to_dict`` output, as config.json holds it) with the route keys it was
    written without set to the values it was computed with: a config stored before a route key
    existed has the route of its time, not today's default."""
    out = {section: dict(values) if isinstance(values, dict) else values for section, values in config.items()}
    for key, legacy in ROUTE_KEYS.items():
        section, name = key.split(".")
        if isinstance(out.get(section), dict):
            out[section].setdefault(name, legacy)
    return out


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
    teacher: TeacherConfig = field(default_factory=TeacherConfig)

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
        """Build (and validate) a config from ``to_dict`` output, or from values as ``--set``
        text (``coerce``)."""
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
            hints = _hints(section_cls)
            values = {k: coerce(v, hints[k], f"{f.name}.{k}") for k, v in raw.items()}
            sections[f.name] = section_cls(**values)
        return cls(**sections)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)


def _section_class(name: str) -> type:
    return _hints(ExperimentConfig)[name]


@functools.cache
def _hints(cls: type) -> typing.Mapping[str, Any]:
    """``typing.get_type_hints(cls)``, once per class: the annotations are strings (``from
    __future__ import annotations``), and evaluating them on every ``from_dict`` made building a
    config cost 20 ms, most of the reports' reading of the 300 runs' configs."""
    return types.MappingProxyType(typing.get_type_hints(cls))


def coerce(value: Any, tp: Any, key: str) -> Any:
    """The one converter to a field's type, from JSON values (lists for tuples) and from
    ``--set`` text alike, with a one-line error naming the key."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    text = isinstance(value, str)
    if origin is typing.Union:  # Optional[X]
        if value is None or (text and value.strip().lower() in ("none", "null", "")):
            return None
        return coerce(value, [a for a in args if a is not type(None)][0], key)
    if origin is tuple:
        if text:
            value = [p.strip() for p in value.replace("(", "").replace(")", "").split(",") if p.strip()]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key}={value!r} must be a list of integers, e.g. {key}=64,64")
        return tuple(coerce(v, args[0], key) for v in value)
    if tp is str:
        if not text:
            raise ConfigError(f"{key}={value!r} must be a string")
        return value
    if tp is bool:
        if text and value.strip().lower() in ("true", "1", "yes", "false", "0", "no"):
            return value.strip().lower() in ("true", "1", "yes")
        if not isinstance(value, bool):
            raise ConfigError(f"{key}={value!r} must be true or false")
        return value
    if tp is int:
        if text:
            try:
                return int(value)
            except ValueError:
                raise ConfigError(f"{key}={value!r} must be an integer") from None
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}={value!r} must be an integer")
        return value
    if tp is float:
        if text:
            try:
                value = float(value)
            except ValueError:
                raise ConfigError(f"{key}={value!r} must be a number") from None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{key}={value!r} must be a finite number")
        return float(value)
    raise ConfigError(f"{key}: unsupported type {tp}")  # pragma: no cover - programming error


def resolve_key(key: str) -> tuple[str, str, Any]:
    """Check a dotted ``section.key`` and return (section, key, field type)."""
    sections = {f.name for f in dataclasses.fields(ExperimentConfig)}
    if key.count(".") != 1:
        raise ConfigError(f"--set key {key!r} must look like section.key, e.g. trpo.max_kl "
                          f"(sections: {', '.join(sorted(sections))})")
    section, name = key.split(".")
    if section not in sections:
        raise ConfigError(f"--set key {key!r}: unknown section {section!r}; choose one of {', '.join(sorted(sections))}")
    hints = _hints(_section_class(section))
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
    """Every ``--set`` key: section.key, type, default (before profiles and scales), rule and doc."""
    rows = []
    for section in dataclasses.fields(ExperimentConfig):
        cls = _section_class(section.name)
        hints, docs = _hints(cls), field_docs(cls)
        for f in dataclasses.fields(cls):
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            tp = hints[f.name]
            name = getattr(tp, "__name__", None) if typing.get_origin(tp) is None else None
            rule = f.metadata.get("rule")
            rows.append({"key": f"{section.name}.{f.name}", "type": name or str(tp).replace("typing.", ""),
                         "default": repr(default), "rule": rule.says if rule is not None else "",
                         "doc": docs.get(f.name, "")})
    return rows
