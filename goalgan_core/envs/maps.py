"""Maze layouts shipped with goalgan, as data in the maze text format (see maze.py).

Rows are listed top (largest y) to bottom; '#' wall, '.' free, 'S' start; ';' starts a comment
line and 'cell_size = 2.0' sets the cell size.
"""

U_MAZE = """\
; U-maze of supplement B.2 (rllab-curriculum maze_id=0), 2 m cells, start at the origin.
cell_size = 2.0
#####
#...#
###.#
#S..#
#####
"""

MULTI_PATH_MAZE = """\
; Multi-path maze of paper §5.2, in our own layout: the paper's was not recovered.
; Every free cell is reachable from the start along at least two routes.
cell_size = 2.0
#######
#.....#
#.#.#.#
#.....#
#.#.#.#
#..S..#
#######
"""
