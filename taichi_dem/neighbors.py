"""Broadphase: uniform grid and a half Verlet pair list with per-pair contact history.

Each pair also stores the force (and torque) it puts on its partner, and every disk
keeps the reverse list of the slots where it is the partner, so the force kernel sums
a disk's forces by gathering: no atomics, and the same summation order on any number
of threads.

The grid is built at each rebuild by counting disks per cell, a prefix sum and an
atomic scatter of disk ids. Cells are `2 r_max + skin` wide, so a 3x3 cell search finds
every pair closer than `r_i + r_j + skin`. In a periodic cell (`periodic.py`) the grid
divides the cell's own coordinates, wraps around, and pairs are judged at the partner's
nearest image. Pairs are stored on the lower index (`j > i`),
sorted by `j`. The list is built in rows of a fixed capacity per disk, then committed
compactly: row i's pairs sit at slots `start[i] .. start[i] + count[i] - 1` of the pair
arrays, rows one after another, so the force loop streams them (20,000 disks, 2
threads: +5-7 % against rows of 12 slots). Overflow of a row, of the reverse lists or of
the pair arrays is flagged and the caller grows the list and rebuilds (nothing is
dropped). The shear force history, the stiffness scale and (ellipses) the contact normal
of each pair are carried from the old list to the new one at every rebuild.
"""
import numpy as np
import taichi as ti

from .grid import BoxGrid


@ti.data_oriented
class PairList:
    """Half neighbour list of `n` disks, at most `capacity` partners each and `slots`
    pairs in all.

    with_scale: allocate a per-pair stiffness scale (clump stiffness update, Eq. 1).
    with_normal: allocate a per-pair contact normal (ellipses: the last step's normal,
    (0, 0) while not in contact, starts the next step's Newton iteration).
    cells: (nx, ny) grid capacity; disks outside it are clipped to the border cells.
    grid: the grid's topology, the boundary's part (`grid.py`: `BoxGrid`, `CellGrid`, whose
    `build` reads `cell` and `used`).
    real: the type of the contact history; pos_real: the type of positions (default real).
    """

    def __init__(self, n, capacity, slots, real, cell_size, cells, with_scale, clumped,
                 n_bodies=0, group_capacity=16, serial=(False, False), with_normal=False,
                 pos_real=None, grid=None):
        self.grid = grid or BoxGrid()
        self.n, self.capacity, self.slots, self.real = n, capacity, slots, real
        self.pos_real = pos_real or real
        self.serial_light, self.serial_heavy = serial   # run loops serially (see engine)
        self.n_bodies, self.group_capacity = n_bodies, group_capacity
        self.cell_size = cell_size
        self.cells = cells
        self.with_scale, self.clumped, self.with_normal = with_scale, clumped, with_normal
        ncell = cells[0] * cells[1]
        # the committed list: row i is slots start[i] .. start[i] + count[i] - 1
        self.count = ti.field(ti.i32, n)
        self.start = ti.field(ti.i32, n)
        self.partner = ti.field(ti.i32, slots)
        self.shear = ti.field(real, slots)       # tangential force history, N
        # force (N, x and y) and torque (N m) of the pair on its partner j
        self.pair_load = ti.Vector.field(3, real, slots)
        # the list being built, in rows of `capacity`
        self.new_count = ti.field(ti.i32, n)
        self.new_start = ti.field(ti.i32, n)
        self.new_partner = ti.field(ti.i32, (n, capacity))
        self.new_shear = ti.field(real, (n, capacity))
        if with_normal:
            self.normal = ti.Vector.field(2, real, slots)
            self.new_normal = ti.Vector.field(2, real, (n, capacity))
        self.grid.allocate(self, n, capacity, slots)   # a periodic pair's image
        if with_scale:
            self.scale = ti.field(real, slots)   # kN_disk / kN_grain
            self.new_scale = ti.field(real, (n, capacity))
            # grain contact of each pair: body a's partner slot, a * group_capacity + slot
            self.group = ti.field(ti.i32, slots)
            self.new_group = ti.field(ti.i32, (n, capacity))
            self.group_partner = ti.field(ti.i32, (n_bodies, group_capacity))
            self.group_sum = ti.field(real, n_bodies * group_capacity)
            self.group_max = ti.field(real, n_bodies * group_capacity)
        self.rev_count = ti.field(ti.i32, n)                 # slots naming this disk
        self.rev = ti.field(ti.i32, (n, capacity))           # those slots, ascending
        self.new_rev_count = ti.field(ti.i32, n)
        self.cell_count = ti.field(ti.i32, ncell)
        self.cell_start = ti.field(ti.i32, ncell)
        self.cell_fill = ti.field(ti.i32, ncell)
        self.cell_of = ti.field(ti.i32, n)
        self.sorted_ids = ti.field(ti.i32, n)
        self.reference = ti.Vector.field(2, self.pos_real, n)   # positions at the last rebuild
        # 1: a row or reverse list over capacity, 2: group capacity, 3: slots
        self.overflow = ti.field(ti.i32, ())
        self.most = ti.field(ti.i32, ())                  # largest partner count seen
        self.most_groups = ti.field(ti.i32, ())           # largest partner body count seen
        self.needed = ti.field(ti.i32, ())                # pairs of the last build
        self._init_scale()

    @ti.kernel
    def _init_scale(self):
        if ti.static(self.with_scale):
            for s in self.scale:
                self.scale[s] = 1.0

    @ti.kernel
    def build(self, pos: ti.template(), radius: ti.template(), body: ti.template(),
              origin: ti.types.vector(2, float), skin: float, cell: ti.types.vector(3, float),
              used: ti.types.vector(2, ti.i32), shape: ti.template()):
        """Bin disks, find pairs closer than r_i + r_j + skin (and that the member shape
        `shape` lists, if it `tightens_list`: `shapes.py`), carry history. No commit.
        cell, used: the periodic cell (Lx, Ly, tilt) and its grid (`grid.py`; unused with walls)."""
        nx, ny = ti.static(self.cells)
        ti.loop_config(serialize=self.serial_light)
        for c in range(nx * ny):
            self.cell_count[c] = 0
            self.cell_fill[c] = 0
        ti.loop_config(serialize=self.serial_light)
        for i in range(self.n):
            cx, cy = self.grid.cell(self, pos[i], origin, cell, used)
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
            cx, cy = self.grid.cell(self, pos[i], origin, cell, used)
            m = 0
            for dx in ti.static(range(-1, 2)):
                for dy in ti.static(range(-1, 2)):
                    gx, gy = self.grid.neighbour(cx + dx, cy + dy, used)
                    if 0 <= gx < nx and 0 <= gy < ny:
                        c = gx * ny + gy
                        for s in range(self.cell_start[c], self.cell_start[c] + self.cell_count[c]):
                            j = self.sorted_ids[s]
                            other_body = True
                            if ti.static(self.clumped):
                                other_body = body[j] != body[i]
                            reach = radius[i] + radius[j] + skin
                            d, code = self.grid.separation(pos[j] - pos[i], cell)
                            if j > i and other_body and d.norm_sqr() < reach * reach:
                                if m < self.capacity:
                                    self.new_partner[i, m] = j
                                    self.grid.keep(self, i, m, code)
                                else:
                                    self.overflow[None] = 1
                                m += 1
            ti.atomic_max(self.most[None], m)
            m = ti.min(m, self.capacity)
            if ti.static(shape.tightens_list):   # the shape's own test, once per candidate
                k = 0
                for a in range(m):
                    j = self.new_partner[i, a]
                    d, _ = self.grid.separation(pos[j] - pos[i], cell)
                    if shape.lists(i, j, d):
                        self.new_partner[i, k] = j
                        self.grid.move(self, i, k, a)
                        k += 1
                m = k
            self.new_count[i] = m
            # sorted by partner index: a deterministic order for the force sums
            self.grid.sort(self, i, m)   # each partner's image travels with it
            # carry shear history (and stiffness scale) of pairs already listed
            for a in range(m):
                j = self.new_partner[i, a]
                ti.atomic_add(self.new_rev_count[j], 1)
                self.new_shear[i, a] = 0.0
                if ti.static(self.with_scale):
                    self.new_scale[i, a] = 1.0
                if ti.static(self.with_normal):
                    self.new_normal[i, a] = ti.Vector([0.0, 0.0])
                for b in range(self.start[i], self.start[i] + self.count[i]):
                    if self.partner[b] == j:
                        self.new_shear[i, a] = self.shear[b]
                        if ti.static(self.with_scale):
                            self.new_scale[i, a] = self.scale[b]
                        if ti.static(self.with_normal):
                            self.new_normal[i, a] = self.normal[b]
        ti.loop_config(serialize=self.serial_light)
        for i in range(self.n):   # the reverse lists must fit too
            ti.atomic_max(self.most[None], self.new_rev_count[i])
            if self.new_rev_count[i] > self.capacity:
                self.overflow[None] = 1
        ti.loop_config(serialize=True)
        for i in range(self.n):   # rows one after another, and they must fit the slots
            if i == 0:
                self.new_start[i] = 0
            else:
                self.new_start[i] = self.new_start[i - 1] + self.new_count[i - 1]
        self.needed[None] = self.new_start[self.n - 1] + self.new_count[self.n - 1]
        if self.needed[None] > self.slots and self.overflow[None] == 0:
            self.overflow[None] = 3

    @ti.kernel
    def build_reverse(self):
        """Reverse lists of the current pairs, each sorted (deterministic force sums)."""
        ti.loop_config(serialize=self.serial_light)
        for j in range(self.n):
            self.rev_count[j] = 0
        ti.loop_config(serialize=self.serial_light)
        for i in range(self.n):
            for s in range(self.start[i], self.start[i] + self.count[i]):
                j = self.partner[s]
                r = ti.atomic_add(self.rev_count[j], 1)
                if r < self.capacity:
                    self.rev[j, r] = s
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
                    self.new_group[i, a] = b * self.group_capacity + ti.min(slot, self.group_capacity - 1)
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
            self.start[i] = self.new_start[i]
            self.reference[i] = pos[i]
            for a in range(self.new_count[i]):
                s = self.new_start[i] + a
                self.partner[s] = self.new_partner[i, a]
                self.shear[s] = self.new_shear[i, a]
                if ti.static(self.with_scale):
                    self.scale[s] = self.new_scale[i, a]
                    self.group[s] = self.new_group[i, a]
                if ti.static(self.with_normal):
                    self.normal[s] = self.new_normal[i, a]
                self.grid.commit(self, s, i, a)

    def rows(self, values, fill=0):
        """A pair array (`partner`, `shear`, `scale`, `group` or `normal`) as NumPy rows
        (n, capacity[, 2]), `fill` past each row's count."""
        flat = values.to_numpy()
        count, start = self.count.to_numpy(), self.start.to_numpy()
        k = np.arange(self.capacity)
        used = k[None, :] < count[:, None]
        out = np.full((self.n, self.capacity) + flat.shape[1:], fill, flat.dtype)
        out[used] = flat[(start[:, None] + k[None, :])[used]]
        return out

    def state(self):
        """NumPy rows (count, partner, shear, scale or None, group or None, normal or
        None) of the current list, for growing or checkpoints."""
        scale = self.rows(self.scale, 1) if self.with_scale else None
        group = self.rows(self.group) if self.with_scale else None
        normal = self.rows(self.normal) if self.with_normal else None
        return (self.count.to_numpy(), self.rows(self.partner), self.rows(self.shear), scale,
                group, normal)

    def load(self, count, partner, shear, scale=None, group=None, normal=None):
        """Fill the current list from NumPy rows of at most `capacity` partners."""
        count = np.asarray(count, np.int32)
        if np.any(count > self.capacity) or count.sum() > self.slots:
            raise ValueError("pair list state does not fit the capacity")
        used = np.arange(partner.shape[1])[None, :] < count[:, None]
        dtype = np.float64 if self.real == ti.f64 else np.float32
        total = int(count.sum())

        def flat(rows, dt, fill=0):
            out = np.full(self.slots, fill, dt)
            out[:total] = rows[used]
            return out
        self.count.from_numpy(count)
        self.start.from_numpy((np.cumsum(count) - count).astype(np.int32))
        self.partner.from_numpy(flat(partner, np.int32))
        self.shear.from_numpy(flat(shear, dtype))
        if self.with_scale:
            self.scale.from_numpy(flat(scale, dtype, 1) if scale is not None
                                  else np.ones(self.slots, dtype))
            if group is not None:
                self.group.from_numpy(flat(group, np.int32))
        if self.with_normal:
            out = np.zeros((self.slots, 2), dtype)
            if normal is not None:
                out[:total] = normal[used]
            self.normal.from_numpy(out)
        self.overflow[None] = 0
        self.build_reverse()
        if self.overflow[None]:
            raise ValueError("pair list state: a disk is the partner of more pairs than the capacity")
