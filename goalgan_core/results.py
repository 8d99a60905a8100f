"""The results store: one directory per run, written atomically, resumable.

Layout of a run directory::

    config.json          fully resolved config + package versions + git revision + machine
    metrics.parquet      one row per outer iteration (0 = before training)
    timing.parquet       wall-clock columns of those rows (kept apart so that the same config and
                         seed give byte-identical results files on any executor, and on any
                         machine whose CPU selects the same numerical kernels: ``machine``)
    goals/iter_0001.npz  goals trained on at iteration i, attempts, R̄, labels
    coverage/iter_0000.npz  test goals and per-goal success (the coverage map)
    checkpoints/policy_iter_0010.pt  policy weights every run.checkpoint_every iterations
    policy.pt            the policy of the last stored iteration (small; kept where checkpoints are not)
    state.pt             everything needed to resume after the last finished iteration

Every file is written to a temporary name and renamed into place, so an interrupted run never
leaves a half-written file. ``state.pt`` is written after the metrics row of its iteration; on
resume, metrics rows beyond the state's iteration (a crash between the two) are dropped and
recomputed. Array files are
zip archives with fixed member dates, so they too depend only on their contents. This module does
not need torch except to save and load checkpoints and to name torch's CPU kernels.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import zipfile
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from goalgan_core import numerics
from goalgan_core.config import ExperimentConfig, with_stored_route, without_route
from goalgan_core.errors import ConfigError, ResultsError
from goalgan_core.methods import sections_unread

BOOKKEEPING_FILES = ("run.log", "error.txt", "budget.json")
"""Files a sweep keeps in a run directory next to the results (the run's log, the traceback of a
failed attempt, CPU and wall time); they may exist before the run does."""

TIMING_COLUMNS = ("wall_time_s",)
"""Metrics columns that measure the machine, not the run: stored in timing.parquet."""

PACKAGES = ("goalgan", "numpy", "torch", "gymnasium", "mujoco", "pandas", "pyarrow", "matplotlib", "seaborn", "scikit-learn",
            "scipy")


def atomic_write_bytes(path: Path, data: bytes) -> None:
    def write(tmp: str) -> None:
        with open(tmp, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())

    _atomic_via_tmp(path, write)


def _atomic_via_tmp(path: Path, writer) -> None:
    """Let ``writer(tmp_path)`` write a file, then rename it into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        writer(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def package_versions() -> dict[str, str]:
    versions = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def machine() -> dict[str, str]:
    """The CPU, its kind (``numerics.cpu_kind``: vendor, model name, family, model and vector width, as
    ``results/reference/held_on.json`` names the kinds the pin holds on) and the numerical kernels
    it selects: numpy's BLAS (OpenBLAS picks a kernel per CPU family) and torch's vectorised code.
    Natively, runs are bit-identical only where these match: the same config and seed on another
    CPU can differ from outer iteration 0 (docs/figures.md)."""
    import torch
    from threadpoolctl import threadpool_info

    cpu = numerics.cpuinfo().get("model name") or platform.processor() or platform.machine()
    blas = [f"{i.get('internal_api')} {i.get('architecture', '')}".strip() for i in threadpool_info()
            if i.get("user_api") == "blas"]
    return {"cpu": cpu, "cpu_kind": numerics.cpu_kind(), "blas": ", ".join(blas) or "unknown",
            "torch_cpu_capability": str(torch.backends.cpu.get_cpu_capability())}


def _check_numerics(run_dir: Path, stored: dict | None) -> None:
    """A run continues under the numerics it started with, so that it stays one computation (or
    under a later version of the same pin, ``numerics.upgrades``, which ``RunStore`` records)."""
    current = numerics.settings()
    if not numerics.same(stored, current) and not numerics.upgrades(stored, current):
        want = "pinned" if stored and stored.get("mode") == "pinned" else "native"
        raise ResultsError(f"{run_dir} was computed with {numerics.describe(stored)} numerics and this process has "
                           f"{numerics.describe(current)}; continue it with {numerics.MODE_VAR}={want} "
                           "(on a CPU that can run those kernels) or start a new --out")


def _latest(manifest: dict[str, Any]) -> dict[str, Any]:
    """The record a run's next iteration continues: its last ``resumed`` entry, else the manifest."""
    return (manifest.get("resumed") or [manifest])[-1]


def latest_numerics(manifest: dict[str, Any]) -> dict | None:
    """The numerics a run computes its next iteration under: its last ``resumed`` record's, else
    the ones it started with."""
    return _latest(manifest).get("numerics")


NOT_CODE = ("paper_figures", "results", "docs", "*.md", ".gitignore")
"""Paths (git pathspecs) whose uncommitted changes leave a checkout's code clean."""


def git_revision(root: str | Path | None = None) -> str:
    """The git revision of the goalgan checkout (``root``: another checkout), '-dirty' if its code
    has uncommitted changes. The study's outputs (the shipped runs in results/, paper_figures/)
    and its prose (docs/, *.md, .gitignore) do not count: neither changes what a run computes."""
    root = Path(__file__).resolve().parent.parent if root is None else Path(root)
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        if rev.returncode != 0:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                *(f":(exclude){path}" for path in NOT_CODE)], cwd=root, capture_output=True,
                               text=True, timeout=10)
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def write_npz(path: str | Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez_compressed`` with fixed member dates: the bytes depend only on the arrays."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            with archive.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def _comparable(config: dict) -> dict:
    """A config as a resume compares it: without the route keys and the sections its method never reads."""
    out = without_route(config)
    for section in sections_unread(str(config.get("run", {}).get("method", ""))):
        out.pop(section, None)
    return out


class RunStore:
    """Reads and writes one run directory."""

    def __init__(self, run_dir: str | Path) -> None:
        self.dir = Path(run_dir)

    # ----------------------------------------------------------------- creation / resume
    def create(self, cfg: ExperimentConfig, resume: bool,
               task_object: dict[str, str] | None = None) -> tuple[ExperimentConfig, bool]:
        """Prepare the directory. Returns (config to use, resuming?).

        A new run needs an empty or absent directory; ``resume`` needs a run of the same config
        but for the route keys (``config.ROUTE_KEYS``) and the sections its method never reads
        (``methods.sections_unread``: a teacher default changed since does not stop a Goal GAN
        run), and the stored one is used, so that nothing can drift and a run keeps the route it
        started with. ``task_object`` names a task passed
        to ``run_experiment`` as an object (its name and class), stored and checked likewise.
        """
        config_path = self.dir / "config.json"
        if self.dir.exists() and not self.dir.is_dir():
            raise ResultsError(f"{self.dir} is a file, not a directory; choose another --out")
        if config_path.exists():
            if not resume:
                raise ResultsError(f"{self.dir} already holds a run; pass --resume to continue it, "
                                   "or choose another --out directory")
            manifest = self.read_manifest()
            stored = self.read_config(manifest)
            if stored.env.name != cfg.env.name:
                raise ResultsError(f"{self.dir} holds a run of env {stored.env.name!r}, not {cfg.env.name!r}; "
                                   "resume with the same task or use another --out")
            kept, given = stored.to_dict(), cfg.to_dict()
            if _comparable(kept) != _comparable(given):
                diff = _first_difference(_comparable(kept), _comparable(given))
                raise ResultsError(f"{self.dir} holds a run with a different config ({diff}); "
                                   "resume with the same arguments or use another --out")
            if kept != given:  # a route key: the run goes on as it started
                print(f"goalgan: {self.dir} resumes with its own route ({'; '.join(_differences(kept, given))})",
                      file=sys.stderr)
            _check_numerics(self.dir, latest_numerics(manifest))
            stored_object = manifest.get("task_object")
            if stored_object != task_object:
                raise ResultsError(f"{self.dir} holds a run of the task {stored_object or cfg.env.name!r}, "
                                   f"not {task_object or cfg.env.name!r}; resume with the same task= or use another --out")
            return stored, self.state_path.exists()
        if self.dir.exists() and any(p for p in self.dir.iterdir()
                                     if not p.name.startswith(".") and p.name not in BOOKKEEPING_FILES):
            raise ResultsError(f"{self.dir} exists and is not a goalgan run directory; choose an empty or new --out")
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
            probe = self.dir / ".write_test"
            probe.write_text("ok")
            probe.unlink()
        except OSError as err:
            raise ResultsError(f"cannot write to {self.dir} ({err.strerror or err}); choose a writable --out") from None
        manifest = {"config": cfg.to_dict(), "versions": package_versions(), "git_revision": git_revision(),
                    "machine": machine(), "numerics": numerics.settings()}
        if task_object is not None:
            manifest["task_object"] = task_object
        atomic_write_bytes(config_path, json.dumps(manifest, indent=2, sort_keys=True).encode())
        return cfg, False

    def record_resume(self, from_iteration: int) -> None:
        """Where a run goes on on another machine or under a later pin (from outer iteration
        ``from_iteration``), append that to config.json's ``resumed`` list, with the machine,
        numerics and git revision (the run's own record stays as it started). Its stored metrics
        then span both, so it recomputes bit for bit only up to there; ``goalgan reproduce`` says so.
        A record that cannot tell counts as another machine: one made before ``machine()`` had
        ``cpu_kind`` gets the entry, since two CPUs of one model name, under the pin's kernel
        names, differ only there (an AVX2 and an AVX-512 AMD EPYC read the same otherwise)."""
        manifest = self.read_manifest()
        last = _latest(manifest)
        now = {"machine": machine(), "numerics": numerics.settings(), "git_revision": git_revision()}
        if last.get("machine") == now["machine"] and numerics.same(last.get("numerics"), now["numerics"]):
            return
        now["from_outer_iteration"] = from_iteration
        manifest["resumed"] = [*manifest.get("resumed", []), now]
        atomic_write_bytes(self.dir / "config.json", json.dumps(manifest, indent=2, sort_keys=True).encode())

    def read_manifest(self) -> dict[str, Any]:
        path = self.dir / "config.json"
        try:
            manifest = json.loads(path.read_text())
        except FileNotFoundError:
            raise ResultsError(f"{self.dir} is not a run directory (no config.json)") from None
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise ResultsError(f"{path} is corrupt (not valid JSON); restore it or start a new run") from None
        if not isinstance(manifest, dict) or "config" not in manifest:
            raise ResultsError(f"{path} has no 'config' entry; it was not written by goalgan")
        return manifest

    def read_config(self, manifest: dict[str, Any] | None = None) -> ExperimentConfig:
        """The stored config (from ``manifest`` when the caller has read it already)."""
        try:
            return ExperimentConfig.from_dict(with_stored_route((manifest or self.read_manifest())["config"]))
        except ConfigError as err:
            raise ResultsError(f"{self.dir / 'config.json'} holds an invalid config: {err}") from None

    # ----------------------------------------------------------------- metrics
    @property
    def metrics_path(self) -> Path:
        return self.dir / "metrics.parquet"

    @property
    def timing_path(self) -> Path:
        return self.dir / "timing.parquet"

    def read_metrics(self) -> pd.DataFrame:
        """The metrics table with its timing columns joined back in."""
        if not self.metrics_path.exists():
            return pd.DataFrame()
        frame = self._read_parquet(self.metrics_path)
        if self.timing_path.exists():
            timing = self._read_parquet(self.timing_path)
            frame = frame.drop(columns=[c for c in TIMING_COLUMNS if c in frame and c in timing])
            frame = frame.merge(timing, on="outer_iteration", how="left")
        return frame

    def _read_parquet(self, path: Path) -> pd.DataFrame:
        try:
            return pd.read_parquet(path)
        except Exception as err:  # pyarrow raises several types for damaged files
            raise ResultsError(f"{path} is corrupt ({err.__class__.__name__}); "
                               "delete it and rerun with --resume to recompute from the state") from None

    def write_metrics(self, rows: list[dict[str, Any]]) -> None:
        frame = pd.DataFrame(rows)
        timing = [c for c in TIMING_COLUMNS if c in frame]
        times = frame[["outer_iteration", *timing]]
        _atomic_via_tmp(self.timing_path, lambda tmp: times.to_parquet(tmp, index=False))
        results = frame.drop(columns=timing)
        _atomic_via_tmp(self.metrics_path, lambda tmp: results.to_parquet(tmp, index=False))

    # ----------------------------------------------------------------- arrays
    def write_arrays(self, kind: str, iteration: int, **arrays: np.ndarray) -> None:
        path = self.dir / kind / f"iter_{iteration:04d}.npz"

        _atomic_via_tmp(path, lambda tmp: write_npz(tmp, arrays))

    def read_arrays(self, kind: str, iteration: int) -> dict[str, np.ndarray]:
        path = self.dir / kind / f"iter_{iteration:04d}.npz"
        try:
            with np.load(path) as data:
                return {k: data[k] for k in data.files}
        except FileNotFoundError:
            raise ResultsError(f"{path} not found; this iteration was not recorded") from None
        except Exception as err:
            raise ResultsError(f"{path} is corrupt ({err.__class__.__name__})") from None

    # ----------------------------------------------------------------- torch state
    @property
    def state_path(self) -> Path:
        return self.dir / "state.pt"

    @property
    def policy_path(self) -> Path:
        return self.dir / "policy.pt"

    def save_torch(self, path: Path, obj: Any) -> None:
        import io

        import torch

        buffer = io.BytesIO()  # torch names the archive after the file: save off-disk, then write
        torch.save(obj, buffer)
        atomic_write_bytes(path, buffer.getvalue())

    def load_state(self) -> dict[str, Any]:
        import torch

        try:
            return torch.load(self.state_path, weights_only=False)
        except FileNotFoundError:
            raise ResultsError(f"{self.state_path} not found; nothing to resume") from None
        except Exception as err:
            raise ResultsError(f"{self.state_path} is corrupt ({err.__class__.__name__}); "
                               "the run cannot be resumed, start it again in a new --out") from None

    def policy_checkpoints(self) -> list[Path]:
        return sorted((self.dir / "checkpoints").glob("policy_iter_*.pt"))


def _first_difference(a: dict, b: dict) -> str:
    return next(iter(_differences(a, b)), "")


def _differences(a: dict, b: dict, prefix: str = "") -> list[str]:
    """Every key where two nested config dicts differ, in key order, as 'key: stored .., given ..'."""
    found = []
    for key in sorted(set(a) | set(b)):
        va, vb = a.get(key), b.get(key)
        if isinstance(va, dict) and isinstance(vb, dict):
            found += _differences(va, vb, f"{prefix}{key}.")
        elif va != vb:
            found.append(f"{prefix}{key}: stored {va!r}, given {vb!r}")
    return found
