"""The periodic cell (`protocol.boundary = "periodic"`; geometry in `periodic.py`).

No grain touches a face (`contacts = 0`): pairs meet at the nearest image (`image_shift`),
the faces carry the contacts' stress instead (`sums`, which the one servo of
`servo.Faces` reads), and bodies move with the faces' affine field (`begin_cycle`,
`move`). The cell's cycle: face velocities, velocity gradient, strain since the last
rebuild, faces and tilt; the wrap of bodies at rebuilds.

Fields: the faces' (`servo.Faces`), `tilt`, `rate`, `field`, `home`, `strain`,
`strain_sum`, `block_cell` (and `cell_part` where the force loop keeps each disk's share).
"""
import numpy as np
import taichi as ti

from .. import periodic
from ..backend import CELL_BLOCK
from ..faces import LEFT, RIGHT, BOTTOM, TOP
from ..forces import disk_forces
from ..grid import CellGrid
from .servo import Faces


class GridError(ValueError):
    """The cell no longer fits the pair list's grid."""


@ti.data_oriented
class PeriodicCell(Faces):
    """A periodic cell whose faces are at the box (see the module docstring)."""
    contacts = 0

    def __init__(self, e):
        super().__init__(e)
        self.grid = CellGrid()   # the pair list's grid topology
        real, pos = e.real, e.pos_real
        self.pos_real = pos
        self.tilt = ti.field(pos, ())             # x offset of the images above, m
        self.rate = ti.Vector.field(3, real, ())  # L_xx, L_yy, L_xy of the cycle, 1/s
        self.field = ti.Vector.field(7, pos, ())  # its affine field (`affine_field`)
        # the cell when the Verlet references were taken (left, bottom face, Lx, Ly,
        # tilt; m): `home_map` carries them with the cell since
        self.home = ti.Vector.field(5, pos, ())
        # L dt summed since the last rebuild (xx, yy, xy), and the bound it sets on the
        # affine change of a pair's separation per unit separation, |xx| + |yy| + |xy|
        self.strain_sum = ti.Vector.field(3, real, ())
        self.strain = ti.field(real, ())
        # the cell sums from each disk's owned pairs, sum f_a l_a (xx, yy; N m) and
        # sum k_n (n_a l_a)^2 (xx, yy; N m), in a fixed order: by blocks of disks, then
        # over the blocks (`sums`). By block (`backend.cell_by_block`), the force loop
        # runs by blocks of CELL_BLOCK disks and sums as it goes; else each disk keeps
        # its share (`cell_part`) and blocks of them are summed
        self.by_block = e.backend.cell_by_block
        self.blocks = e.backend.cell_blocks(e.nd)
        self.block_cell = ti.Vector.field(4, real, self.blocks)
        if not self.by_block:
            self.cell_part = ti.Vector.field(4, real, e.nd)

    # ---------------------------------------------------------------- rebuilds
    def grid_frame(self, e):
        """Wraps the bodies into the cell, restarts its strain and home; returns the
        pair list's grid origin, cell (Lx, Ly, tilt) and cells used (GridError if the
        cell no longer fits the grid)."""
        x0, x1, y0, y1 = (float(v) for v in self.pos.to_numpy())
        size, tilt = (x1 - x0, y1 - y0), float(self.tilt[None])
        try:
            used = periodic.grid_cells(size, tilt, e.cell_size, e.grid_cells)
        except ValueError as err:
            raise GridError(str(err)) from None
        self.strain[None] = 0.0
        self.strain_sum[None] = ti.Vector([0.0, 0.0, 0.0])
        self.set_home()
        self.wrap_bodies(e)
        return ti.Vector([x0, y0]), ti.Vector([size[0], size[1], tilt]), ti.Vector(list(used))

    def after_rebuild(self, e, pl):
        pass

    def set_home(self):
        """The cell now becomes the Verlet references' home (at a rebuild, a state load
        or a rebase of the references)."""
        x0, x1, y0, y1 = (float(v) for v in self.pos.to_numpy())
        self.home[None] = ti.Vector([x0, y0, x1 - x0, y1 - y0, float(self.tilt[None])])

    @ti.kernel
    def wrap_bodies(self, e: ti.template()):
        """Every body moved by whole cell vectors into the cell (at a rebuild, which then
        finds each pair's nearest image), its members with it."""
        origin = ti.Vector([self.pos[LEFT], self.pos[BOTTOM]])
        for b in range(e.nb):
            e.x[b] = periodic.wrap(e.x[b], origin, self.lengths(), self.tilt[None])
        if ti.static(e.clumped):
            for i in range(e.nd):
                e.bodies.place_disk(i)

    @ti.kernel
    def find_images(self, e: ti.template(), pl: ti.template()):
        """Each listed pair's nearest image now (after a state is loaded)."""
        pos = ti.static(e.bodies.disk_pos)
        for i in range(e.nd):
            for s in range(pl.start[i], pl.start[i] + pl.count[i]):
                kx, ky = periodic.image_numbers(pos[pl.partner[s]] - pos[i], self.lengths(),
                                                self.tilt[None])
                pl.image[s] = ti.cast(periodic.image_code(kx, ky), ti.i8)

    @ti.kernel
    def rebase_references(self, pl: ti.template()):
        """The Verlet references carried to the cell now (for a state copy: the
        references it holds are those of now; `set_home` follows)."""
        home_map = self.home_map()
        for i in range(pl.n):
            pl.reference[i] = self.carried(pl.reference[i], home_map)

    # ------------------------------------------------------------------ cycles
    @ti.func
    def begin_cycle(self, e: ti.template(), affine: ti.template(), dt, rate, centre, half):
        """One cycle of the cell before the bodies move: the faces' velocities and the
        velocity gradient L they make (`rate`); the affine field the bodies move with
        (`field`, of the cell at the start of the cycle); the cell strain since the last
        rebuild (the sum of L dt: a servo's back and forth cancels), which flags a
        rebuild once the affine motion may have taken half the skin from a pair; then the
        faces move, and the tilt follows L (d tilt / dt = L_xx tilt + L_xy Ly) within
        half a cell length (the same lattice of images: the pairs' image numbers change,
        so a wrap flags a rebuild). Returns the field, the map from the last rebuild's
        cell (`home_map`) and what the strain leaves of `half` (m)."""
        ti.loop_config(serialize=True)
        for _ in range(1):
            if e.stop[None] == 0:
                for wall in ti.static(range(4)):
                    self.set_velocity(e, wall, affine, dt, rate, centre)
                size = self.lengths()
                rate_xx = (self.vel[RIGHT] - self.vel[LEFT]) / size[0]
                rate_yy = (self.vel[TOP] - self.vel[BOTTOM]) / size[1]
                rate_xy = e.par.shear_rate[None]
                self.rate[None] = e._rel(ti.Vector([rate_xx, rate_yy, rate_xy]))
                self.field[None] = self.affine_field()
                total = self.strain_sum[None] + dt * self.rate[None]
                self.strain_sum[None] = total
                self.strain[None] = ti.abs(total[0]) + ti.abs(total[1]) + ti.abs(total[2])
                if self.strain[None] * ti.static(e.reach) > 0.5 * ti.static(e.skin):
                    e.moved[None] = 1
                for wall in ti.static(range(4)):
                    self.pos[wall] += dt * self.vel[wall]
                self.tilt[None] += dt * (rate_xx * e._rel(self.tilt[None]) + rate_xy * size[1])
                if ti.abs(self.tilt[None]) > 0.5 * size[0]:
                    self.tilt[None] -= size[0] if self.tilt[None] > 0 else -size[0]
                    e.moved[None] = 1
        half -= 0.5 * self.strain[None] * ti.static(e.reach)
        return self.field[None], self.home_map(), half

    @ti.func
    def move(self, e: ti.template(), b, affine: ti.template(), dt, rate, centre, field):
        """Body b's centre by its fluctuation velocity plus the faces' field."""
        e.x[b] += dt * (e.v[b] + self.affine_velocity(e, e.x[b], field))

    @ti.func
    def check_moved(self, e: ti.template(), pl: ti.template(), i, affine: ti.template(), rate,
                    centre, half, home_map):
        """Flag a rebuild if disk i moved `half` (m, what the cell's strain leaves of
        half the skin) from its Verlet reference carried by the cell's deformation since
        the rebuild (`home_map`)."""
        if (e._pos(i) - self.carried(pl.reference[i], home_map)).norm_sqr() > half * half:
            e.moved[None] = 1

    @ti.func
    def end_cycle(self, e: ti.template(), affine: ti.template(), dt, rate, centre):
        """The faces moved in `begin_cycle`."""
        pass

    @ti.func
    def home_map(self):
        """The affine map x -> F x + c (F_xx, F_xy, F_yy, c_x, c_y) that takes the cell of
        the last rebuild (`home`) to the cell now, F = h h_home^-1: what the faces' field
        did to a point since (an exact image of the Euler steps, as fractional
        coordinates do not change), so the Verlet references need no update."""
        home = self.home[None]
        size = self.lengths()
        fxx, fyy = size[0] / home[2], size[1] / home[3]
        fxy = (self.tilt[None] - fxx * home[4]) / home[3]
        return ti.Vector([fxx, fxy, fyy,
                          self.pos[LEFT] - fxx * home[0] - fxy * home[1],
                          self.pos[BOTTOM] - fyy * home[1]])

    @ti.func
    def carried(self, p, home_map):
        """Point p of the last rebuild's cell where the cell's deformation has carried it
        now (m)."""
        return ti.Vector([home_map[0] * p[0] + home_map[1] * p[1] + home_map[3],
                          home_map[2] * p[1] + home_map[4]])

    @ti.func
    def lengths(self):
        """(Lx, Ly), m (float64)."""
        return ti.Vector([self.pos[RIGHT] - self.pos[LEFT], self.pos[TOP] - self.pos[BOTTOM]])

    @ti.func
    def affine_field(self):
        """This cycle's affine field (`affine_velocity`), read once per loop: the left and
        bottom faces' velocities (m/s) and positions (m), L_xx, L_yy, L_xy (1/s)."""
        r = self.rate[None]
        return ti.Vector([self.vel[LEFT], self.vel[BOTTOM], self.pos[LEFT],
                          self.pos[BOTTOM], r[0], r[1], r[2]], self.pos_real)

    @ti.func
    def affine_velocity(self, e: ti.template(), p, field):
        """The affine velocity at point p, m/s (working precision)."""
        dx = e._rel(p[0] - field[2])
        dy = e._rel(p[1] - field[3])
        return e._rel(ti.Vector([field[0] + field[4] * dx + field[6] * dy,
                                 field[1] + field[5] * dy]))

    # ------------------------------------------------------------------ forces
    @ti.func
    def geometry(self, e: ti.template()):
        """Lx, Ly, tilt (m) and L_xx, L_yy, L_xy (1/s), read once per loop."""
        size, r = self.lengths(), self.rate[None]
        return ti.Vector([size[0], size[1], self.tilt[None], r[0], r[1], r[2]], e.pos_real)

    @ti.func
    def image_shift(self, e: ti.template(), pl: ti.template(), s, cell):
        """The cell vectors (float64, m) that bring pair slot s's partner to its nearest
        image (as found at the last rebuild); cell: `geometry`."""
        shift = ti.Vector.zero(e.pos_real, 2)
        code = ti.cast(pl.image[s], ti.i32)
        if code != 4:   # most pairs are inside the cell
            shift = -periodic.lattice_vector(code // 3 - 1, code % 3 - 1,
                                             ti.Vector([cell[0], cell[1]]), cell[2])
        return shift

    @ti.func
    def relative_velocity(self, e: ti.template(), dv, l, cell):
        """dv plus the affine field's velocity difference L l over branch l, m/s."""
        return dv + e._rel(ti.Vector([cell[3] * l[0] + cell[5] * l[1], cell[4] * l[1]]))

    @ti.func
    def pair_share(self, e: ti.template(), part, force, n, l, k):
        """part plus a pair's share of the cell sums: force (on j) times branch l (xx, yy;
        N m) and its normal stiffness k (N/m) times (n_a l_a)^2 (xx, yy)."""
        return part + ti.Vector([force[0] * l[0], force[1] * l[1],
                                 k * (n[0] * l[0]) ** 2, k * (n[1] * l[1]) ** 2])

    @ti.func
    def disk_contacts(self, e: ti.template(), friction: ti.template(), dt, i, bi, xi, oi,
                      wkn, wkt, wmu, fi, ti_):
        """No grain touches a face."""
        return fi, ti_

    @ti.func
    def force_loop(self, e: ti.template(), pl: ti.template(), friction: ti.template(), dt,
                   kn, kt, mu, wkn, wkt, wmu, cell):
        """Every disk's pairs (`forces.disk_forces`): by blocks of CELL_BLOCK consecutive
        disks (many small blocks, so that the threads share them), each summing its
        disks' shares of the cell sums in order into `block_cell`, or each disk keeping
        its share; then the cell sums."""
        if ti.static(self.by_block):
            ti.loop_config(serialize=e.backend.serial_heavy)
            for blk in range(self.blocks):
                total = ti.Vector([0.0, 0.0, 0.0, 0.0])
                for k in range(CELL_BLOCK):
                    i = blk * CELL_BLOCK + k
                    if i < e.nd and e.stop[None] == 0:
                        total += disk_forces(e, pl, friction, dt, i, kn, kt, mu, 0.0, 0.0, 0.0,
                                             cell)
                self.block_cell[blk] = total
        else:
            ti.loop_config(serialize=e.backend.serial_heavy)
            for i in range(e.nd):
                if e.stop[None] == 0:
                    self.cell_part[i] = disk_forces(e, pl, friction, dt, i, kn, kt, mu,
                                                    wkn, wkt, wmu, cell)
        self.sums(e)

    @ti.func
    def sums(self, e: ti.template()):
        """The disks' shares of the stress summed in a fixed order (by blocks of disks,
        then over blocks: the same on any number of threads), then the faces' forces (the
        contact stress times the face area) and stiffnesses for the servo (module
        `periodic`). Nothing once `stop` is set."""
        nblk = ti.static(self.blocks)
        per = (e.nd + nblk - 1) // nblk
        if ti.static(not self.by_block):   # blocks of the disks' shares
            for blk in range(nblk):
                if e.stop[None] == 0:
                    total = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    for i in range(blk * per, ti.min((blk + 1) * per, e.nd)):
                        total += self.cell_part[i]
                    self.block_cell[blk] = total
        ti.loop_config(serialize=True)
        for _ in range(1):
            if e.stop[None] == 0:
                total = ti.Vector([0.0, 0.0, 0.0, 0.0])
                for blk in range(nblk):
                    total += self.block_cell[blk]
                size = e._rel(self.lengths())
                fx, fy = total[0] / size[0], total[1] / size[1]
                kx, ky = 2.0 * total[2] / size[0] ** 2, 2.0 * total[3] / size[1] ** 2
                self.force[LEFT], self.force[RIGHT] = fx, fx
                self.force[BOTTOM], self.force[TOP] = fy, fy
                self.stiffness[LEFT], self.stiffness[RIGHT] = kx, kx
                self.stiffness[BOTTOM], self.stiffness[TOP] = ky, ky

    # ------------------------------------------------------------------- state
    def get_state(self, e, pl, shear_rate):
        """The faces, a zero wall shear (no wall contacts; the state's format), and
        [tilt (m), shear rate L_xy (1/s), the strain since the last rebuild (4)]; the
        Verlet references are first carried to the cell now, as with walls."""
        self.rebase_references(pl)
        self.set_home()
        state = {"wall_" + name: getattr(self, name).to_numpy() for name in Faces.FIELDS}
        state["wall_shear"] = np.zeros((e.nd, 4), e.np_real)
        state["cell"] = np.array([self.tilt[None], shear_rate, self.strain[None],
                                  *self.strain_sum[None]])
        return state

    def set_state(self, e, state):
        """The faces and the cell; returns the shear rate (1/s)."""
        for name in Faces.FIELDS:
            getattr(self, name).from_numpy(state["wall_" + name])
        tilt, shear_rate, strain, *strain_sum = (float(v) for v in state["cell"])
        self.tilt[None], self.strain[None] = tilt, strain
        self.strain_sum[None] = strain_sum
        return shear_rate

    def after_load(self, e, pl):
        """References of the cell now."""
        self.set_home()
        self.find_images(e, pl)
