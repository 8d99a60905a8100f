"""Metrics as RL users expect them: every outer iteration's row also to CSV and/or TensorBoard.

A callback is any object with ``on_iteration(row)``, and optionally ``on_start(rows)`` (the rows
already stored when a run starts or resumes) and ``close()``; ``run_experiment(...,
callbacks=[...])`` calls them. The run store's ``metrics.parquet`` stays the record the study
reads; these are views of it. ``goalgan run --log csv,tensorboard`` writes
``<run>/metrics.csv`` and ``<run>/tensorboard/``.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any, Sequence

LOG_FORMATS = ("csv", "tensorboard")


class CSVLogger:
    """One line per outer iteration; rewritten whole when a run resumes or a column appears, so
    the file always equals the stored metrics (atomic rewrites)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.rows: list[dict[str, Any]] = []
        self.columns: list[str] = []

    def on_start(self, rows: Sequence[dict[str, Any]]) -> None:
        self.rows = [dict(r) for r in rows]
        self._rewrite()

    def on_iteration(self, row: dict[str, Any]) -> None:
        self.rows.append(dict(row))
        if any(key not in self.columns for key in row):
            self._rewrite()
            return
        with open(self.path, "a", newline="") as f:
            csv.DictWriter(f, self.columns).writerow(row)

    def _rewrite(self) -> None:
        from goalgan_core.results import atomic_write_bytes

        self.columns = list(dict.fromkeys(key for row in self.rows for key in row))
        text = io.StringIO()
        writer = csv.DictWriter(text, self.columns)
        writer.writeheader()
        writer.writerows(self.rows)
        atomic_write_bytes(self.path, text.getvalue().encode())

    def close(self) -> None:
        pass


class TensorBoardLogger:
    """Each numeric metric as a scalar, its step the outer iteration (needs ``tensorboard``:
    ``pip install 'goalgan[logging]'``). A resumed run logs its new iterations only."""

    def __init__(self, log_dir: str | Path) -> None:
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError:
            from goalgan_core.errors import ConfigError

            raise ConfigError("--log tensorboard needs TensorBoard: pip install 'goalgan[logging]'") from None
        self.log_dir, self._writer_class, self.writer = Path(log_dir), SummaryWriter, None

    def on_iteration(self, row: dict[str, Any]) -> None:
        if self.writer is None:  # created here: the run directory exists by now
            self.writer = self._writer_class(log_dir=str(self.log_dir))
        step = int(row["outer_iteration"])
        for key, value in row.items():
            if key != "outer_iteration" and isinstance(value, (int, float)) and not isinstance(value, bool) \
                    and math.isfinite(value):
                self.writer.add_scalar(key, value, global_step=step)
        self.writer.flush()

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


def loggers(formats: Sequence[str], run_dir: str | Path) -> list:
    """The callbacks of ``--log csv,tensorboard`` for a run directory."""
    unknown = [f for f in formats if f not in LOG_FORMATS]
    if unknown:
        from goalgan_core.errors import ConfigError

        raise ConfigError(f"--log {unknown[0]!r} is unknown; use a comma-separated list of {', '.join(LOG_FORMATS)}")
    run_dir = Path(run_dir)
    out = []
    if "csv" in formats:
        out.append(CSVLogger(run_dir / "metrics.csv"))
    if "tensorboard" in formats:
        out.append(TensorBoardLogger(run_dir / "tensorboard"))
    return out
