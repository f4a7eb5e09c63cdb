"""The broadphase grid's topology, one part per boundary: `BoxGrid` (the box of walls: a
grid from an origin, clipped at its border) and `CellGrid` (the periodic cell: a grid of
the cell's own fractional coordinates that wraps around, pairs at the partner's nearest
image, each pair's image kept).

A grid part supplies (`ti.func`s the pair list calls, `pl` the `PairList`):
- `allocate(pl, n, capacity, slots)`: the per-pair fields it keeps;
- `cell(pl, p, origin, cell, used)`: grid cell (cx, cy) of point p (m);
- `neighbour(gx, gy, used)`: a neighbouring cell's indices (wrapped or as they are);
- `separation(d, cell)`: the separation (m) at the pair's image and the image's code;
- `keep(pl, i, m, code)`, `move(pl, i, k, a)`: the image of row i's m-th candidate, and
  its move from position a to k when the shape drops candidates;
- `sort(pl, i, m)`: row i sorted by partner, each partner's image with it;
- `commit(pl, s, i, a)`: row i's a-th pair into the committed slot s.
"""
import taichi as ti

from . import periodic


@ti.data_oriented
class BoxGrid:
    """The box's grid: cells of `pl.cell_size` from `origin`, clipped to the grid."""
    images = False

    def allocate(self, pl, n, capacity, slots):
        pass

    @ti.func
    def cell(self, pl: ti.template(), p, origin, cell, used):
        nx, ny = ti.static(pl.cells)
        cx = ti.min(ti.max(int(ti.floor((p[0] - origin[0]) / pl.cell_size)), 0), nx - 1)
        cy = ti.min(ti.max(int(ti.floor((p[1] - origin[1]) / pl.cell_size)), 0), ny - 1)
        return cx, cy

    @ti.func
    def neighbour(self, gx, gy, used):
        return gx, gy

    @ti.func
    def separation(self, d, cell):
        return d, 4

    @ti.func
    def keep(self, pl: ti.template(), i, m, code):
        pass

    @ti.func
    def move(self, pl: ti.template(), i, k, a):
        pass

    @ti.func
    def sort(self, pl: ti.template(), i, m):
        pl._sort_row(pl.new_partner, i, m)

    @ti.func
    def commit(self, pl: ti.template(), s, i, a):
        pass


@ti.data_oriented
class CellGrid:
    """The periodic cell's grid: `used` cells across the cell (Lx, Ly, tilt), wrapping;
    each pair's image 3 (kx + 1) + (ky + 1) (`periodic.image_code`) in `pl.image`."""
    images = True

    def allocate(self, pl, n, capacity, slots):
        pl.image = ti.field(ti.i8, slots)
        pl.new_image = ti.field(ti.i32, (n, capacity))

    @ti.func
    def cell(self, pl: ti.template(), p, origin, cell, used):
        sx, sy = periodic.fractional(p, origin, ti.Vector([cell[0], cell[1]]), cell[2])
        cx = ti.min(int((sx - ti.floor(sx)) * used[0]), used[0] - 1)
        cy = ti.min(int((sy - ti.floor(sy)) * used[1]), used[1] - 1)
        return cx, cy

    @ti.func
    def neighbour(self, gx, gy, used):
        return (gx + used[0]) % used[0], (gy + used[1]) % used[1]

    @ti.func
    def separation(self, d, cell):
        size = ti.Vector([cell[0], cell[1]])
        kx, ky = periodic.image_numbers(d, size, cell[2])
        d -= periodic.lattice_vector(kx, ky, size, cell[2])
        return d, periodic.image_code(kx, ky)

    @ti.func
    def keep(self, pl: ti.template(), i, m, code):
        pl.new_image[i, m] = code

    @ti.func
    def move(self, pl: ti.template(), i, k, a):
        pl.new_image[i, k] = pl.new_image[i, a]

    @ti.func
    def sort(self, pl: ti.template(), i, m):
        for a in range(m):
            pl.new_partner[i, a] = pl.new_partner[i, a] * 16 + pl.new_image[i, a]
        pl._sort_row(pl.new_partner, i, m)
        for a in range(m):
            pl.new_image[i, a] = pl.new_partner[i, a] % 16
            pl.new_partner[i, a] = pl.new_partner[i, a] // 16

    @ti.func
    def commit(self, pl: ti.template(), s, i, a):
        pl.image[s] = ti.cast(pl.new_image[i, a], ti.i8)
