"""SAGG-RIAC (Baranes & Oudeyer 2013) in the batch form of the Goal GAN supplement (F.2,
"Generative Goal with Sagg-RIAC"), specified in Baranes & Oudeyer 2013; docs/methods.md.

The goal box is split recursively into regions; each region keeps its (goal, competence) entries
in arrival order. A region's *interest* is the change of competence over its last ``zeta``
entries; goals are drawn mostly in interesting regions (mode 1), sometimes uniformly (mode 2),
sometimes near the worst goal of an interesting region (mode 3). A region with more than
``gmax`` entries is split at the candidate cut that maximises
``|R1| * |R2| * |interest(R1) - interest(R2)|``.
"""

from __future__ import annotations

from typing import Callable, Iterable

import numpy as np

from goalgan_core.config import SaggRiacConfig
from goalgan_core.goals.base import GoalGenerator, GoalOutcomes

Cut = tuple[int, float]


# ---------------------------------------------------------------------- pure pieces (tested by hand)
def interest(competences: np.ndarray, zeta: int, rule: str = "window") -> float:
    """Competence progress of one region's entries (oldest first), Baranes & Oudeyer 2013, competence progress."""
    gam = np.asarray(competences, dtype=np.float64)
    n = len(gam)
    if rule == "rllab_compat":  # the authors' slices with Python's negative-index semantics, / n
        if n == 0:
            return 0.0
        older = gam[n - zeta: n - zeta // 2]
        newer = gam[n - zeta // 2: n]
        return float(abs(older.sum() - newer.sum()) / n)
    if n < 2:
        return 0.0
    w = min(n, zeta)
    h = w // 2
    last = gam[n - w:]
    return float(0.5 * abs(last[: w - h].mean() - last[w - h:].mean()))


def competence(goal: np.ndarray, start: np.ndarray, final: np.ndarray, success: np.ndarray,
               rule: str = "distance_ratio") -> np.ndarray:
    """Competence of reaching attempts (vectorised): 'success' gives 0/1; 'distance_ratio' gives
    -||y_g - y_f|| / ||y_start - y_g|| clipped to [-1, 0], and 0 when the goal was reached
    (within the task's epsilon, the authors' reach test)."""
    if rule == "success":
        return np.asarray(success, dtype=np.float64)
    d_final = np.linalg.norm(np.asarray(goal) - np.asarray(final), axis=-1)
    d_start = np.linalg.norm(np.asarray(start) - np.asarray(goal), axis=-1)
    ratio = -d_final / np.maximum(d_start, 1e-12)
    return np.where(np.asarray(success), 0.0, np.clip(ratio, -1.0, 0.0))


def top_competence(rule: str) -> float:
    """Gamma_max: the competence given to a point that was actually reached."""
    return 1.0 if rule == "success" else 0.0


def random_cuts(lo: np.ndarray, hi: np.ndarray, points: np.ndarray, m: int,
                rng: np.random.Generator) -> list[Cut]:
    """The authors' candidates: m cuts, dimension uniform, value uniform in the region's extent."""
    dims = rng.integers(len(lo), size=m)
    return [(int(k), float(rng.uniform(lo[k], hi[k]))) for k in dims]


def midpoint_cuts(lo: np.ndarray, hi: np.ndarray, points: np.ndarray, m: int = 0,
                  rng: np.random.Generator | None = None) -> list[Cut]:
    """Deterministic candidates: midpoints between consecutive distinct coordinates, every axis."""
    cuts = []
    for k in range(points.shape[1]):
        xs = np.unique(points[:, k])
        cuts += [(k, float(v)) for v in (xs[:-1] + xs[1:]) / 2]
    return cuts


class Region:
    """A box [lo, hi] with its entries (goal, competence) in arrival order."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray) -> None:
        self.lo, self.hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        self.points: list[np.ndarray] = []
        self.competences: list[float] = []

    def __len__(self) -> int:
        return len(self.points)

    def add(self, point: np.ndarray, gamma: float) -> None:
        self.points.append(np.asarray(point, dtype=np.float64))
        self.competences.append(float(gamma))

    def interest(self, zeta: int, rule: str) -> float:
        return interest(np.asarray(self.competences), zeta, rule)

    def split(self, k: int, v: float) -> tuple["Region", "Region"]:
        """Children y_k <= v (ties go low) and y_k > v, entries kept in arrival order."""
        hi1, lo2 = self.hi.copy(), self.lo.copy()
        hi1[k], lo2[k] = v, v
        low, high = Region(self.lo, hi1), Region(lo2, self.hi)
        for p, g in zip(self.points, self.competences):
            (low if p[k] <= v else high).add(p, g)
        return low, high


class RegionTree:
    """The leaves of the split tree, a flat list as in the authors' code."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, zeta: int, gmax: int, interest_rule: str = "window",
                 n_candidates: int = 50, split_when_score_zero: bool = True,
                 candidates: Callable[..., list[Cut]] = random_cuts) -> None:
        self.lo, self.hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        self.zeta, self.gmax, self.interest_rule = zeta, gmax, interest_rule
        self.n_candidates, self.split_when_score_zero, self.candidates = n_candidates, split_when_score_zero, candidates
        self.leaves = [Region(self.lo, self.hi)]
        self._bounds()

    def _bounds(self) -> None:
        self._lo = np.stack([r.lo for r in self.leaves])
        self._hi = np.stack([r.hi for r in self.leaves])

    def find(self, point: np.ndarray) -> int:
        """Index of the first leaf whose closed box holds the point (clipped into the goal box)."""
        p = np.clip(point, self.lo, self.hi)
        inside = np.all((self._lo <= p) & (p <= self._hi), axis=1)
        return int(np.argmax(inside))

    def insert(self, point: np.ndarray, gamma: float, rng: np.random.Generator) -> bool:
        """Append an entry to its leaf and split the leaf if it is full; True if it split."""
        point = np.clip(np.asarray(point, dtype=np.float64), self.lo, self.hi)
        i = self.find(point)
        region = self.leaves[i]
        region.add(point, gamma)
        if len(region) <= self.gmax:
            return False
        best, best_score = None, -1.0
        pts, comps = np.stack(region.points), np.asarray(region.competences)
        for k, v in self.candidates(region.lo, region.hi, pts, self.n_candidates, rng):
            low = pts[:, k] <= v
            score = low.sum() * (~low).sum() * abs(interest(comps[low], self.zeta, self.interest_rule)
                                                   - interest(comps[~low], self.zeta, self.interest_rule))
            if score > best_score:
                best, best_score = (k, v), score
        if best is None or (best_score <= 0 and not self.split_when_score_zero):
            return False
        self.leaves[i:i + 1] = list(region.split(*best))
        self._bounds()
        return True

    def interests(self) -> np.ndarray:
        return np.array([r.interest(self.zeta, self.interest_rule) for r in self.leaves])

    def counts(self) -> np.ndarray:
        return np.array([len(r) for r in self.leaves])


def mode1_probabilities(interests: np.ndarray) -> np.ndarray | None:
    """P_n = (I_n - min I) / sum(I - min I); None when all interests are equal."""
    shifted = np.asarray(interests, dtype=np.float64) - np.min(interests)
    total = shifted.sum()
    return None if total <= 0 else shifted / total


def mode_counts(n: int, p: Iterable[float], rule: str, rng: np.random.Generator) -> np.ndarray:
    """Goals per mode: drawn per goal (paper) or floor(n p_i) (code; may total fewer than n)."""
    p = np.asarray(tuple(p), dtype=np.float64)
    if rule == "fixed_counts":
        return np.floor(n * p + 1e-9).astype(np.int64)
    return np.bincount(rng.choice(3, size=n, p=p / p.sum()), minlength=3)


# ---------------------------------------------------------------------- the generator
class SaggRiacGoals(GoalGenerator):
    """SAGG-RIAC as a goal generator: ``sample`` self-generates the batch of goals (three modes),
    ``update`` inserts every training episode's reached point (top competence) and attempted
    goal (its competence) in the order the episodes ended, splitting full regions."""

    def __init__(self, low: np.ndarray, high: np.ndarray, cfg: SaggRiacConfig,
                 candidates: Callable[..., list[Cut]] = random_cuts) -> None:
        self.low, self.high, self.cfg = np.asarray(low), np.asarray(high), cfg
        self.tree = RegionTree(self.low, self.high, cfg.zeta, cfg.gmax, cfg.interest, cfg.split_candidates,
                               cfg.split_when_score_zero, candidates)
        self.last_modes = np.zeros(0, dtype=np.int64)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        cfg, tree = self.cfg, self.tree
        n1, n2, n3 = mode_counts(cfg.n_goals, cfg.p_modes, cfg.mode_draw, rng)
        probs = mode1_probabilities(tree.interests())
        goals = []
        # mode 1: a region by interest (one multinomial for the batch), a goal uniform inside it
        if len(tree.leaves) == 1 or probs is None:
            lo, hi = (tree.leaves[0].lo, tree.leaves[0].hi) if len(tree.leaves) == 1 else (self.low, self.high)
            goals.append(rng.uniform(lo, hi, size=(n1, len(self.low))))
        else:
            idx = rng.choice(len(tree.leaves), size=n1, p=probs)
            goals.append(rng.uniform(tree._lo[idx], tree._hi[idx]))
        # mode 2: uniform over the goal box
        goals.append(rng.uniform(self.low, self.high, size=(n2, len(self.low))))
        # mode 3: the lowest-competence entry of a region chosen as in mode 1, plus Gaussian noise
        if probs is None:
            idx = rng.integers(len(tree.leaves), size=n3)
        else:
            idx = rng.choice(len(tree.leaves), size=n3, p=probs)
        base = np.empty((n3, len(self.low)))
        for j, i in enumerate(idx):
            region = tree.leaves[i]
            if len(region):
                base[j] = region.points[int(np.argmin(region.competences))]
            else:
                base[j] = rng.uniform(region.lo, region.hi)
        goals.append(np.clip(base + cfg.mode3_sigma * rng.standard_normal(base.shape), self.low, self.high))
        self.last_modes = np.repeat([1, 2, 3], [n1, n2, n3])
        return np.concatenate(goals)

    def update(self, outcomes: GoalOutcomes, visited: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
        eps, cfg = outcomes.episodes, self.cfg
        goals = outcomes.goals[eps.goal_index]
        gam = competence(goals, eps.start_achieved, eps.final_achieved, eps.success, cfg.competence)
        top = top_competence(cfg.competence)
        splits = 0
        for g, y_f, c in zip(goals, eps.final_achieved, gam):
            if cfg.insert_reached:
                splits += self.tree.insert(y_f, top, rng)
            splits += self.tree.insert(g, c, rng)
        return {"goals/n_regions": len(self.tree.leaves), "goals/splits": splits,
                "goals/mean_competence": float(gam.mean()) if len(gam) else float("nan")}

    def snapshot(self) -> dict[str, np.ndarray]:
        """The regions after this iteration's update (for supplement Fig. 14), and the mode of
        each goal of this iteration's list."""
        return {"region_lo": self.tree._lo.copy(), "region_hi": self.tree._hi.copy(),
                "region_interest": self.tree.interests(), "region_count": self.tree.counts(),
                "goal_mode": self.last_modes.copy()}

    def state_dict(self) -> dict:
        return {"leaves": [(r.lo, r.hi, np.asarray(r.points).reshape(-1, len(self.low)),
                            np.asarray(r.competences)) for r in self.tree.leaves],
                "last_modes": self.last_modes}

    def load_state_dict(self, state: dict) -> None:
        leaves = []
        for lo, hi, points, comps in state["leaves"]:
            region = Region(lo, hi)
            for p, g in zip(points, comps):
                region.add(p, g)
            leaves.append(region)
        self.tree.leaves = leaves
        self.tree._bounds()
        self.last_modes = np.asarray(state["last_modes"])
