"""Broadphase: uniform grid and a half Verlet pair list with per-pair contact history.

Each pair also stores the force (and torque) it puts on its partner, and every disk
keeps the reverse list of the slots where it is the partner, so the force kernel sums
a disk's forces by gathering: no atomics, and the same summation order on any number
of threads.

The grid is built at each rebuild by counting disks per cell, a prefix sum and an
atomic scatter of disk ids. Cells are `2 r_max + skin` wide, so a 3x3 cell search finds
every pair closer than `r_i + r_j + skin`. Pairs are stored on the lower index (`j > i`),
sorted by `j`, with a fixed capacity per disk; overflow is flagged and the caller grows
the list and rebuilds (nothing is dropped). The shear force history and the stiffness
scale of each pair are carried from the old list to the new one at every rebuild.
"""
import numpy as np
import taichi as ti


@ti.data_oriented
class PairList:
    """Half neighbour list of `n` disks, `capacity` partners each.

    with_scale: allocate a per-pair stiffness scale (clump stiffness update, Eq. 1).
    cells: (nx, ny) grid capacity; disks outside it are clipped to the border cells.
    """

    def __init__(self, n, capacity, real, cell_size, cells, with_scale, clumped,
                 n_bodies=0, group_capacity=16, serial=(False, False)):
        self.n, self.capacity, self.real = n, capacity, real
        self.serial_light, self.serial_heavy = serial   # run loops serially (see engine)
        self.n_bodies, self.group_capacity = n_bodies, group_capacity
        self.cell_size = cell_size
        self.cells = cells
        self.with_scale, self.clumped = with_scale, clumped
        ncell = cells[0] * cells[1]
        self.count = ti.field(ti.i32, n)
        self.partner = ti.field(ti.i32, (n, capacity))
        self.shear = ti.field(real, (n, capacity))       # tangential force history, N
        self.new_count = ti.field(ti.i32, n)
        self.new_partner = ti.field(ti.i32, (n, capacity))
        self.new_shear = ti.field(real, (n, capacity))
        if with_scale:
            self.scale = ti.field(real, (n, capacity))   # kN_disk / kN_grain
            self.new_scale = ti.field(real, (n, capacity))
            # grain contact of each pair: body a's partner slot, a * group_capacity + slot
            self.group = ti.field(ti.i32, (n, capacity))
            self.group_partner = ti.field(ti.i32, (n_bodies, group_capacity))
            self.group_sum = ti.field(real, n_bodies * group_capacity)
            self.group_max = ti.field(real, n_bodies * group_capacity)
        # per slot i * capacity + k: force (N, x and y) and torque (N m) of the pair on
        # partner j, side by side so that the gather reads one cache line per slot
        self.pair_load = ti.Vector.field(3, real, n * capacity)
        self.rev_count = ti.field(ti.i32, n)                 # slots naming this disk
        self.rev = ti.field(ti.i32, (n, capacity))           # those slots, ascending
        self.new_rev_count = ti.field(ti.i32, n)
        self.cell_count = ti.field(ti.i32, ncell)
        self.cell_start = ti.field(ti.i32, ncell)
        self.cell_fill = ti.field(ti.i32, ncell)
        self.cell_of = ti.field(ti.i32, n)
        self.sorted_ids = ti.field(ti.i32, n)
        self.reference = ti.Vector.field(2, real, n)     # positions at the last rebuild
        self.overflow = ti.field(ti.i32, ())
        self.most = ti.field(ti.i32, ())                  # largest partner count seen
        self.most_groups = ti.field(ti.i32, ())           # largest partner body count seen
        self._init_scale()

    @ti.kernel
    def _init_scale(self):
        if ti.static(self.with_scale):
            for i, k in self.scale:
                self.scale[i, k] = 1.0

    @ti.func
    def _cell(self, p, origin):
        nx, ny = ti.static(self.cells)
        cx = ti.min(ti.max(int(ti.floor((p[0] - origin[0]) / self.cell_size)), 0), nx - 1)
        cy = ti.min(ti.max(int(ti.floor((p[1] - origin[1]) / self.cell_size)), 0), ny - 1)
        return cx, cy

    @ti.kernel
    def build(self, pos: ti.template(), radius: ti.template(), body: ti.template(),
              origin: ti.types.vector(2, float), skin: float):
        """Bin disks, find pairs closer than r_i + r_j + skin, carry history. No commit."""
        nx, ny = ti.static(self.cells)
        ti.loop_config(serialize=self.serial_light)
        for c in range(nx * ny):
            self.cell_count[c] = 0
            self.cell_fill[c] = 0
        ti.loop_config(serialize=self.serial_light)
        for i in range(self.n):
            cx, cy = self._cell(pos[i], origin)
            c = cx * ny + cy
            self.cell_of[i] = c
            self.new_rev_count[i] = 0
            ti.atomic_add(self.cell_count[c], 1)
        ti.loop_config(serialize=True)
        for c in range(nx * ny):
            if c == 0:
                self.cell_start[c] = 0
            else:
                self.cell_start[c] = self.cell_start[c - 1] + self.cell_count[c - 1]
        ti.loop_config(serialize=self.serial_light)
        for i in range(self.n):
            c = self.cell_of[i]
            slot = ti.atomic_add(self.cell_fill[c], 1)
            self.sorted_ids[self.cell_start[c] + slot] = i
        self.overflow[None] = 0
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(self.n):
            cx, cy = self._cell(pos[i], origin)
            m = 0
            for dx in ti.static(range(-1, 2)):
                for dy in ti.static(range(-1, 2)):
                    gx, gy = cx + dx, cy + dy
                    if 0 <= gx < nx and 0 <= gy < ny:
                        c = gx * ny + gy
                        for s in range(self.cell_start[c], self.cell_start[c] + self.cell_count[c]):
                            j = self.sorted_ids[s]
                            other_body = True
                            if ti.static(self.clumped):
                                other_body = body[j] != body[i]
                            reach = radius[i] + radius[j] + skin
                            if j > i and other_body and (pos[j] - pos[i]).norm_sqr() < reach * reach:
                                if m < self.capacity:
                                    self.new_partner[i, m] = j
                                else:
                                    self.overflow[None] = 1
                                m += 1
            ti.atomic_max(self.most[None], m)
            m = ti.min(m, self.capacity)
            self.new_count[i] = m
            # sorted by partner index: a deterministic order for the force sums
            self._sort_row(self.new_partner, i, m)
            # carry shear history (and stiffness scale) of pairs already listed
            for a in range(m):
                j = self.new_partner[i, a]
                ti.atomic_add(self.new_rev_count[j], 1)
                self.new_shear[i, a] = 0.0
                if ti.static(self.with_scale):
                    self.new_scale[i, a] = 1.0
                for b in range(self.count[i]):
                    if self.partner[i, b] == j:
                        self.new_shear[i, a] = self.shear[i, b]
                        if ti.static(self.with_scale):
                            self.new_scale[i, a] = self.scale[i, b]
        ti.loop_config(serialize=self.serial_light)
        for i in range(self.n):   # the reverse lists must fit too
            ti.atomic_max(self.most[None], self.new_rev_count[i])
            if self.new_rev_count[i] > self.capacity:
                self.overflow[None] = 1

    @ti.kernel
    def build_reverse(self):
        """Reverse lists of the current pairs, each sorted (deterministic force sums)."""
        ti.loop_config(serialize=self.serial_light)
        for j in range(self.n):
            self.rev_count[j] = 0
        ti.loop_config(serialize=self.serial_light)
        for i in range(self.n):
            for a in range(self.count[i]):
                j = self.partner[i, a]
                r = ti.atomic_add(self.rev_count[j], 1)
                if r < self.capacity:
                    self.rev[j, r] = i * self.capacity + a
                else:
                    self.overflow[None] = 1
        ti.loop_config(serialize=self.serial_light)
        for j in range(self.n):
            self._sort_row(self.rev, j, ti.min(self.rev_count[j], self.capacity))

    @ti.func
    def _sort_row(self, table: ti.template(), i, m):
        """Insertion sort of table[i, 0:m] in place, ascending (rows are a few entries)."""
        for a in range(1, m):
            key = table[i, a]
            b = a
            while b > 0:
                if table[i, b - 1] <= key:
                    break
                table[i, b] = table[i, b - 1]
                b -= 1
            table[i, b] = key

    @ti.kernel
    def build_groups(self, body: ti.template(), body_start: ti.template(),
                     body_count: ti.template()):
        """Give every new pair the index of its grain contact (body pair) for Eq. 1."""
        ti.loop_config(serialize=self.serial_heavy)
        for b in range(self.n_bodies):
            m = 0
            for i in range(body_start[b], body_start[b] + body_count[b]):
                for a in range(self.new_count[i]):
                    other = body[self.new_partner[i, a]]
                    slot = -1
                    for s in range(ti.min(m, self.group_capacity)):
                        if self.group_partner[b, s] == other:
                            slot = s
                    if slot < 0:
                        slot = m
                        if m < self.group_capacity:
                            self.group_partner[b, m] = other
                        else:
                            self.overflow[None] = 2
                        m += 1
                    self.group[i, a] = b * self.group_capacity + ti.min(slot, self.group_capacity - 1)
            ti.atomic_max(self.most_groups[None], m)

    def commit(self, pos):
        """Make the list built by `build` current and reset the displacement reference."""
        self._commit(pos)
        self.build_reverse()

    @ti.kernel
    def _commit(self, pos: ti.template()):
        ti.loop_config(serialize=self.serial_light)
        for i in range(self.n):
            self.count[i] = self.new_count[i]
            self.reference[i] = pos[i]
            for a in range(self.new_count[i]):
                self.partner[i, a] = self.new_partner[i, a]
                self.shear[i, a] = self.new_shear[i, a]
                if ti.static(self.with_scale):
                    self.scale[i, a] = self.new_scale[i, a]

    def state(self):
        """NumPy copy of (count, partner, shear, scale or None) for growing or checkpoints."""
        scale = self.scale.to_numpy() if self.with_scale else None
        return self.count.to_numpy(), self.partner.to_numpy(), self.shear.to_numpy(), scale

    def load(self, count, partner, shear, scale=None):
        """Fill the current list from NumPy arrays of at most `capacity` partners."""
        if np.any(count > self.capacity):
            raise ValueError("pair list state does not fit the capacity")
        k = min(partner.shape[1], self.capacity)
        dtype = np.float64 if self.real == ti.f64 else np.float32
        p = np.zeros((self.n, self.capacity), np.int32)
        s = np.zeros((self.n, self.capacity), dtype)
        p[:, :k], s[:, :k] = partner[:, :k], shear[:, :k]
        self.count.from_numpy(count.astype(np.int32))
        self.partner.from_numpy(p)
        self.shear.from_numpy(s)
        if self.with_scale:
            sc = np.ones((self.n, self.capacity), dtype)
            if scale is not None:
                sc[:, :k] = scale[:, :k]
            self.scale.from_numpy(sc)
        self.overflow[None] = 0
        self.build_reverse()
        if self.overflow[None]:
            raise ValueError("pair list state: a disk is the partner of more pairs than the capacity")
