"""The method registry: one spec per goal generator of the paper (name, legend name, colour).

``config.METHODS`` (what ``--method`` accepts) and the figures' legend names, colours and order
derive from ``METHOD_SPECS``, whose order is the legends' (Goal GAN first, then its variants,
the baselines, the oracles last, as the paper's). A leaf like ``config``: the generator each
name builds is in ``goals.GENERATORS`` (a test checks both name the same methods).
"""

from __future__ import annotations

from dataclasses import dataclass

from goalgan_core.errors import ConfigError


@dataclass(frozen=True)
class MethodSpec:
    name: str
    """``--method`` / ``run.method``."""
    legend: str
    """Its name in the paper's legends (the paper spells 'Asymetric')."""
    colour: str
    """Its colour in the figures: the paper's where it has one (matplotlib tab10)."""


METHOD_SPECS = (
    MethodSpec("goal-gan", "Goal GAN (ours)", "tab:red"),
    MethodSpec("goal-gan-true-label", "Goal GAN true label", "tab:cyan"),
    MethodSpec("goal-gan-progress", "Goal GAN progress", "tab:olive"),
    MethodSpec("gan-fit-all", "GAN fit all", "tab:purple"),
    MethodSpec("uniform", "Uniform Sampling", "tab:green"),
    MethodSpec("uniform-l2", "Uniform Sampling with L2 loss", "tab:pink"),
    MethodSpec("sagg-riac", "SAGG-RIAC", "tab:orange"),
    MethodSpec("self-play", "Asymmetric Self-play", "tab:blue"),
    MethodSpec("oracle", "Rejection Sampling (oracle)", "tab:grey"),
    MethodSpec("oracle-feasible", "Oracle (uniform feasible)", "tab:grey"),
)
METHODS_BY_NAME = {spec.name: spec for spec in METHOD_SPECS}


def method_spec(name: str) -> MethodSpec:
    if name not in METHODS_BY_NAME:
        raise ConfigError(f"method {name!r} is unknown; choose one of {', '.join(METHODS_BY_NAME)}")
    return METHODS_BY_NAME[name]
