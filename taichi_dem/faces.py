"""The four sides of a sample: walls of the box, or faces of a periodic cell, indexed
LEFT, RIGHT, BOTTOM, TOP (`Engine.wall_pos`, `wall_vel`, `wall_force`, ...)."""
LEFT, RIGHT, BOTTOM, TOP = range(4)
WALL_NAMES = ("left", "right", "bottom", "top")
INWARD = ((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0))   # each wall's normal into the box
