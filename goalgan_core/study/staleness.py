"""Whether a stored run is today's computation: the rule the canonical recompute (``canonical``),
the grids' cost projection (``budget``) and the reports' ``config`` column (``reports``) share.

A stored run is *stale* (``stale``) where its config.json records other numerics than the pin of
today (``numerics.PIN``, pinned mode) or a config other than the one ``goalgan run`` builds for
its (task, method, seed) today where its method reads it (``config_drift``: route keys included,
``config.ROUTE_KEYS``; its length aside, ``overrides``; the keys its method never reads aside,
``methods.reads``).
"""

from __future__ import annotations

from pathlib import Path

from goalgan_core import numerics
from goalgan_core.errors import GoalGANError
from goalgan_core.methods import reads
from goalgan_core.results import RunStore
from goalgan_core.study.grid import RunSpec, config_of
from goalgan_core.study.results_tree import numerics_of, task_env_dim

SCALE, PROFILE = "quick", "code"


def overrides(run_dir: str | Path, spec: RunSpec, scale: str = SCALE, profile: str = PROFILE) -> dict[str, str]:
    """What a stored run's recompute sets beside its spec's config: its length, where the run was
    made to stop elsewhere (the paper-budget oracle at the end of the paper's curve). How long a
    run goes is its stop rule, not how it computes, so it is kept, not judged."""
    stored = int(RunStore(run_dir).read_manifest()["config"]["run"]["outer_iterations"])
    default = config_of(spec, scale, profile).run.outer_iterations
    return {} if stored == default else {"run.outer_iterations": str(stored)}


def stale(run_dir: str | Path, spec: RunSpec, scale: str = SCALE, profile: str = PROFILE) -> bool:
    """Whether a stored run was computed otherwise than today's code computes its spec: other
    numerics than the pin of today, or another config where its method reads it (``config_drift``)."""
    recorded = RunStore(run_dir).read_manifest().get("numerics") or {}
    if recorded.get("mode") != "pinned" or recorded.get("pin") != numerics.PIN:
        return True
    return bool(config_drift(run_dir, spec, scale, profile))


def config_drift(run_dir: str | Path, spec: RunSpec, scale: str = SCALE, profile: str = PROFILE) -> list[str]:
    """The dotted config keys a stored run records otherwise than the config today's code builds
    for its spec (route keys included; its length aside, ``overrides``; the keys its method never
    reads aside, ``methods.reads``: a teacher default changes no Goal GAN run, Covar-GMM's no
    ALP-GMM run)."""
    store = RunStore(run_dir)
    today = _flat(config_of(spec, scale, profile, overrides(run_dir, spec, scale, profile)).to_dict())
    stored = _flat(store.read_config().to_dict())
    return sorted(key for key in set(today) | set(stored)
                  if reads(spec.method, key) and today.get(key, _MISSING) != stored.get(key, _MISSING))


_MISSING = object()


def _flat(config: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in config.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def defaults_drift(run_dir: str | Path, spec: RunSpec, scale: str = SCALE, profile: str = PROFILE) -> list[str]:
    """``config_drift`` without the route keys: the defaults a stored run was computed with that
    today's code has changed."""
    from goalgan_core.config import ROUTE_KEYS

    return [key for key in config_drift(run_dir, spec, scale, profile) if key not in ROUTE_KEYS]


def config_label(run_dir: str | Path) -> str:
    """How a stored run's config stands against today's code, for the reports: "today's", or
    "older" with the keys that differ (``config_drift``; the TRPO route keys as "TRPO route"),
    e.g. "older (TRPO route, teacher.covar_components)"; "-" for a run of a method or task today's
    code does not know. The run's spec, scale and profile come from its place in the tree
    (``<scale>/<profile>/<task>/<method>/seed_N``)."""
    from goalgan_core.config import ROUTE_KEYS

    run = Path(run_dir)
    try:
        env, dim = task_env_dim(run.parent.parent.name)
        spec = RunSpec(env, run.parent.name, int(run.name.split("_", 1)[1]), dim if env == "point-nd" else None)
        drift = config_drift(run, spec, run.parents[3].name, run.parents[2].name)
    except (GoalGANError, KeyError, TypeError, ValueError, IndexError):
        return "-"
    if not drift:
        return "today's"
    keys = (["TRPO route"] if any(k in ROUTE_KEYS for k in drift) else []) + [k for k in drift if k not in ROUTE_KEYS]
    return f"older ({', '.join(keys)})"


def why(run_dir: str | Path) -> str:
    """Why a stored run is stale, in the reports' words: its numerics where they are not today's
    pin ("native", "pin 1"), its config where it is not today's ("older (TRPO route)")."""
    label = numerics_of(RunStore(run_dir).read_manifest())
    config = config_label(run_dir)
    parts = ([] if label == f"pin {numerics.PIN}" else [label]) + ([] if config == "today's" else [config])
    return "; ".join(parts) or "-"
