"""The method registry: one spec per goal generator (name, legend name, colour, group): the
paper's (group ``paper``) and the curriculum teachers that came after it (group ``beyond``).

``config.METHODS`` (what ``--method`` accepts) and the figures' legend names, colours and order
derive from ``METHOD_SPECS``, whose order is the legends' (Goal GAN first, then its variants,
the baselines, the later teachers, the oracles last, as the paper's). A leaf like ``config``: the generator each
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
    group: str = "paper"
    """'paper': a method of the paper's figures; 'beyond': a teacher published after it (the
    beyond-the-paper comparison, docs/methods.md)."""


METHOD_SPECS = (
    MethodSpec("goal-gan", "Goal GAN (ours)", "tab:red"),
    MethodSpec("goal-gan-true-label", "Goal GAN true label", "tab:cyan"),
    MethodSpec("goal-gan-progress", "Goal GAN progress", "tab:olive"),
    MethodSpec("gan-fit-all", "GAN fit all", "tab:purple"),
    MethodSpec("uniform", "Uniform Sampling", "tab:green"),
    MethodSpec("uniform-l2", "Uniform Sampling with L2 loss", "tab:pink"),
    MethodSpec("sagg-riac", "SAGG-RIAC", "tab:orange"),
    MethodSpec("self-play", "Asymmetric Self-play", "tab:blue"),
    MethodSpec("alp-gmm", "ALP-GMM", "tab:brown", "beyond"),
    MethodSpec("covar-gmm", "Covar-GMM", "goldenrod", "beyond"),
    MethodSpec("riac", "RIAC", "navy", "beyond"),
    MethodSpec("mega", "MEGA (density)", "teal", "beyond"),
    MethodSpec("oracle", "Rejection Sampling (oracle)", "tab:grey"),
    MethodSpec("oracle-feasible", "Oracle (uniform feasible)", "tab:grey"),
)
METHODS_BY_NAME = {spec.name: spec for spec in METHOD_SPECS}
BEYOND_METHODS = tuple(spec.name for spec in METHOD_SPECS if spec.group == "beyond")
"""The teachers published after Goal GAN."""


def method_spec(name: str) -> MethodSpec:
    if name not in METHODS_BY_NAME:
        raise ConfigError(f"method {name!r} is unknown; choose one of {', '.join(METHODS_BY_NAME)}")
    return METHODS_BY_NAME[name]
