"""A box of four walls (`protocol.boundary = "walls"`, the paper's).

Grains touch the walls (`contacts = 4`): each member disk's wall contacts are found in
the force loop (`disk_contacts`) among the candidates, the disks that may touch a wall
before the next rebuild, and their loads are summed in a fixed order (`sums`: by block of
candidates, then over blocks; one block on a CPU), the same on any number of threads.
The walls move at the end of each body update (`end_cycle`), by their velocity or their
servo; the walls' affine compaction drifts bodies, Verlet references and walls with the
field -rate (x - box centre). Eq. 1 counts wall contacts (`scale`, `group_sum`,
`group_max`). The faces' fields and servo: `servo.Faces`.
"""
import taichi as ti

from ..contact_law import tangent, cross2, normal_force, tangential_force
from ..faces import LEFT, BOTTOM, INWARD
from ..forces import arm, disk_forces, surface_velocity, wall_arm
from ..grid import BoxGrid
from .servo import Faces


@ti.data_oriented
class Walls(Faces):
    """Four walls, their contacts' shear history and the wall candidates."""
    contacts = 4

    def __init__(self, e):
        super().__init__(e)
        self.grid = BoxGrid()   # the pair list's grid topology
        nd, real = e.nd, e.real
        self.shear = ti.field(real, (nd, 4))
        # ordered wall sums: the disks that may touch a wall before the next rebuild
        # (candidates, ascending), each cycle's wall loads of each, summed in that order
        self.ref = ti.field(e.pos_real, 4)        # wall positions when they were found
        self.cand_count = ti.field(ti.i32, ())
        self.cand = ti.field(ti.i32, nd + 1)      # ends with -1
        self.cand_slot = ti.field(ti.i32, nd)     # disk -> its candidate slot, or -1
        self.cand_fn = ti.Vector.field(4, real, nd)   # normal force on each wall, N
        self.cand_k = ti.Vector.field(4, real, nd)    # normal stiffness on each wall, N/m
        self.blocks = e.backend.wall_blocks
        self.block_fn = ti.Vector.field(4, real, self.blocks)
        self.block_k = ti.Vector.field(4, real, self.blocks)
        if e.with_scale:
            self.scale = ti.field(real, (nd, 4))   # kN_disk / kN_wall (Eq. 1)
            self.scale.fill(1.0)
            self.group_sum = ti.field(real, (e.nb, 4))
            self.group_max = ti.field(real, (e.nb, 4))
        # a wall that moved this far since the candidates were found forces a rebuild
        self.margin = 2 * e.rmax

    # ---------------------------------------------------------------- rebuilds
    def grid_frame(self, e):
        """The pair list's grid origin, cell (none) and cells used."""
        origin = ti.Vector([self.pos[LEFT] - e.cell_size, self.pos[BOTTOM] - e.cell_size])
        return origin, ti.Vector([0.0, 0.0, 0.0]), ti.Vector(list(e.grid_cells))

    def after_rebuild(self, e, pl):
        self.find_candidates(e, pl)

    @ti.kernel
    def find_candidates(self, e: ti.template(), pl: ti.template()):
        """The disks that may touch a wall before the next rebuild, ascending: a disk
        stays within half the skin of its reference (else a rebuild) and a wall within
        `margin` of `ref` (else a rebuild), so a disk whose reference is farther than
        r + skin / 2 + margin from every wall cannot touch one."""
        ti.loop_config(serialize=True)
        for wall in range(4):
            self.ref[wall] = self.pos[wall]
        ti.loop_config(serialize=e.backend.serial_light)
        for i in range(e.nd):
            near = 0
            for wall in ti.static(range(4)):
                if self.gap(e, pl.reference[i], wall) < \
                        e.radius[i] + 0.5 * e.skin + self.margin:
                    near = 1
            self.cand_slot[i] = near
        self.cand_count[None] = 0
        ti.loop_config(serialize=True)
        for i in range(e.nd):
            if self.cand_slot[i] == 1:
                c = self.cand_count[None]
                self.cand[c] = i
                self.cand_slot[i] = c
                self.cand_fn[c] = ti.Vector([0.0, 0.0, 0.0, 0.0])
                self.cand_k[c] = ti.Vector([0.0, 0.0, 0.0, 0.0])
                self.cand_count[None] = c + 1
            else:
                self.cand_slot[i] = -1
        self.cand[self.cand_count[None]] = -1

    # ------------------------------------------------------------------ cycles
    @ti.func
    def begin_cycle(self, e: ti.template(), affine: ti.template(), dt, rate, centre, half):
        """Nothing before the bodies move: no affine field, all of `half` left."""
        return ti.Vector.zero(e.pos_real, 7), ti.Vector.zero(e.pos_real, 5), half

    @ti.func
    def move(self, e: ti.template(), b, affine: ti.template(), dt, rate, centre, field):
        """Body b's centre by its velocity, and the affine compaction's field."""
        e.x[b] += dt * e.v[b]
        if ti.static(affine):
            e.x[b] -= dt * rate * (e.x[b] - centre)

    @ti.func
    def check_moved(self, e: ti.template(), pl: ti.template(), i, affine: ti.template(), rate,
                    centre, half, home_map):
        """Flag a rebuild if disk i moved `half` (m) from its Verlet reference (moved
        with the affine field)."""
        if ti.static(affine):
            pl.reference[i] -= e.par.dt[None] * rate * (pl.reference[i] - centre)
        if (e._pos(i) - pl.reference[i]).norm_sqr() > half * half:
            e.moved[None] = 1

    @ti.func
    def end_cycle(self, e: ti.template(), affine: ti.template(), dt, rate, centre):
        """The walls move; one farther than `margin` from its candidates' reference flags
        a rebuild."""
        ti.loop_config(serialize=True)
        for wall in range(4):
            if e.stop[None] == 0:
                self.set_velocity(e, wall, affine, dt, rate, centre)
                self.pos[wall] += dt * self.vel[wall]
                if ti.static(affine):   # the candidates' references move with the field
                    mid = centre[0] if wall < BOTTOM else centre[1]
                    self.ref[wall] -= dt * rate * (self.ref[wall] - mid)
                if ti.abs(self.pos[wall] - self.ref[wall]) > self.margin:
                    e.moved[None] = 1

    # ------------------------------------------------------------------ forces
    @ti.func
    def geometry(self, e: ti.template()):
        """No cell: zeros."""
        return ti.Vector.zero(e.pos_real, 6)

    @ti.func
    def image_shift(self, e: ti.template(), pl: ti.template(), s, cell):
        """Partners are where they are: zero."""
        return ti.Vector.zero(e.pos_real, 2)

    @ti.func
    def relative_velocity(self, e: ti.template(), dv, l, cell):
        return dv

    @ti.func
    def pair_share(self, e: ti.template(), part, force, n, l, k):
        return part

    @ti.func
    def force_loop(self, e: ti.template(), pl: ti.template(), friction: ti.template(), dt,
                   kn, kt, mu, wkn, wkt, wmu, cell):
        """Every disk's contacts (`forces.disk_forces`), then the ordered wall sums."""
        ti.loop_config(serialize=e.backend.serial_heavy)
        for i in range(e.nd):
            if e.stop[None] == 0:
                disk_forces(e, pl, friction, dt, i, kn, kt, mu, wkn, wkt, wmu, cell)
        self.sums(e)

    @ti.func
    def disk_contacts(self, e: ti.template(), friction: ti.template(), dt, i, bi, xi, oi,
                      wkn, wkt, wmu, fi, ti_):
        """Disk i's wall contacts added, one by one, to its force (N) and torque (N m)
        sums fi, ti_ (returned), and its candidate slot's wall loads."""
        slot = self.cand_slot[i]
        if slot >= 0:   # only candidates can touch a wall (`find_candidates`)
            fns = ti.Vector([0.0, 0.0, 0.0, 0.0])
            ks = ti.Vector([0.0, 0.0, 0.0, 0.0])
            for wall in ti.static(range(4)):
                overlap, c = wall_arm(e, i, wall, oi)
                if overlap > 0:
                    n = ti.Vector(INWARD[wall])
                    scale = 1.0
                    if ti.static(e.with_scale):
                        scale = self.scale[i, wall]
                    fn = normal_force(wkn * scale, overlap)
                    force = fn * n
                    if ti.static(friction):
                        t = tangent(n)
                        slip = surface_velocity(e, bi, c, xi).dot(t)
                        ft = tangential_force(self.shear[i, wall], wkt * scale, slip, dt, fn, wmu)
                        self.shear[i, wall] = ft
                        force += ft * t
                    fi += force
                    ti_ += cross2(arm(e, c, xi), force)
                    fns[wall] = fn
                    ks[wall] = wkn * scale
                elif ti.static(friction):
                    self.shear[i, wall] = 0.0
            self.cand_fn[slot] = fns
            self.cand_k[slot] = ks
        return fi, ti_

    @ti.func
    def sums(self, e: ti.template()):
        """force, stiffness: the candidates' wall loads summed in a fixed order (by block
        of candidates c = block + k * blocks, then over blocks; one block: serial).
        Nothing once `stop` is set."""
        nblk = ti.static(self.blocks)
        if ti.static(nblk == 1):
            ti.loop_config(serialize=True)
            for _ in range(1):
                if e.stop[None] == 0:
                    fs = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    ks = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    # up to the -1 that ends the list: a loop of unknown length, which the
                    # compiler does not vectorize, i.e. reorder (fast math), so the sums
                    # are those, bit for bit, of the serial atomic adds they replace
                    c = 0
                    while self.cand[c] >= 0:
                        fs += self.cand_fn[c]
                        ks += self.cand_k[c]
                        c += 1
                    for wall in ti.static(range(4)):
                        self.force[wall] = fs[wall]
                        self.stiffness[wall] = ks[wall]
        else:
            for blk in range(nblk):
                if e.stop[None] == 0:
                    fs = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    ks = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    for k in range((self.cand_count[None] - blk + nblk - 1) // nblk):
                        c = blk + k * nblk
                        fs += self.cand_fn[c]
                        ks += self.cand_k[c]
                    self.block_fn[blk] = fs
                    self.block_k[blk] = ks
            ti.loop_config(serialize=True)
            for _ in range(1):
                if e.stop[None] == 0:
                    fs = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    ks = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    for blk in range(nblk):
                        fs += self.block_fn[blk]
                        ks += self.block_k[blk]
                    for wall in ti.static(range(4)):
                        self.force[wall] = fs[wall]
                        self.stiffness[wall] = ks[wall]

    # ------------------------------------------------------------------- state
    def get_state(self, e):
        state = {"wall_" + name: getattr(self, name).to_numpy() for name in Faces.FIELDS}
        state["wall_shear"] = self.shear.to_numpy()
        if e.with_scale:
            state["wall_scale"] = self.scale.to_numpy()
        return state

    def set_state(self, e, state):
        for name in Faces.FIELDS + ("shear",):
            getattr(self, name).from_numpy(state["wall_" + name])
        if e.with_scale and "wall_scale" in state:
            self.scale.from_numpy(state["wall_scale"])

    def after_load(self, e, pl):
        self.find_candidates(e, pl)

