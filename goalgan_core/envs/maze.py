"""Mazes as data: a text grid plus a cell size, parsed once into a ``Maze``.

Format (one maze per file)::

    ; comment lines start with ';', blank lines are ignored
    cell_size = 2.0        (optional header, metres; default 2.0)
    #####
    #...#                  '#' wall, '.' free, 'S' start (exactly one)
    ###.#                  rows are listed top (largest y) to bottom, all of equal width
    #S..#
    #####

Coordinates: the centre of the start cell is the origin; the cell in grid row ``i`` counted from
the bottom and column ``j`` has centre ``((j - j_S) * cell_size, (i - i_S) * cell_size)``.
Everything outside the grid counts as wall. The same ``Maze`` drives the point mass's collision
test, goal feasibility, the goal box and the coverage grid (and later the Ant's wall boxes).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from goalgan_core.errors import MazeFileError

WALL, FREE, START = "#", ".", "S"


@dataclass(frozen=True)
class Maze:
    """A parsed maze. ``free[i, j]`` is True for free cells; row 0 is the bottom row."""

    free: np.ndarray
    start_cell: tuple[int, int]
    cell_size: float
    name: str = "maze"

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape  # (rows, cols)

    @property
    def low(self) -> np.ndarray:
        """Lower-left corner of the grid's bounding box (the goal box's low corner)."""
        i0, j0 = self.start_cell
        return np.array([(-j0 - 0.5) * self.cell_size, (-i0 - 0.5) * self.cell_size])

    @property
    def high(self) -> np.ndarray:
        rows, cols = self.shape
        return self.low + self.cell_size * np.array([cols, rows])

    def cell_index(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row and column index of each point (may be outside the grid)."""
        rel = (np.asarray(points, dtype=np.float64)[..., :2] - self.low) / self.cell_size
        return np.floor(rel[..., 1]).astype(np.int64), np.floor(rel[..., 0]).astype(np.int64)

    def is_free(self, points: np.ndarray) -> np.ndarray:
        """True where a point lies inside a free cell (vectorised over leading axes)."""
        return self.free_at(*self.cell_index(points))

    def free_at(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """True where grid cell (row, col) is free; cells outside the grid are walls."""
        padded = self._padded_free
        r = np.minimum(np.maximum(rows + 1, 0), padded.shape[0] - 1)
        c = np.minimum(np.maximum(cols + 1, 0), padded.shape[1] - 1)
        return padded[r, c]

    @cached_property
    def _padded_free(self) -> np.ndarray:
        """The free grid with a wall border, so that out-of-grid lookups clip onto a wall."""
        return np.pad(self.free, 1, constant_values=False)

    def free_cell_centres(self) -> np.ndarray:
        """Centres of all free cells, shape (n_free, 2), bottom row first."""
        rows, cols = np.nonzero(self.free)
        return self.low + self.cell_size * np.stack([cols + 0.5, rows + 0.5], axis=1)

    def wall_cell_centres(self) -> np.ndarray:
        rows, cols = np.nonzero(~self.free)
        return self.low + self.cell_size * np.stack([cols + 0.5, rows + 0.5], axis=1)

    def sample_free(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Points uniform over the free cells (a free cell uniformly, then a point in it)."""
        centres = self.free_cell_centres()
        cells = centres[rng.integers(len(centres), size=n)]
        half = self.cell_size / 2
        return cells + rng.uniform(-half, half, size=(n, 2))

    def cell_grid(self, resolution: int) -> np.ndarray:
        """Coverage test goals: centres of a resolution x resolution grid in every free cell
        (supplement B.2; authors' maze_evaluate.py: 4 x 4 per 2 m cell gives 0.5 m spacing, 112 goals in the U-maze)."""
        offsets = (np.arange(resolution) + 0.5) / resolution - 0.5
        ox, oy = np.meshgrid(offsets, offsets, indexing="xy")
        sub = self.cell_size * np.stack([ox.ravel(), oy.ravel()], axis=1)
        centres = self.free_cell_centres()
        return (centres[:, None, :] + sub[None, :, :]).reshape(-1, 2)


def parse_maze(text: str, source: str = "<maze>") -> Maze:
    """Parse the maze text format; raise MazeFileError naming source, line and problem."""
    cell_size = 2.0
    rows: list[tuple[int, str]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if "=" in line:
            key, _, value = (part.strip() for part in line.partition("="))
            if rows:
                raise MazeFileError(f"{source}:{lineno}: header line {line!r} after the grid started; put headers first")
            if key != "cell_size":
                raise MazeFileError(f"{source}:{lineno}: unknown header {key!r}; the only header is 'cell_size = <metres>'")
            try:
                cell_size = float(value)
            except ValueError:
                raise MazeFileError(f"{source}:{lineno}: cell_size {value!r} is not a number") from None
            if not (cell_size > 0 and np.isfinite(cell_size)):
                raise MazeFileError(f"{source}:{lineno}: cell_size must be a positive number, got {value}")
            continue
        bad = sorted(set(line) - {WALL, FREE, START})
        if bad:
            raise MazeFileError(f"{source}:{lineno}: unknown character {bad[0]!r}; use '#' wall, '.' free, 'S' start")
        rows.append((lineno, line))
    if not rows:
        raise MazeFileError(f"{source}: no maze grid found; write rows of '#', '.' and 'S'")
    width = len(rows[0][1])
    for lineno, line in rows:
        if len(line) != width:
            raise MazeFileError(f"{source}:{lineno}: row has {len(line)} cells but the first row has {width}; "
                                "all rows must have the same width")
    starts = [(lineno, line.index(START)) for lineno, line in rows if START in line]
    n_starts = sum(line.count(START) for _, line in rows)
    if n_starts == 0:
        raise MazeFileError(f"{source}: no start cell; mark exactly one cell with 'S'")
    if n_starts > 1:
        raise MazeFileError(f"{source}:{starts[-1][0]}: more than one 'S'; mark exactly one start cell")
    grid = np.array([[c != WALL for c in line] for _, line in reversed(rows)], dtype=bool)
    height = len(rows)
    start_row_text = next(i for i, (_, line) in enumerate(rows) if START in line)
    start_cell = (height - 1 - start_row_text, rows[start_row_text][1].index(START))
    reach = _reachable(grid, start_cell)
    unreachable = np.argwhere(grid & ~reach)
    if len(unreachable):
        i, j = unreachable[0]
        lineno = rows[height - 1 - i][0]
        raise MazeFileError(f"{source}:{lineno}: free cell in column {j + 1} cannot be reached from 'S'; "
                            "open a path or turn it into '#'")
    return Maze(free=grid, start_cell=start_cell, cell_size=cell_size, name=Path(source).stem)


def load_maze_file(path: str | Path) -> Maze:
    """Read and parse a maze file (clear one-line errors for missing/unreadable files)."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise MazeFileError(f"{path}: maze file not found; check the --maze-file path") from None
    except (OSError, UnicodeDecodeError) as err:
        raise MazeFileError(f"{path}: cannot read maze file ({err.__class__.__name__})") from None
    return parse_maze(text, source=str(path))


def _reachable(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Free cells 4-connected to the start cell (breadth-first search)."""
    seen = np.zeros_like(free)
    seen[start] = True
    queue = deque([start])
    while queue:
        i, j = queue.popleft()
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            a, b = i + di, j + dj
            if 0 <= a < free.shape[0] and 0 <= b < free.shape[1] and free[a, b] and not seen[a, b]:
                seen[a, b] = True
                queue.append((a, b))
    return seen
