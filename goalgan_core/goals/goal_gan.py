"""Goal GAN (paper §4.2, supplement A and B.4): an LSGAN whose discriminator also learns the GOID labels.

With label y_g for each training goal and constants (a, b, c) (Mao et al.'s LSGAN):

    D minimises  E_g[ y_g (D(g) - b)^2 + (1 - y_g) (D(g) - a)^2 ] + E_z[ (D(G(z)) - a)^2 ]
    G minimises  E_z[ (D(G(z)) - c)^2 ]

As in the authors' code, both D terms are one mean over a mixed batch (64 labelled goals + 64
generated ones); a GAN iteration is one D step then one G step on the same noise; RMSProp 1e-3.
Goals live in a normalised space x = (g - centre) / (2 r) where the tanh output of G lives
(``goals.gan_scale = 'r'``: (g - centre) / r, the authors' code before its commit 62e663a9).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from goalgan_core.config import GoalsConfig
from goalgan_core.goals.base import GoalGenerator, GoalOutcomes
from goalgan_core.goals.replay import GoalReplay
from goalgan_core.exact import RMSprop


def discriminator_loss(d_real: torch.Tensor, labels: torch.Tensor, d_fake: torch.Tensor,
                       a: float, b: float) -> torch.Tensor:
    """LSGAN discriminator loss with goal labels, one mean over the mixed batch."""
    real_terms = labels * (d_real - b) ** 2 + (1 - labels) * (d_real - a) ** 2
    fake_terms = (d_fake - a) ** 2
    return torch.cat([real_terms, fake_terms]).mean()


def generator_loss(d_fake: torch.Tensor, c: float) -> torch.Tensor:
    return ((d_fake - c) ** 2).mean()


def _mlp(sizes: list[int], activation: nn.Module, out_activation: nn.Module | None) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        linear = nn.Linear(sizes[i], sizes[i + 1])
        nn.init.xavier_uniform_(linear.weight)
        nn.init.zeros_(linear.bias)
        layers.append(linear)
        if i < len(sizes) - 2:
            layers.append(activation)
    if out_activation is not None:
        layers.append(out_activation)
    return nn.Sequential(*layers)


class GoalGAN:
    """Generator, discriminator and their optimisers, over a goal box (centre, half-width r)."""

    def __init__(self, goal_dim: int, centre: np.ndarray, half_width: np.ndarray, cfg: GoalsConfig) -> None:
        self.cfg = cfg
        self.centre = torch.as_tensor(centre, dtype=torch.float32)
        factor = 2.0 if cfg.gan_scale == "2r" else 1.0
        self.scale = torch.as_tensor(factor * np.asarray(half_width), dtype=torch.float32)
        d_act = nn.LeakyReLU(cfg.discriminator_leaky_slope) if cfg.discriminator_leaky_slope > 0 else nn.ReLU()
        self.generator = _mlp([cfg.noise_dim, *cfg.generator_hidden, goal_dim], nn.ReLU(), nn.Tanh())
        self.discriminator = _mlp([goal_dim, *cfg.discriminator_hidden, 1], d_act, None)
        # TF1 RMSProp defaults of the authors' code: decay 0.9, tiny epsilon
        # (torch's RMSprop with a square root whose bits do not depend on the CPU: goalgan_core.exact)
        self.g_opt = RMSprop(self.generator.parameters(), lr=cfg.lr, alpha=0.9, eps=1e-10)
        self.d_opt = RMSprop(self.discriminator.parameters(), lr=cfg.lr, alpha=0.9, eps=1e-10)
        if cfg.rmsprop_init:
            for opt in (self.g_opt, self.d_opt):
                _start_accumulators(opt, cfg.rmsprop_init)

    def generate(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n goals G(z) mapped back to goal space (no noise, not clipped)."""
        z = torch.as_tensor(rng.standard_normal((n, self.cfg.noise_dim)), dtype=torch.float32)
        with torch.no_grad():
            x = self.generator(z)
        return (self.centre + self.scale * x).double().numpy()

    def discriminate(self, goals: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.discriminator(self._normalise(goals)).squeeze(-1).double().numpy()

    def _normalise(self, goals: np.ndarray) -> torch.Tensor:
        return (torch.as_tensor(goals, dtype=torch.float32) - self.centre) / self.scale

    def train(self, goals: np.ndarray, labels: np.ndarray, iterations: int,
              rng: np.random.Generator) -> tuple[float, float]:
        """Run ``iterations`` GAN iterations; labelled goals are fed in order, 64 at a time,
        wrapping around (authors' ``batch_feed_array``). Returns the last (D, G) losses."""
        cfg = self.cfg
        x_all = self._normalise(goals)
        y_all = torch.as_tensor(np.asarray(labels, dtype=np.float32))
        n, bs = len(x_all), cfg.gan_batch_size
        d_val = g_val = float("nan")
        for it in range(iterations):
            idx = torch.arange(it * bs, (it + 1) * bs) % n
            x, y = x_all[idx], y_all[idx]
            z = torch.as_tensor(rng.standard_normal((bs, cfg.noise_dim)), dtype=torch.float32)
            fake = self.generator(z)
            d_loss = discriminator_loss(self.discriminator(x).squeeze(-1), y,
                                        self.discriminator(fake.detach()).squeeze(-1), cfg.lsgan_a, cfg.lsgan_b)
            self.d_opt.zero_grad()
            d_loss.backward()
            self.d_opt.step()
            g_loss = generator_loss(self.discriminator(self.generator(z)).squeeze(-1), cfg.lsgan_c)
            self.g_opt.zero_grad()
            g_loss.backward()
            self.g_opt.step()
            d_val, g_val = float(d_loss.detach()), float(g_loss.detach())
        return d_val, g_val

    def state_dict(self) -> dict:
        return {"generator": self.generator.state_dict(), "discriminator": self.discriminator.state_dict(),
                "g_opt": self.g_opt.state_dict(), "d_opt": self.d_opt.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.generator.load_state_dict(state["generator"])
        self.discriminator.load_state_dict(state["discriminator"])
        self.g_opt.load_state_dict(state["g_opt"])
        self.d_opt.load_state_dict(state["d_opt"])


def _start_accumulators(opt: RMSprop, value: float) -> None:
    """Start RMSProp's squared-gradient averages at ``value`` (TF1 starts them at 1, torch at 0);
    torch keeps a parameter's state if it exists before the first step."""
    for group in opt.param_groups:
        for p in group["params"]:
            opt.state[p] = {"step": torch.tensor(0.0), "square_avg": torch.full_like(p, value)}


def _goid_labels(generator: "GoalGANGenerator", outcomes: GoalOutcomes, rng: np.random.Generator):
    """Goal GAN: the labelled goals, y_g = GOID from the loop's labels."""
    lab = outcomes.labelled
    return outcomes.goals[lab], outcomes.goid[lab].astype(np.float64)


def _all_labels(generator: "GoalGANGenerator", outcomes: GoalOutcomes, rng: np.random.Generator):
    """GAN fit all: every attempted goal, labelled 1."""
    tried = outcomes.attempts > 0
    return outcomes.goals[tried], np.ones(int(tried.sum()))


def _progress_labels(generator: "GoalGANGenerator", outcomes: GoalOutcomes, rng: np.random.Generator):
    """Goal GAN progress: y_g = 1 where the success estimate moved by the threshold over the update."""
    cfg = generator.cfg
    after = generator.context.success_rates(outcomes.goals, cfg.progress_rollouts, rng)
    y = progress_labels(generator._before, after, cfg.progress_threshold)
    generator._snapshot = {"success_before": generator._before, "success_after": after, "label": y}
    return outcomes.goals, y.astype(np.float64)


LABEL_RULES = {"goid": _goid_labels, "all": _all_labels, "progress": _progress_labels}
"""``label_rule`` -> (goals the GAN trains on, their labels y_g), from an iteration's outcomes."""


def _visited_set(generator: "GoalGANGenerator", outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator):
    n = min(len(outcomes.goals), len(visited))
    return visited[np.sort(rng.choice(len(visited), size=n, replace=False))], np.ones(n)


def _labelled_set(generator: "GoalGANGenerator", outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator):
    return generator.labels(outcomes, rng)


TRAINING_SETS = {"attempted": _labelled_set, "attempted-goid-replay": _labelled_set, "visited": _visited_set}
"""GAN fit all's ``goals.fit_all_rule`` -> what the GAN fits: the attempted goals, or states the
policy visited (every other label rule: the labelled goals)."""

REPLAY_GOALS = {
    "attempted": lambda outcomes, goals, y: goals[y > 0],
    "attempted-goid-replay": lambda outcomes, goals, y: outcomes.goals[outcomes.goid],  # goid is False where unlabelled
    "visited": lambda outcomes, goals, y: goals[y > 0],
}
"""``goals.fit_all_rule`` -> the goals that enter the replay (every other label rule: those with
y_g = 1, as ``attempted``)."""


class GoalGANGenerator(GoalGenerator):
    """Goal GAN curriculum: 2/3 goals from the GAN (plus noise, clipped to the box) and 1/3 from
    the replay buffer; the GAN is retrained each iteration on the goals' labels.

    ``label_rule`` selects the variant (docs/methods.md):

    * ``goid`` (Goal GAN): y_g = GOID from the loop's labels; GOID goals enter the replay.
    * ``all`` (GAN fit all): no GOID selection; what the GAN fits, every point labelled 1, is
      ``goals.fit_all_rule``: the attempted goals (all into the replay, so only the noise widens
      the set), the same with only GOID goals into the replay, or states the policy visited.
    * ``progress`` (Goal GAN progress, supplement C): the success probability of each goal is
      estimated from ``progress_rollouts`` new rollouts before and after the policy update;
      y_g = 1 when it changed by at least ``progress_threshold``. Those rollouts are teacher steps.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, cfg: GoalsConfig, replay_radius: float,
                 label_rule: str = "goid") -> None:
        if label_rule not in LABEL_RULES:
            raise ValueError(f"label_rule {label_rule!r} is unknown; choose one of {', '.join(LABEL_RULES)}")
        self.low, self.high, self.cfg, self.label_rule = np.asarray(low), np.asarray(high), cfg, label_rule
        centre, half = (self.low + self.high) / 2, (self.high - self.low) / 2
        self.gan = GoalGAN(len(self.low), centre, half, cfg)
        self.replay = GoalReplay(len(self.low), replay_radius)
        self._before: np.ndarray | None = None
        self._snapshot: dict[str, np.ndarray] = {}

    def initialize(self, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        """Fit the GAN to the states the initial policy visits, all labelled 1 (supplement A.2)."""
        d, g = self.gan.train(visited, np.ones(len(visited)), self.cfg.pretrain_iterations, rng)
        return {"goals/pretrain_d_loss": d, "goals/pretrain_g_loss": g}

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        new = self.gan.generate(self.cfg.n_new_goals, rng)
        new = np.clip(new + self.cfg.goal_noise * rng.standard_normal(new.shape), self.low, self.high)
        old = self.replay.sample(self.cfg.n_old_goals, rng)
        goals = np.concatenate([new, old])
        if self.label_rule == "progress":
            self._before = self.context.success_rates(goals, self.cfg.progress_rollouts, rng)
        return goals

    def labels(self, outcomes: GoalOutcomes, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """(goals the GAN trains on, their labels y_g) under this generator's label rule."""
        return LABEL_RULES[self.label_rule](self, outcomes, rng)

    def update(self, outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        logs: dict[str, float] = {}
        rule = self.cfg.fit_all_rule if self.label_rule == "all" else "attempted"
        goals, y = TRAINING_SETS[rule](self, outcomes, visited, rng)
        if len(goals):
            d, g = self.gan.train(goals, y, self.cfg.gan_iterations, rng)
            logs.update({"goals/d_loss": d, "goals/g_loss": g})
        logs["goals/frac_positive"] = float(y.mean()) if len(y) else float("nan")
        logs["goals/replay_added"] = self.replay.add(REPLAY_GOALS[rule](outcomes, goals, y))
        if self.cfg.replay_on_policy and len(visited):
            pick = rng.choice(len(visited), size=min(self.cfg.replay_on_policy, len(visited)), replace=False)
            logs["goals/replay_added"] += self.replay.add(visited[np.sort(pick)])
        return logs

    def snapshot(self) -> dict[str, np.ndarray]:
        return self._snapshot

    @property
    def replay_size(self) -> int:
        return len(self.replay)

    def state_dict(self) -> dict:
        return {"gan": self.gan.state_dict(), "replay": self.replay.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.gan.load_state_dict(state["gan"])
        self.replay.load_state_dict(state["replay"])


def progress_labels(before: np.ndarray, after: np.ndarray, threshold: float) -> np.ndarray:
    """Learning-progress labels: 1 where |R̄_after - R̄_before| >= threshold."""
    return np.abs(np.asarray(after) - np.asarray(before)) >= threshold - 1e-12
