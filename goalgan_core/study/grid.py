"""The grid of a study: one ``RunSpec`` per (task, method, seed) and the config each gets.

A spec's directory is ``results_tree.run_path(results, scale, profile, spec)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

from goalgan_core.errors import ConfigError


@dataclass(frozen=True)
class RunSpec:
    """One run of a grid; its directory is ``results_tree.run_path(results, scale, profile, spec)``."""

    env: str
    method: str
    seed: int
    dim: Optional[int] = None

    @property
    def task(self) -> str:
        return f"{self.env}-{self.dim}" if self.dim is not None else self.env


@dataclass(frozen=True)
class Step:
    """Runs of a fixed list (a queue or a grid, ``sweep.advance``) that share their overrides, run
    in order; ``name`` is logged when the step starts (empty: nothing is)."""

    name: str
    specs: tuple[RunSpec, ...]
    overrides: dict[str, str] = field(default_factory=dict)


def run_name(spec: RunSpec) -> str:
    """'task/method/seed_s': a run as the status lines and tables name it."""
    return f"{spec.task}/{spec.method}/seed_{spec.seed}"


def parse_seeds(text: str) -> list[int]:
    """'0-9', '0,3,7', '4' or a mix ('0-2,5') -> sorted unique seeds."""
    seeds: set[int] = set()
    for part in str(text).replace(" ", "").split(","):
        if not part:
            continue
        try:
            if "-" in part:
                lo, hi = part.split("-", 1)
                if int(hi) < int(lo):
                    raise ValueError
                seeds.update(range(int(lo), int(hi) + 1))
            else:
                seeds.add(int(part))
        except ValueError:
            raise ConfigError(f"--seeds {text!r}: use a range like 0-9 or a list like 0,3,7") from None
    if not seeds or min(seeds) < 0:
        raise ConfigError(f"--seeds {text!r}: give at least one non-negative seed")
    return sorted(seeds)


def expand_grid(envs: Sequence[str], methods: Sequence[str], seeds: Sequence[int],
                dims: Sequence[int] = (2, 3, 4, 5, 6)) -> list[RunSpec]:
    """One RunSpec per (env, [dim,] method, seed); point-nd expands over ``dims``."""
    from goalgan_core.methods import UNKNOWN, is_method
    from goalgan_core.tasks import task_spec

    for env in envs:
        if not task_spec(env).in_sweeps:
            raise ConfigError(f"env {env!r} needs a maze file per run; sweeps take the built-in mazes and point-nd")
    for method in methods:
        if not is_method(method):
            raise ConfigError(f"method {method!r} {UNKNOWN}")
    specs = []
    for env in envs:
        for dim in (dims if task_spec(env).takes_dim else [None]):
            specs += [RunSpec(env, m, s, dim) for m in methods for s in seeds]
    return specs


def config_of(spec: RunSpec, scale: str, profile: str, overrides: Optional[dict[str, str]] = None):
    from goalgan_core.profiles import build_config

    return build_config(spec.env, spec.method, spec.seed, scale, profile, dim=spec.dim, overrides=overrides)


def standing(results, spec: RunSpec, scale: str, profile: str, overrides: Optional[dict[str, str]] = None) -> dict:
    """Where one run of a grid stands: ``done``, its last stored outer iteration (0 before any),
    and ``total``, the outer iterations its config runs to."""
    from goalgan_core.study.results_tree import run_path, stored_iterations

    return {"done": max(0, stored_iterations(run_path(results, scale, profile, spec))),
            "total": config_of(spec, scale, profile, overrides).run.outer_iterations}
