"""The method registry: one spec per goal generator (name, legend name, colour, group): the
paper's (group ``paper``), the curriculum teachers that came after it (group ``beyond``) and a
user's own (group ``user``: ``goalgan_core.register_method``, or ``--method module:factory``).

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
    beyond-the-paper comparison, docs/methods.md); 'user': a user's own."""
    variant_of: str | None = None
    """A variant of another method of its group (the informed teachers: a control, not a teacher
    of its own)."""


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
    MethodSpec("alp-gmm-informed", "ALP-GMM (random share achieved)", "sandybrown", "beyond", "alp-gmm"),
    MethodSpec("riac-informed", "RIAC (random share achieved)", "cornflowerblue", "beyond", "riac"),
    MethodSpec("oracle", "Rejection Sampling (oracle)", "tab:grey"),
    MethodSpec("oracle-feasible", "Oracle (uniform feasible)", "tab:grey"),
)
METHODS_BY_NAME = {spec.name: spec for spec in METHOD_SPECS}
BEYOND_METHODS = tuple(spec.name for spec in METHOD_SPECS if spec.group == "beyond" and spec.variant_of is None)
"""The teachers published after Goal GAN."""
BEYOND_VARIANTS = tuple(spec.name for spec in METHOD_SPECS if spec.group == "beyond" and spec.variant_of)
"""The informed variants of those teachers: their random share drawn from the achieved goals."""


SECTIONS_READ: dict[str, tuple[str, ...]] = {
    "teacher": BEYOND_METHODS + BEYOND_VARIANTS,
    "sagg": ("sagg-riac",),
    "selfplay": ("self-play",),
    "oracle": ("oracle",),
}
"""The config sections only some built-in methods read (their generators: ``goals.GENERATORS``);
every other section every run reads. A default changed in one of these changes no run of the
other methods, so neither a resume (``RunStore.create``) nor the canonical recompute holds it
against them; a user's method may read any section."""


def sections_unread(method: str) -> tuple[str, ...]:
    """The config sections a built-in method's run never reads (none for a user's method)."""
    if method not in METHODS_BY_NAME:
        return ()
    return tuple(section for section, readers in SECTIONS_READ.items() if method not in readers)


TEACHER_KEYS_READ: dict[str, tuple[str, ...]] = {
    "alp_": ("alp-gmm", "alp-gmm-informed"),
    "covar_": ("covar-gmm",),
    "riac_": ("riac", "riac-informed"),
    "mega_": ("mega", *BEYOND_VARIANTS),
}
"""The teacher section's keys by prefix, with the teachers that read them (the informed variants
draw their random share from MEGA's pool of achieved goals: ``mega_per_iteration``,
``mega_buffer``). Every other teacher key (``n_goals``, ``random_ratio``, ``random_source``)
counts as read by every teacher."""


def reads(method: str, key: str) -> bool:
    """Whether a built-in method's run reads the dotted config key (``sections_unread``, and within
    the teacher section ``TEACHER_KEYS_READ``); a user's method reads every key."""
    if method not in METHODS_BY_NAME:
        return True
    section, _, name = key.partition(".")
    if section in sections_unread(method):
        return False
    if section == "teacher":
        return next((method in readers for prefix, readers in TEACHER_KEYS_READ.items() if name.startswith(prefix)),
                    True)
    return True


USER_METHODS: dict[str, MethodSpec] = {}
"""Methods registered in this process (``goalgan_core.register_method``; group ``user``)."""

PLUGIN_COLOUR = "black"


def is_plugin(name: str) -> bool:
    """``module:factory``: a goal generator imported from a module in every process that builds it."""
    return isinstance(name, str) and ":" in name and all(name.partition(":")[::2])


def is_method(name: str) -> bool:
    """Whether ``run.method`` may name it: a built-in, a registered method or a ``module:factory``."""
    return name in METHODS_BY_NAME or name in USER_METHODS or is_plugin(name)


UNKNOWN = ("is unknown; choose one of " + ", ".join(METHODS_BY_NAME)
           + ", a method registered with goalgan_core.register_method in this process, or module:factory")


def add_method(spec: MethodSpec) -> None:
    """Add a user's method (``goals.register_method`` builds the spec and keeps the factory)."""
    if spec.name in METHODS_BY_NAME or ":" in spec.name or "/" in spec.name or not spec.name:
        raise ConfigError(f"method name {spec.name!r} is taken or not usable (':' and '/' are reserved); "
                          "choose another name of letters, digits and '-'")
    USER_METHODS[spec.name] = spec


def method_spec(name: str) -> MethodSpec:
    """A method's spec; a ``module:factory`` plugin's legend is its name."""
    if name in METHODS_BY_NAME:
        return METHODS_BY_NAME[name]
    if name in USER_METHODS:
        return USER_METHODS[name]
    if is_plugin(name):
        return MethodSpec(name, name, PLUGIN_COLOUR, "user")
    raise ConfigError(f"method {name!r} {UNKNOWN}")
