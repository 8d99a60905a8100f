import numpy as np
import pytest

from goalgan_core.envs.maps import MULTI_PATH_MAZE, U_MAZE
from goalgan_core.envs.maze import load_maze_file, parse_maze
from goalgan_core.errors import MazeFileError


def test_u_maze_geometry_matches_spec():
    maze = parse_maze(U_MAZE)
    assert maze.cell_size == 2.0
    np.testing.assert_allclose(maze.low, [-3, -3])
    np.testing.assert_allclose(maze.high, [7, 7])
    centres = {tuple(c) for c in maze.free_cell_centres().round(6)}
    assert centres == {(0, 0), (2, 0), (4, 0), (4, 2), (0, 4), (2, 4), (4, 4)}
    # inner wall block x in [-1, 3], y in [1, 3]; outer walls around
    assert not maze.is_free(np.array([[0.0, 2.0], [2.0, 2.0], [-2.0, 0.0], [0.0, 6.0]])).any()
    assert maze.is_free(np.array([[0.0, 0.0], [4.9, 4.9], [4.0, 2.0], [-0.99, 4.0]])).all()


def test_u_maze_coverage_grid_has_112_goals_at_half_metre_spacing():
    grid = parse_maze(U_MAZE).cell_grid(4)
    assert grid.shape == (112, 2)
    start_cell = grid[np.all(np.abs(grid) < 1, axis=1)]
    assert sorted(set(start_cell[:, 0].round(6))) == [-0.75, -0.25, 0.25, 0.75]


def test_multi_path_maze_every_free_cell_on_a_loop():
    maze = parse_maze(MULTI_PATH_MAZE)
    free = maze.free
    # every free cell has >= 2 free neighbours, so removing one edge never disconnects it
    for i, j in np.argwhere(free):
        neighbours = sum(free[i + di, j + dj] for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)))
        assert neighbours >= 2, (i, j)


@pytest.mark.parametrize("text, message", [
    ("###\n#.#\n###\n", "no start cell"),
    ("####\n#SS#\n####\n", "more than one 'S'"),
    ("####\n#S.#\n###\n", "row has 3 cells"),
    ("####\n#Sx#\n####\n", "unknown character 'x'"),
    ("#####\n#S#.#\n#####\n", "cannot be reached"),
    ("cell_size = -1\n###\n#S#\n###\n", "positive number"),
    ("colour = red\n###\n#S#\n###\n", "unknown header"),
    ("; only a comment\n", "no maze grid"),
])
def test_malformed_maze_errors_name_the_problem(text, message):
    with pytest.raises(MazeFileError, match=message):
        parse_maze(text, source="bad.txt")


def test_maze_error_names_file_and_line(tmp_path):
    path = tmp_path / "my_maze.txt"
    path.write_text("; comment\n####\n#S.#\n#..\n####\n")
    with pytest.raises(MazeFileError) as err:
        load_maze_file(path)
    assert str(err.value).startswith(f"{path}:4:")
    assert "\n" not in str(err.value)


def test_missing_maze_file(tmp_path):
    with pytest.raises(MazeFileError, match="not found"):
        load_maze_file(tmp_path / "nope.txt")
