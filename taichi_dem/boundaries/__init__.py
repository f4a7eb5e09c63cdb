"""Boundaries as parts of the engine: `Walls` (a box of four walls) and `PeriodicCell`,
both `servo.Faces` with one servo. A boundary supplies, to the loops that call it:

- `contacts`: the walls grains touch (4, or 0 in a cell);
- `grid`: the pair list's grid topology (`grid.py`: `BoxGrid`, `CellGrid`);
- at a rebuild, `grid_frame(e)` (the pair list's grid origin, cell and cells used) and
  `after_rebuild(e, pl)`; after a state load, `after_load(e, pl)`;
- per cycle (`ti.func`s): `begin_cycle` (its motion before the bodies', and the affine
  field they move with), `move(e, b, ...)` (body b's centre), `check_moved(e, pl, i, ...)`
  (member i's Verlet test), `end_cycle` (its motion after the bodies');
- in the force loop: `geometry(e)`, `image_shift(e, pl, s, cell)` (the partner's image),
  `relative_velocity`, `pair_share` (a pair's share of its sums), `disk_contacts` (a
  member's contacts with it), `force_loop` and `sums` (the ordered sums the servo reads);
- `gap(e, p, wall)`: a point's signed distance from a face;
- `get_state` / `set_state`: its arrays in the engine's state.

A new boundary (a membrane, a shear cell) is one more class here with these members.
"""
from .cell import PeriodicCell
from .walls import Walls

BOUNDARIES = {"walls": Walls, "periodic": PeriodicCell}


def make_boundary(name, engine):
    """The boundary part `name` ("walls" or "periodic") for `engine`."""
    return BOUNDARIES[name](engine)
