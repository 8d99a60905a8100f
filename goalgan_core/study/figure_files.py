"""Writing a figure: the one saver of the study's figures (notebooks, ``goalgan study``).

Reproducible: the same runs redraw to the same bytes, so re-plotting leaves ``git status``
clean, and each figure's JSON sidecar says what it shows, from which runs, at which revision.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from goalgan_core.results import atomic_write_bytes, git_revision


def save(fig, name: str, figure_dir: str | Path, sidecar: dict) -> list[Path]:
    """Write ``name``.png, .pdf and .json (sidecar plus git revision) into ``figure_dir``.

    Reproducibly: no creation date in the PDF, and a file whose content is unchanged is not
    rewritten; when neither image changed, a sidecar that differs only in its git revision keeps
    the old one, unless that one names an uncommitted tree (``-dirty``). So re-plotting unchanged
    runs leaves ``git status`` clean, and a redrawn figure names the revision that drew it."""
    figure_dir = Path(figure_dir)
    figure_dir.mkdir(parents=True, exist_ok=True)
    paths, redrawn = [], False
    for ext in ("png", "pdf"):
        path = figure_dir / f"{name}.{ext}"
        tmp = path.with_name(f".{path.name}.tmp.{ext}")
        fig.savefig(tmp, dpi=130, bbox_inches="tight", metadata={"CreationDate": None} if ext == "pdf" else None)
        if path.exists() and path.read_bytes() == tmp.read_bytes():
            tmp.unlink()
        else:
            os.replace(tmp, path)
            redrawn = True
        paths.append(path)
    meta = {"figure": name, "git_revision": git_revision(), **sidecar}
    path = figure_dir / f"{name}.json"
    text = json.dumps(meta, indent=2, sort_keys=True, default=str)
    try:
        old = json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        old = None
    stale = old is None or str(old.get("git_revision", "")).endswith("-dirty")  # drawn from an uncommitted tree
    if redrawn or stale or {**old, "git_revision": None} != {**json.loads(text), "git_revision": None}:
        atomic_write_bytes(path, text.encode())
    return paths + [path]
