"""The engine's periodic-cell methods (`protocol.boundary = "periodic"`; geometry in
`periodic.py`): the cell's cycle (face velocities, velocity gradient, strain, faces and
tilt), its affine field, the pairs' image shifts, the stress sums the servo reads, and the
wrap of bodies at rebuilds. `Engine` inherits them; its loops call them in `ti.static`
branches, so a box of walls compiles none of them.

Fields they use (allocated by `Engine` only for a cell): `tilt`, `cell_rate`,
`cell_field`, `cell_home`, `cell_strain`, `cell_strain_sum`, `block_cell`
(and `cell_part` on a GPU); the faces are the walls' `wall_pos`, `wall_vel`, `wall_force`,
`wall_stiffness`.
"""
import taichi as ti

from . import periodic
from .faces import LEFT, RIGHT, BOTTOM, TOP
from .scene import SceneError

CELL_BLOCK = 8   # disks per block of the force loop on a CPU (`_cell_forces`)


class PeriodicCell:
    """Mixin of `Engine` (see the module docstring)."""

    def set_cell_shear(self, rate):
        """Shear a periodic cell at rate L_xy (1/s): the images above and below move
        apart along x at rate * Ly (m/s), the grains with them."""
        if not self.periodic:
            raise SceneError("set_cell_shear needs protocol.boundary='periodic'")
        self.shear_rate = float(rate)
        self._write_params()

    @ti.func
    def _update_cell(self, affine: ti.template(), dt, rate, centre):
        """Periodic cell, one cycle of it before the bodies move: the faces' velocities
        and the velocity gradient L they make (`cell_rate`); the affine field the bodies
        move with (`cell_field`, of the cell at the start of the cycle); the cell strain
        since the last rebuild (the sum of L dt: a servo's back and forth cancels), which
        flags a rebuild once the affine motion may have taken half the skin from a pair
        (`_check_moved`); then the faces move, and the tilt follows L (d tilt / dt =
        L_xx tilt + L_xy Ly) within half a cell length (the same lattice of images: the
        pairs' image numbers change, so a wrap flags a rebuild)."""
        ti.loop_config(serialize=True)
        for _ in range(1):
            if self.stop[None] == 0:
                for wall in ti.static(range(4)):
                    self._set_wall_velocity(wall, affine, dt, rate, centre)
                size = self._cell_lengths()
                rate_xx = (self.wall_vel[RIGHT] - self.wall_vel[LEFT]) / size[0]
                rate_yy = (self.wall_vel[TOP] - self.wall_vel[BOTTOM]) / size[1]
                rate_xy = self.params[14]
                self.cell_rate[None] = self._rel(ti.Vector([rate_xx, rate_yy, rate_xy]))
                self.cell_field[None] = self._affine_field()
                total = self.cell_strain_sum[None] + dt * self.cell_rate[None]
                self.cell_strain_sum[None] = total
                self.cell_strain[None] = ti.abs(total[0]) + ti.abs(total[1]) + ti.abs(total[2])
                if self.cell_strain[None] * ti.static(self._reach) > 0.5 * ti.static(self.skin):
                    self.moved[None] = 1
                for wall in ti.static(range(4)):
                    self.wall_pos[wall] += dt * self.wall_vel[wall]
                self.tilt[None] += dt * (rate_xx * self._rel(self.tilt[None]) + rate_xy * size[1])
                if ti.abs(self.tilt[None]) > 0.5 * size[0]:
                    self.tilt[None] -= size[0] if self.tilt[None] > 0 else -size[0]
                    self.moved[None] = 1

    @ti.func
    def _home_map(self):
        """Periodic cell: the affine map x -> F x + c (F_xx, F_xy, F_yy, c_x, c_y) that
        takes the cell of the last rebuild (`cell_home`) to the cell now, F = h h_home^-1:
        what the faces' field did to a point since (an exact image of the Euler steps, as
        fractional coordinates do not change), so the Verlet references need no update."""
        home = self.cell_home[None]
        size = self._cell_lengths()
        fxx, fyy = size[0] / home[2], size[1] / home[3]
        fxy = (self.tilt[None] - fxx * home[4]) / home[3]
        return ti.Vector([fxx, fxy, fyy,
                          self.wall_pos[LEFT] - fxx * home[0] - fxy * home[1],
                          self.wall_pos[BOTTOM] - fyy * home[1]])

    @ti.func
    def _carried(self, p, home_map):
        """Periodic cell: point p of the last rebuild's cell where the cell's deformation
        has carried it now (m)."""
        return ti.Vector([home_map[0] * p[0] + home_map[1] * p[1] + home_map[3],
                          home_map[2] * p[1] + home_map[4]])

    @ti.kernel
    def _rebase_references(self, pl: ti.template()):
        """Periodic cell: the Verlet references carried to the cell now (for a state
        copy: the references it holds are those of now; `_set_cell_home` follows)."""
        home_map = self._home_map()
        for i in range(pl.n):
            pl.reference[i] = self._carried(pl.reference[i], home_map)

    def _set_cell_home(self):
        """Periodic cell: the cell now becomes the Verlet references' home (at a
        rebuild, a state load or a rebase of the references)."""
        x0, x1, y0, y1 = (float(v) for v in self.wall_pos.to_numpy())
        self.cell_home[None] = ti.Vector([x0, y0, x1 - x0, y1 - y0, float(self.tilt[None])])

    @ti.func
    def _cell_lengths(self):
        """Periodic cell: (Lx, Ly), m (float64)."""
        return ti.Vector([self.wall_pos[RIGHT] - self.wall_pos[LEFT],
                          self.wall_pos[TOP] - self.wall_pos[BOTTOM]])

    @ti.func
    def _affine_field(self):
        """Periodic cell: this cycle's affine field (`_affine_velocity`), read once per
        loop: the left and bottom faces' velocities (m/s) and positions (m), L_xx, L_yy,
        L_xy (1/s)."""
        r = self.cell_rate[None]
        return ti.Vector([self.wall_vel[LEFT], self.wall_vel[BOTTOM], self.wall_pos[LEFT],
                          self.wall_pos[BOTTOM], r[0], r[1], r[2]], self.pos_real)

    @ti.func
    def _affine_velocity(self, p, field):
        """Periodic cell: the affine velocity at point p, m/s (working precision)."""
        dx = self._rel(p[0] - field[2])
        dy = self._rel(p[1] - field[3])
        return self._rel(ti.Vector([field[0] + field[4] * dx + field[6] * dy,
                                    field[1] + field[5] * dy]))

    @ti.func
    def _cell_geometry(self):
        """Periodic cell: Lx, Ly, tilt (m) and L_xx, L_yy, L_xy (1/s), read once per loop
        (zeros with walls)."""
        cell = ti.Vector.zero(self.pos_real, 6)
        if ti.static(self.periodic):
            size, r = self._cell_lengths(), self.cell_rate[None]
            cell = ti.Vector([size[0], size[1], self.tilt[None], r[0], r[1], r[2]], self.pos_real)
        return cell

    @ti.kernel
    def _wrap_bodies(self):
        """Periodic cell: every body moved by whole cell vectors into the cell (at a
        rebuild, which then finds each pair's nearest image), its members with it."""
        origin = ti.Vector([self.wall_pos[LEFT], self.wall_pos[BOTTOM]])
        for b in range(self.nb):
            self.x[b] = periodic.wrap(self.x[b], origin, self._cell_lengths(), self.tilt[None])
        if ti.static(self.clumped):
            for i in range(self.nd):
                self._place_disk(i)

    @ti.func
    def _image_shift(self, pl: ti.template(), s, cell):
        """The cell vectors (float64, m) that bring pair slot s's partner to its nearest
        image (as found at the last rebuild; zero, compiled away, with walls); cell:
        `_cell_geometry`."""
        shift = ti.Vector.zero(self.pos_real, 2)
        if ti.static(self.periodic):
            code = ti.cast(pl.image[s], ti.i32)
            if code != 4:   # most pairs are inside the cell
                shift = -periodic.lattice_vector(code // 3 - 1, code % 3 - 1,
                                                 ti.Vector([cell[0], cell[1]]), cell[2])
        return shift

    @ti.kernel
    def _find_images(self, pl: ti.template()):
        """Periodic cell: each listed pair's nearest image now (after a state is loaded)."""
        pos = ti.static(self._disk_pos_field())
        for i in range(self.nd):
            for s in range(pl.start[i], pl.start[i] + pl.count[i]):
                kx, ky = periodic.image_numbers(pos[pl.partner[s]] - pos[i], self._cell_lengths(),
                                                self.tilt[None])
                pl.image[s] = ti.cast(periodic.image_code(kx, ky), ti.i8)

    @ti.func
    def _cell_forces(self, pl: ti.template(), friction: ti.template(), dt, kn, kt, mu, cell):
        """Periodic cell on a CPU: the force loop by blocks of `CELL_BLOCK` consecutive
        disks (many small blocks, so that the threads share them), each summing its
        disks' shares of the cell sums in order into `block_cell`."""
        ti.loop_config(serialize=self.serial_heavy)
        for blk in range(self.cell_blocks):
            total = ti.Vector([0.0, 0.0, 0.0, 0.0])
            for k in range(CELL_BLOCK):
                i = blk * CELL_BLOCK + k
                if i < self.nd and self.stop[None] == 0:
                    total += self._disk_forces(pl, friction, dt, i, kn, kt, mu, 0.0, 0.0, 0.0,
                                               cell)
            self.block_cell[blk] = total

    @ti.func
    def _cell_sums(self):
        """Periodic cell: the disks' shares of the stress summed in a fixed order (by
        blocks of disks, then over blocks, as `_wall_sums`: the same on any number of
        threads), then the faces' forces (the contact stress times the face area) and
        stiffnesses for the servo (module `periodic`). Nothing once `stop` is set."""
        nblk = ti.static(self.cell_blocks)
        per = (self.nd + nblk - 1) // nblk
        if ti.static(not self.cell_by_block):   # a GPU: blocks of the disks' shares
            for blk in range(nblk):
                if self.stop[None] == 0:
                    total = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    for i in range(blk * per, ti.min((blk + 1) * per, self.nd)):
                        total += self.cell_part[i]
                    self.block_cell[blk] = total
        ti.loop_config(serialize=True)
        for _ in range(1):
            if self.stop[None] == 0:
                total = ti.Vector([0.0, 0.0, 0.0, 0.0])
                for blk in range(nblk):
                    total += self.block_cell[blk]
                size = self._rel(self._cell_lengths())
                fx, fy = total[0] / size[0], total[1] / size[1]
                kx, ky = 2.0 * total[2] / size[0] ** 2, 2.0 * total[3] / size[1] ** 2
                self.wall_force[LEFT], self.wall_force[RIGHT] = fx, fx
                self.wall_force[BOTTOM], self.wall_force[TOP] = fy, fy
                self.wall_stiffness[LEFT], self.wall_stiffness[RIGHT] = kx, kx
                self.wall_stiffness[BOTTOM], self.wall_stiffness[TOP] = ky, ky

    @ti.func
    def _affine_difference(self, l, cell):
        """Periodic cell: the affine field's velocity difference L l over branch l, m/s."""
        return self._rel(ti.Vector([cell[3] * l[0] + cell[5] * l[1], cell[4] * l[1]]))

    @ti.func
    def _stress_part(self, force, n, l, k):
        """A pair's share of the cell sums: force (on j) times branch l (xx, yy; N m) and
        its normal stiffness k (N/m) times (n_a l_a)^2 (xx, yy)."""
        return ti.Vector([force[0] * l[0], force[1] * l[1],
                          k * (n[0] * l[0]) ** 2, k * (n[1] * l[1]) ** 2])
