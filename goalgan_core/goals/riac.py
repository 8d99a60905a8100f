"""RIAC (Baranes & Oudeyer 2009, Robust Intelligent Adaptive Curiosity) as a goal generator, in the
form of teachDeepRL's ``riac.py`` (Portelas et al., CoRL 2019).

The goal box is split recursively. Every node of the tree (the root and its descendants, not only
the leaves) keeps its last ``riac_max_region + 1`` (goal, return) pairs, and its absolute learning
progress (ALP) is the difference between the mean returns of the older and the newer half of its
last ``riac_max_region`` pairs. A full leaf is split at the best of ``riac_split_attempts`` random
cuts, scored by the children's ALP difference; a cut is valid only if each child is at least
``riac_min_width`` of the box along every axis and holds at least a twentieth of the pairs. When
no cut is valid the leaf drops its oldest ``riac_discard`` share. Goals: 70% uniform in a node
drawn in proportion to its ALP, 20% uniform over the box, 10% the worst goal of a node drawn by ALP,
mutated (an empty node: a goal uniform in the node).

A node's ALP compares its older and newer pairs across outer iterations, never within one
(``region_alp_across_iterations``): when 200 or more pairs of one outer iteration arrive at once,
the reference's halves would both come from one policy. ``teacher.riac_progress = "pairs"`` and
``teacher.riac_empty_mutation = "box"`` give the reference's rules. The informed variant
(``riac-informed``, ``teacher.random_source = "achieved"``) draws its uniform mode from the goals
the policy achieved (the pool MEGA draws from) instead of the whole box.

What it shares with SAGG-RIAC (``sagg_riac``): the windowed competence progress (``interest``;
RIAC's ALP is twice its value, the same ranking) and the random cut candidates (``random_cuts``).
It differs from it in the node sampling, the bounded memory per node and the split rules.
"""

from __future__ import annotations

import numpy as np

from goalgan_core.config import TeacherConfig
from goalgan_core.goals.base import GoalGenerator, GoalOutcomes
from goalgan_core.goals.gmm_teachers import _known, proportional_choice
from goalgan_core.goals.mega import AchievedGoals
from goalgan_core.goals.sagg_riac import interest, random_cuts

CUT_TRIES = 100
"""Draws of one candidate cut until both children hold enough pairs (the reference loops without
a bound, which never ends when the pairs cannot be divided so)."""


def region_alp(returns: np.ndarray, window: int) -> float:
    """|mean(older half) - mean(newer half)| of the last ``window`` returns; 0 for 2 or fewer (the
    reference's ALP, ``teacher.riac_progress = "pairs"``)."""
    if len(returns) <= 2:
        return 0.0
    return 2.0 * interest(np.asarray(returns, dtype=np.float64), window, "window")


def region_alp_across_iterations(returns: np.ndarray, iterations: np.ndarray, window: int) -> float:
    """The ALP of the last ``window`` pairs with the older and the newer part cut at the boundary
    between two outer iterations nearest to the halves' (``teacher.riac_progress = "iterations"``):
    the pairs of one iteration were all trained with one policy, so a difference among them is
    noise, not progress. 0 while the window holds a single iteration."""
    returns, iterations = np.asarray(returns, dtype=np.float64), np.asarray(iterations)
    w = min(len(returns), window)
    r, t = returns[len(returns) - w:], iterations[len(iterations) - w:]
    boundaries = np.flatnonzero(t[1:] != t[:-1]) + 1
    if len(boundaries) == 0:
        return 0.0
    cut = int(boundaries[np.argmin(np.abs(boundaries - (w - w // 2)))])
    return float(abs(r[:cut].mean() - r[cut:].mean()))


class Node:
    """A box of the goal space, its parent's index, its last pairs (oldest first) with the outer
    iteration each came from, and its ALP."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, parent: int, goals: np.ndarray, returns: np.ndarray,
                 iterations: np.ndarray, cfg: TeacherConfig) -> None:
        self.lo, self.hi, self.parent = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64), parent
        self.goals, self.returns = np.asarray(goals, dtype=np.float64), np.asarray(returns, dtype=np.float64)
        self.iterations = np.asarray(iterations, dtype=np.int64)
        self.children: list[int] = []
        self.cfg = cfg
        self.refresh()

    def alp_of(self, rows: np.ndarray | slice = slice(None)) -> float:
        """The ALP of the node's pairs (of ``rows`` only: a candidate child's)."""
        if self.cfg.riac_progress == "pairs":
            return region_alp(self.returns[rows], self.cfg.riac_max_region)
        return region_alp_across_iterations(self.returns[rows], self.iterations[rows], self.cfg.riac_max_region)

    def refresh(self) -> None:
        self.alp = self.alp_of()

    def contains(self, goal: np.ndarray) -> bool:
        return bool(np.all((self.lo <= goal) & (goal <= self.hi)))


class RiacGoals(GoalGenerator):
    """RIAC: ``update`` adds each attempted goal's (goal, R̄^g) to every node that contains it and
    splits full leaves; ``sample`` draws the three modes."""

    def __init__(self, low: np.ndarray, high: np.ndarray, n_goals: int, cfg: TeacherConfig) -> None:
        self.low, self.high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        self.n_goals, self.cfg = n_goals, cfg
        d = len(self.low)
        self.nodes = [Node(self.low, self.high, -1, np.zeros((0, d)), np.zeros(0), np.zeros(0), cfg)]
        self.iteration = 0
        self.pool = AchievedGoals(cfg, d) if cfg.random_source == "achieved" else None

    def initialize(self, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        if self.pool is not None:
            self.pool.remember(visited, rng)
        return {}

    # ------------------------------------------------------------------ sampling
    def sample(self, rng: np.random.Generator) -> np.ndarray:
        cfg, d = self.cfg, len(self.low)
        modes = rng.choice(3, size=self.n_goals, p=np.asarray(cfg.riac_p_modes) / sum(cfg.riac_p_modes))
        goals = rng.uniform(self.low, self.high, size=(self.n_goals, d))  # mode 2, and the start of the others
        if self.pool is not None and len(self.pool):  # the informed variant's mode 2: achieved goals
            uniform = np.flatnonzero(modes == 1)
            goals[uniform] = self.pool.draw(len(uniform), rng)
        alps = np.array([n.alp for n in self.nodes])
        in_region = np.flatnonzero(modes == 0)
        for i, k in zip(in_region, proportional_choice(alps, len(in_region), rng)):
            goals[i] = rng.uniform(self.nodes[k].lo, self.nodes[k].hi)
        mutated = np.flatnonzero(modes == 2)
        for i, k in zip(mutated, proportional_choice(alps, len(mutated), rng)):
            node = self.nodes[k]
            if len(node.returns):
                worst = node.goals[int(np.argmin(node.returns))]
                goals[i] = np.clip(rng.normal(worst, cfg.riac_mutation), node.lo + 1e-5, node.hi - 1e-5)
            elif cfg.riac_empty_mutation == "region":  # an empty node: uniform in the node, not the box
                goals[i] = rng.uniform(node.lo, node.hi)
        return goals

    # ------------------------------------------------------------------ learning
    def update(self, outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        goals, returns = _known(outcomes)
        splits = 0
        for g, r in zip(np.clip(goals, self.low, self.high), returns):
            splits += self._add(g, float(r), rng)
        self.iteration += 1
        if self.pool is not None:
            self.pool.remember(visited, rng)
        return {"goals/n_regions": float(sum(not n.children for n in self.nodes)), "goals/splits": float(splits),
                "goals/max_alp": float(max(n.alp for n in self.nodes))}

    def _add(self, goal: np.ndarray, ret: float, rng: np.random.Generator) -> bool:
        """Append the pair to the root and down the path of nodes holding it; split the leaf it
        ends in when that is full. True if it split."""
        keep, window = self.cfg.riac_max_region + 1, self.cfg.riac_max_region
        k = 0
        while True:
            node = self.nodes[k]
            node.goals = np.concatenate([node.goals, goal[None]])[-keep:]
            node.returns = np.append(node.returns, ret)[-keep:]
            node.iterations = np.append(node.iterations, self.iteration)[-keep:]
            node.refresh()
            inside = [c for c in node.children if self.nodes[c].contains(goal)]
            if not inside:
                break
            k = inside[0]
        if node.children or len(node.returns) <= window:
            return False
        return self._split(k, rng)

    def _split(self, k: int, rng: np.random.Generator) -> bool:
        cfg, node = self.cfg, self.nodes[k]
        min_width = (self.high - self.low) * cfg.riac_min_width
        min_pairs = cfg.riac_max_region / 20
        best, best_score = None, -1.0
        for _ in range(cfg.riac_split_attempts):
            for _ in range(CUT_TRIES):
                dim, cut = random_cuts(node.lo, node.hi, node.goals, 1, rng)[0]
                low = node.goals[:, dim] <= cut
                if low.sum() >= min_pairs and (~low).sum() >= min_pairs:
                    break
            else:
                continue
            if cut - node.lo[dim] < min_width[dim] or node.hi[dim] - cut < min_width[dim]:
                continue
            score = low.sum() * (~low).sum() * abs(node.alp_of(low) - node.alp_of(~low))
            if score >= best_score:
                best, best_score = (dim, cut, low), score
        if best is None:
            drop = int(cfg.riac_max_region * cfg.riac_discard)
            node.goals, node.returns, node.iterations = node.goals[drop:], node.returns[drop:], node.iterations[drop:]
            node.refresh()
            return False
        dim, cut, low = best
        hi_low, lo_high = node.hi.copy(), node.lo.copy()
        hi_low[dim], lo_high[dim] = cut, cut
        for lo, hi, rows in ((node.lo, hi_low, low), (lo_high, node.hi, ~low)):
            node.children.append(len(self.nodes))
            self.nodes.append(Node(lo, hi, k, node.goals[rows], node.returns[rows], node.iterations[rows], cfg))
        return True

    # ------------------------------------------------------------------ state
    def snapshot(self) -> dict[str, np.ndarray]:
        """The leaves after this iteration's update and their ALP."""
        leaves = [n for n in self.nodes if not n.children]
        return {"region_lo": np.stack([n.lo for n in leaves]), "region_hi": np.stack([n.hi for n in leaves]),
                "region_interest": np.array([n.alp for n in leaves]),
                "region_count": np.array([len(n.returns) for n in leaves])}

    def state_dict(self) -> dict:
        return {"nodes": [(n.lo, n.hi, n.parent, n.goals, n.returns, list(n.children), n.iterations)
                          for n in self.nodes],
                "iteration": self.iteration, "pool": None if self.pool is None else self.pool.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        """A state stored before the pairs' iterations were kept loads with iteration 0 for all."""
        nodes = []
        for lo, hi, parent, goals, returns, children, *rest in state["nodes"]:
            iterations = rest[0] if rest else np.zeros(len(returns), dtype=np.int64)
            node = Node(lo, hi, int(parent), goals, returns, iterations, self.cfg)
            node.children = [int(c) for c in children]
            nodes.append(node)
        self.nodes = nodes
        self.iteration = int(state.get("iteration", 0))
        if self.pool is not None and state.get("pool") is not None:
            self.pool.load_state_dict(state["pool"])
