"""The DEM engine: rigid bodies (disks, clumps of member disks or exact ellipses) in a box
of four walls or in a periodic cell (`periodic.py`).

Time integration is the central-difference (leapfrog) scheme of PFC: velocities live at
half steps, `v += dt * (F + F_damp) / m; x += dt * v`, then contact forces at the new
positions. Local non-viscous damping `F_damp = -alpha |F| sign(v)` acts per degree of
freedom. A scene of disks compiles no clump code and allocates no clump fields
(`ti.static` branches on `clumped`). The members' geometry is a part of its own
(`shapes.py`: `Disk`, `Ellipse`), whose contact functions the loops call (`_pair_contact`,
`_wall_contact`, `shape.orient`), with no branch per shape here: an ellipse is one
"member disk" whose radius is its bounding circle's, the broadphase radius. A
frictionless phase compiles no shear history update (`friction` template argument). A
periodic cell compiles no wall contacts: its faces (`wall_pos`) carry the contacts' stress
instead (`_cell_sums`), pairs meet at the nearest image (`_image_shift`) and bodies move
with the faces' affine field (`_update_cell`); those methods are in `periodic_cell.py`.

Precision. `numerics.precision` sets the type of everything but positions: velocities,
forces, masses, contact history and the contact arithmetic. Positions (body centres and
angles, member disks and their (cos, sin), walls, the Verlet and wall-candidate
references) are float64 in both precisions: in box coordinates (|x| ~ 0.1 m) a float32
position resolves only ~1e-8 m, as much as an overlap changes in a step, and an angle
of ~1 rad only 1e-7 rad, more than a slowly turning clump turns in a step (lost, or
rounded by tens of per cent); the packing heats up and never settles. Every branch
vector and gap is a difference of float64 positions cast to the working type (`_rel`),
so a float32 contact law sees float32 numbers accurate to their own precision; in
float64 the casts are no-ops and the arithmetic is the one of a float64-only engine.
The float32 force loop of disks and clumps also takes its lever arms from the float32
branch vectors (`_pair_arms`, `local_arms`) instead of the float64 contact point: the
only float64 work per pair left is one subtraction (5 % below the speed of all-float32
positions, against 11-14 % with float64 arms; benchmarks/README.md).
"""
import math
from dataclasses import replace

import numpy as np
import taichi as ti

from . import periodic, runtime, shapes
from .contact_law import tangent, cross2, normal_force, tangential_force
from .faces import LEFT, RIGHT, BOTTOM, TOP, WALL_NAMES, INWARD  # noqa: F401  (imported from here too)
from .neighbors import PairList
from .periodic_cell import CELL_BLOCK, PeriodicCell
from .scene import Material, Numerics, SceneError, validate
from .sincos import sincos



# Taichi's CPU thread pool costs about 0.1 ms per parallel loop on the 2-core machine
# this was tuned on (waking the workers), more than a loop over a few thousand disks does:
# loops over fewer disks than these run serially (CPU only; measured in
# benchmarks/README.md). Light: a few flops per disk; heavy: the contact loops.
SERIAL_LIGHT, SERIAL_HEAVY = 20_000, 4_000
# Default cycles per `_cycles` launch for scenes of at least UNROLL_MIN_DISKS disks (one
# below) where some loop is parallel: each extra cycle is one more unrolled copy of the
# cycle's loops, faster (2,000 disks: 1 -> 2 cycles +12 %; 20,000: +4 %) but a longer
# first compile (0.5 -> 3.3 s; 4 cycles 10 s). Measured in benchmarks/README.md. Where
# every loop is serial, `_serial_cycles` loops over the cycles at run time instead.
CYCLES_PER_LAUNCH, UNROLL_MIN_DISKS = 2, 1_000
# The walls' affine compaction rebuilds before the Verlet criterion (`_verlet_half`) would
# fall below this many skins
COMPACTION_FLOOR = 0.25
# Blocks of the ordered wall force sums on a GPU (a fixed number: the same sums on any
# device); the CPU sums the wall candidates serially.
WALL_BLOCKS = 256
BOUNDARIES = ("walls", "periodic")


class InstabilityError(RuntimeError):
    """The run blew up (non-finite state, excessive overlap); the message names the cause."""


def critical_time_step(assembly, material):
    """sqrt(m / k) for the lightest body and the stiffest contact (translation and rotation), s."""
    k = max(material.kn, material.wall_kn)
    dt = math.sqrt(assembly.mass.min() / k)
    if assembly.semi_axes is not None:   # a normal force at the tip of the major axis
        A = assembly.semi_axes[:, 0]
        dt = min(dt, float(np.sqrt(assembly.inertia / (k * A**2)).min()))
    if assembly.clumped:
        b = assembly.disk_body
        arm = np.hypot(*assembly.disk_offset.T) + assembly.disk_radius
        reach = np.zeros(assembly.n_bodies)
        np.maximum.at(reach, b, arm)
        dt = min(dt, float(np.sqrt(assembly.inertia / (k * reach**2)).min()))
    return dt


@ti.data_oriented
class Engine(PeriodicCell):
    """Bodies, member disks, walls and their contacts, advanced by `step`.

    box: (xmin, xmax, ymin, ymax) wall positions, m. Walls start fixed.
    boundary: "walls" (the paper's box) or "periodic" (a cell whose faces are at `box`).
    pair_capacity: initial partners per disk in the pair list (grown on overflow).
    """

    def __init__(self, assembly, box, material=Material(), numerics=Numerics(),
                 pair_capacity=12, allow_unstable_dt=False, boundary="walls"):
        validate(material, "material.")
        validate(numerics, "numerics.")
        if boundary not in BOUNDARIES:
            raise SceneError(f"protocol.boundary={boundary!r} must be one of {list(BOUNDARIES)}")
        self.boundary = boundary
        self.periodic = boundary == "periodic"
        # the arch that runs ('cpu' for --arch gpu on a machine without one) sets the tuning
        self.arch = runtime.init(numerics.arch, numerics.precision, numerics.threads)
        self.real = real = runtime.real_type(numerics.precision)
        self.np_real = np.float64 if numerics.precision == "float64" else np.float32
        # positions are float64 at either precision (module docstring)
        self.pos_real = pos = ti.f64
        self.np_pos = np.float64
        self.material, self.numerics = material, numerics
        self.assembly = assembly
        self.clumped = assembly.clumped
        self.ellipses = assembly.semi_axes is not None
        nb, nd = assembly.n_bodies, assembly.n_disks
        self.nb, self.nd = nb, nd
        self.skin = numerics.skin * float(assembly.disk_radius.min())   # Verlet skin, m
        # the members' geometry, an interchangeable part (`shapes.py`)
        self.shape = (shapes.Ellipse if self.ellipses else shapes.Disk)(self)
        # float32 disks and clumps: the force loop's lever arms from float32 branch
        # vectors (`_pair_arms`); float64 and ellipses: from the float64 contact point
        self.local_arms = numerics.precision == "float32" and self.shape.local_arms
        self.arm_real = real if self.local_arms else pos
        self.with_scale = self.clumped and numerics.update_every > 0
        self.damped = numerics.damping > 0
        cpu = self.arch == "cpu"
        # numerics.serial_loops: every CPU loop serial (faster on one thread: a parallel
        # loop still hands its work to the pool's worker and waits for it; a serial loop
        # is compiled, and rounds, differently, so results then depend on the choice)
        everything = cpu and numerics.serial_loops
        self.serial_light = cpu and (nd < SERIAL_LIGHT or everything)
        self.serial_heavy = cpu and (nd < SERIAL_HEAVY or everything)
        self.cycles_per_launch = numerics.cycles_per_launch or \
            (CYCLES_PER_LAUNCH if nd >= UNROLL_MIN_DISKS else 1)
        # every loop serial and no fixed cycles per launch: one launch loops over cycles
        self.serial_cycles = self.serial_light and self.serial_heavy and \
            numerics.cycles_per_launch is None
        box = tuple(float(b) for b in box)
        if not (box[1] > box[0] and box[3] > box[2]):
            raise SceneError(f"box={box} must have xmax > xmin and ymax > ymin")

        self.dt_critical = critical_time_step(assembly, material)
        dt = numerics.dt if numerics.dt is not None else numerics.safety * self.dt_critical
        if dt > self.dt_critical and not allow_unstable_dt:
            raise SceneError(f"numerics.dt={dt:.3e} s exceeds the critical time step "
                             f"sqrt(m_min/k_max)={self.dt_critical:.3e} s; lower it or use safety <= 1")
        self.dt_value = dt

        # bodies
        self.x = ti.Vector.field(2, pos, nb)
        self.v = ti.Vector.field(2, real, nb)
        self.f = ti.Vector.field(2, real, nb)
        self.angle = ti.field(pos, nb)
        self.w = ti.field(real, nb)
        self.torque = ti.field(real, nb)
        self.mass = ti.field(real, nb)
        self.inertia = ti.field(real, nb)
        self.size = ti.field(real, nb)   # equivalent radius sqrt(area / pi), m
        # member disks
        self.radius = ti.field(real, nd)
        if self.clumped:
            self.body = ti.field(ti.i32, nd)
            self.offset = ti.Vector.field(2, real, nd)
            self.p = ti.Vector.field(2, pos, nd)
            self.body_start = ti.field(ti.i32, nb)
            self.body_count = ti.field(ti.i32, nb)
            self.rot = ti.Vector.field(2, pos, nb)       # (cos, sin) of the body angle
            self.disk_f = ti.Vector.field(2, real, nd)   # force on each member, N
            self.disk_t = ti.field(real, nd)             # its torque about the body centre, N m
        # walls
        self.wall_pos = ti.field(pos, 4)
        self.wall_vel = ti.field(real, 4)
        self.wall_servo = ti.field(ti.i32, 4)
        self.wall_target = ti.field(real, 4)
        self.wall_force = ti.field(real, 4)     # normal force of the grains on the wall, N
        self.wall_stiffness = ti.field(real, 4)  # sum of normal stiffness of its contacts, N/m
        self.wall_shear = ti.field(real, (nd, 4))
        # ordered wall sums: the disks that may touch a wall before the next rebuild
        # (candidates, ascending), each cycle's wall loads of each, summed in that order
        self.wall_ref = ti.field(pos, 4)         # wall positions when they were found
        self.cand_count = ti.field(ti.i32, ())
        self.cand = ti.field(ti.i32, nd + 1)    # ends with -1
        self.cand_slot = ti.field(ti.i32, nd)    # disk -> its candidate slot, or -1
        self.cand_fn = ti.Vector.field(4, real, nd)   # normal force on each wall, N
        self.cand_k = ti.Vector.field(4, real, nd)    # normal stiffness on each wall, N/m
        # blocks of the wall sums: one on CPU (a serial sum), WALL_BLOCKS on a GPU
        self.wall_blocks = 1 if cpu else WALL_BLOCKS
        self.block_fn = ti.Vector.field(4, real, self.wall_blocks)
        self.block_k = ti.Vector.field(4, real, self.wall_blocks)
        # a periodic cell on a CPU runs its force loop by blocks (`_cell_forces`)
        self.cell_by_block = cpu and self.periodic
        if self.periodic:
            self.tilt = ti.field(pos, ())             # x offset of the images above, m
            self.cell_rate = ti.Vector.field(3, real, ())   # L_xx, L_yy, L_xy of the cycle, 1/s
            self.cell_field = ti.Vector.field(7, pos, ())   # its affine field (`_affine_field`)
            # the cell when the Verlet references were taken (left, bottom face, Lx, Ly,
            # tilt; m): `_home_map` carries them with the cell since
            self.cell_home = ti.Vector.field(5, pos, ())
            # L dt summed since the last rebuild (xx, yy, xy), and the bound it sets on the
            # affine change of a pair's separation per unit separation, |xx| + |yy| + |xy|
            self.cell_strain_sum = ti.Vector.field(3, real, ())
            self.cell_strain = ti.field(real, ())
            # the cell sums from each disk's owned pairs, sum f_a l_a (xx, yy; N m) and
            # sum k_n (n_a l_a)^2 (xx, yy; N m), in a fixed order: by blocks of disks, then
            # over the blocks (`_cell_sums`). On a CPU the force loop runs by blocks of
            # CELL_BLOCK disks and sums as it goes; a GPU keeps each disk's share
            # (`cell_part`) and sums WALL_BLOCKS blocks of them
            self.cell_blocks = -(-nd // CELL_BLOCK) if cpu else WALL_BLOCKS
            self.block_cell = ti.Vector.field(4, real, self.cell_blocks)
            if not cpu:
                self.cell_part = ti.Vector.field(4, real, nd)
        if self.with_scale and not self.periodic:
            self.wall_scale = ti.field(real, (nd, 4))   # kN_disk / kN_wall (Eq. 1)
            self.wall_scale.fill(1.0)
            self.wall_group_sum = ti.field(real, (nb, 4))
            self.wall_group_max = ti.field(real, (nb, 4))
        # parameters read by kernels (0-D fields, so changing them compiles nothing)
        self.params = ti.field(real, 15)
        self.moved = ti.field(ti.i32, ())   # a disk needs a rebuild
        self.stop = ti.field(ti.i32, ())    # `_cycles` stopped for a rebuild
        self.done = ti.field(ti.i32, ())    # body updates `_cycles` did
        self.health = ti.field(real, 2)   # [non-finite flag, largest overlap / radius]

        self._load_assembly(assembly)
        self.wall_pos.from_numpy(np.array(box, self.np_pos))
        self.servo_alpha, self.max_wall_speed, self.approach_factor = 0.5, 0.05, 1.0
        self.affine_rate = 0.0     # isotropic compaction strain rate of the affine field, 1/s
        self.shear_rate = 0.0      # periodic cell: L_xy, 1/s
        self._affine_shrink = 0.0  # affine strain since the last rebuild
        rmax = float(assembly.disk_radius.max())
        self._reach = 2 * rmax + self.skin
        # a wall that moved this far since the candidates were found forces a rebuild
        self.wall_margin = 2 * rmax
        self._write_params()
        self.cycle = 0
        self.time = 0.0
        self.rebuilds = 0

        # cells at least 2 r_max + skin wide, and no more than about 4 per disk (sparse scenes)
        area = 1.5625 * (box[1] - box[0]) * (box[3] - box[2])
        cell = max(2 * rmax + self.skin, math.sqrt(area / (4 * nd + 64)))
        self._grid_cells = (int(1.25 * (box[1] - box[0]) / cell) + 4,
                            int(1.25 * (box[3] - box[2]) / cell) + 4)
        self._cell_size = cell
        if self.periodic:   # the grid of the cell's own coordinates, never more than this
            self._grid_cells = periodic.grid_cells((box[1] - box[0], box[3] - box[2]), 0.0,
                                                   cell, (10**9, 10**9))
        self.pairs = self._new_pairs(pair_capacity)
        self._pending = False   # pair forces not yet gathered into the bodies
        self.rebuild()
        # compiles, before any run, the kernels a run needs besides `_cycles`: the force
        # pass of a rebuild inside a launch, the gather, the health check (a start may
        # overlap: it is judged from the first check of a run on)
        self._forces(self.pairs, self.frictional, 0.0)
        self._gather(self.pairs)
        self._health(self.pairs)

    # ------------------------------------------------------------------ set-up
    def _load_assembly(self, a):
        r = self.np_real
        self.x.from_numpy(a.x.astype(self.np_pos))
        self.v.from_numpy(a.v.astype(r))
        self.angle.from_numpy(a.angle.astype(self.np_pos))
        self.w.from_numpy(a.w.astype(r))
        self.mass.from_numpy(a.mass.astype(r))
        self.inertia.from_numpy(a.inertia.astype(r))
        self.size.from_numpy(np.sqrt(a.area / np.pi).astype(r))
        self.radius.from_numpy(a.disk_radius.astype(r))
        if self.clumped:
            self.body.from_numpy(a.disk_body.astype(np.int32))
            self.offset.from_numpy(a.disk_offset.astype(r))
            counts = np.bincount(a.disk_body, minlength=a.n_bodies)
            self.body_count.from_numpy(counts.astype(np.int32))
            self.body_start.from_numpy((np.cumsum(counts) - counts).astype(np.int32))
            self._place_disks()
        self.shape.load(a)
        self.shape.orient_all(self)

    def _write_params(self):
        m, n = self.material, self.numerics
        values = [m.kn, m.kt, m.mu, m.wall_kn, m.wall_kt, m.wall_mu, n.damping, self.dt_value,
                  m.thickness, self.servo_alpha, self.max_wall_speed, self.approach_factor,
                  self.affine_rate, self._verlet_half(), self.shear_rate]
        self.params.from_numpy(np.array(values, self.np_real))

    def _verlet_half(self):
        """Displacement (m) since the last rebuild that triggers the next one: half the
        skin, less what the affine compaction has taken from it (pairs up to 2 r_max +
        skin apart came closer by shrink * distance; shrink counts the cycle about to
        run)."""
        return 0.5 * (self.skin - self._affine_shrink * self._reach)

    @property
    def frictional(self):
        return self.material.mu > 0 or self.material.wall_mu > 0

    @property
    def dt(self):
        return self.dt_value

    def set_friction(self, mu=None, wall_mu=None):
        """Change grain-grain and/or wall friction coefficients (e.g. after compaction)."""
        changes = {k: v for k, v in (("mu", mu), ("wall_mu", wall_mu)) if v is not None}
        self.material = replace(self.material, **changes)
        self._write_params()

    def set_wall_velocity(self, wall, velocity):
        """Move `wall` (LEFT, RIGHT, BOTTOM, TOP) at `velocity` m/s along +x or +y."""
        self.wall_servo[wall] = 0
        self.wall_vel[wall] = velocity

    def set_wall_servo(self, wall, stress, alpha=None, max_speed=None, approach_factor=None):
        """Servo `wall` to a compressive `stress` (Pa): PFC gain G = alpha L t / (sum k dt),
        speed capped at max_speed (m/s), times approach_factor while no grain touches it."""
        if alpha is not None:
            self.servo_alpha = alpha
        if max_speed is not None:
            self.max_wall_speed = max_speed
        if approach_factor is not None:
            self.approach_factor = approach_factor
        self._write_params()
        self.wall_servo[wall] = 1
        self.wall_target[wall] = stress

    def set_affine_compaction(self, rate):
        """Compact the whole box isotropically at strain rate `rate` (1/s, 0: off): body
        centres and walls drift with the affine field -rate (x - box centre) on top of
        their own motion, so a loose packing densifies everywhere at once instead of
        being swept up by the walls. The walls follow the field, not their servo."""
        self.affine_rate = float(rate)
        self._write_params()

    def _new_pairs(self, capacity, group_capacity=16, slots=None):
        """A pair list of `capacity` partners per disk and `slots` pairs in all (default
        half the capacity per disk: dense packings own about 2-3 pairs per disk)."""
        slots = slots or self.nd * max(capacity // 2, 1) + 64
        return PairList(self.nd, capacity, slots, self.real, self._cell_size, self._grid_cells,
                        self.with_scale, self.clumped, self.nb, group_capacity,
                        serial=(self.serial_light, self.serial_heavy), with_normal=self.shape.keeps_normal,
                        pos_real=self.pos_real, periodic=self.periodic)

    # ------------------------------------------------------------- neighbours
    @ti.func
    def _pos(self, i):
        """World position of member disk i (float64)."""
        return ti.static(self._disk_pos_field())[i]

    @ti.func
    def _rel(self, v):
        """A difference of positions (float64) in the working precision."""
        return ti.cast(v, self.real)

    @ti.func
    def _body_of(self, i):
        b = i
        if ti.static(self.clumped):
            b = self.body[i]
        return b

    def _walls(self):
        """Walls that grains touch: 4, or none in a periodic cell."""
        return 0 if self.periodic else 4

    def _disk_force_field(self):
        """Per-disk force sums (N): the body forces themselves for a scene of disks."""
        return self.disk_f if self.clumped else self.f

    def _disk_torque_field(self):
        """Per-disk torque sums about the body centre (N m)."""
        return self.disk_t if self.clumped else self.torque

    def _disk_pos_field(self):
        return self.p if self.clumped else self.x

    def _body_field(self):
        return self.body if self.clumped else self.radius  # unused when not clumped

    def rebuild(self):
        """Rebuild the grid and pair list, growing the capacity on overflow."""
        self.finish_forces()    # pending pair forces live in the old list's slots
        origin = ti.Vector([self.wall_pos[LEFT] - self._cell_size,
                            self.wall_pos[BOTTOM] - self._cell_size])
        cell, used = ti.Vector([0.0, 0.0, 0.0]), ti.Vector(list(self._grid_cells))
        if self.periodic:
            x0, x1, y0, y1 = (float(v) for v in self.wall_pos.to_numpy())
            size, tilt = (x1 - x0, y1 - y0), float(self.tilt[None])
            origin, cell = ti.Vector([x0, y0]), ti.Vector([size[0], size[1], tilt])
            try:
                used = ti.Vector(list(periodic.grid_cells(size, tilt, self._cell_size,
                                                          self._grid_cells)))
            except ValueError as err:
                raise InstabilityError(f"unstable run at cycle {self.cycle}, cause: cell: {err}")
            self.cell_strain[None] = 0.0
            self.cell_strain_sum[None] = ti.Vector([0.0, 0.0, 0.0])
            self._set_cell_home()
            self._wrap_bodies()
        pos, body = self._disk_pos_field(), self._body_field()
        while True:
            pl = self.pairs
            pl.build(pos, self.radius, body, origin, self.skin, cell, used, self.shape)
            if self.with_scale and not pl.overflow[None]:
                pl.build_groups(self.body, self.body_start, self.body_count)
            if not pl.overflow[None]:
                break
            old = pl.state()
            why = pl.overflow[None]
            capacity = max(pl.most[None] + 4, 2 * pl.capacity) if why == 1 else pl.capacity
            groups = max(pl.most_groups[None] + 4, pl.group_capacity)
            slots = int(1.25 * pl.needed[None]) + 64 if why == 3 else pl.slots
            self.pairs = self._new_pairs(capacity, groups, slots)
            self.pairs.load(*old)
        self.pairs.commit(pos)
        self.shape.commit(self)
        self._find_wall_candidates(self.pairs)
        self.rebuilds += 1
        if self._affine_shrink:
            self._affine_shrink = 0.0
            self._write_params()

    # ------------------------------------------------------------------ steps
    def step(self, n=1):
        """Advance `n` cycles. Forces, torques and wall sums are those of the final state.

        Each launch runs whole cycles (body update, stiffness update, contact forces):
        where every loop is serial (`serial_cycles`), as many as come before the next
        rebuild or health check (`_serial_cycles`), else `cycles_per_launch` of them where
        nothing needs Python in between, or one (`_cycles`). The gather of each cycle's
        pair forces is done by the next cycle's body update and by `finish_forces` at the
        end.
        """
        end = self.cycle + n
        while self.cycle < end:
            self._launch(min(end - self.cycle, 256 - self.cycle % 256))
            if self.cycle % 256 == 0:
                self.check_health()
        self.finish_forces()

    def _launch(self, left):
        """One launch of at most `left` cycles; rebuilds if a disk needs it, or if the
        walls' affine compaction left the Verlet criterion below COMPACTION_FLOOR skins (a
        cell's follows its strain itself)."""
        affine = self.affine_rate != 0
        compaction = affine and not self.periodic
        every, k = self.numerics.update_every, self.cycles_per_launch
        increment = self.affine_rate * self.dt_value   # a cycle's affine strain
        refresh = 0
        if self.serial_cycles:
            out = self._serial_cycles(self.pairs, self.frictional, affine, int(self._pending),
                                      self.cycle, left, self._affine_shrink, increment,
                                      self.skin, self._reach)
            (done, refresh), stopped = divmod(out // 2, 2), out % 2
            if compaction:
                for _ in range(done):   # the kernel's own sums
                    self._affine_shrink += increment
        else:
            if compaction:
                grown = self._affine_shrink > 0   # not right after a rebuild
                self._affine_shrink += increment
                if grown and self._verlet_half() < COMPACTION_FLOOR * self.skin:
                    self.rebuild()
                    self._affine_shrink = increment
                self.params[13] = self._verlet_half()
            if affine or left < k or (self.with_scale and
                                      (self.cycle + k) // every != self.cycle // every):
                k = 1
            stiffness = self.with_scale and (self.cycle + 1) % every == 0
            out = self._cycles(self.pairs, self.frictional, self._pending, affine, stiffness, k)
            done, stopped = divmod(out, 2)
        for _ in range(done):
            self.cycle += 1
            self.time += self.dt_value
        if stopped:   # the last body update needs a rebuild before its forces
            self._pending = False   # that update gathered the forces before it
            self.rebuild()
            if self.with_scale and self.cycle % every == 0:   # that cycle's Eq. 1 update
                self._update_stiffness(self.pairs)
            self._forces(self.pairs, self.frictional, self.dt_value)
        if done:
            self._pending = True
        if refresh:   # before the next cycle: the compaction took the skin to its floor
            self.rebuild()
        failure = self.shape.failure(self)
        if failure:
            raise InstabilityError(f"unstable run at cycle {self.cycle}, cause: {failure}")

    def finish_forces(self):
        """Add the partner sides of the last pair forces to the bodies if still pending."""
        if self._pending:
            self._gather(self.pairs)
            self._pending = False

    def update_stiffness(self):
        """Apply the grain-level stiffness rule (paper Eq. 1) now."""
        if self.with_scale:
            self._update_stiffness(self.pairs)

    @ti.func
    def _sign(self, a):
        return ti.cast(a > 0, self.real) - ti.cast(a < 0, self.real)

    @ti.kernel
    def _cycles(self, pl: ti.template(), friction: ti.template(), gather: ti.template(),
                affine: ti.template(), stiffness: ti.template(), n: ti.template()) -> ti.i32:
        """Up to `n` whole cycles in one launch (Taichi's CPU workers stay awake between
        its loops, and Python's launch cost is paid once): body update, the Eq. 1
        stiffness update if `stiffness` (n = 1), contact forces. gather: the first body
        update must add the partner sides of the last forces. Stops after a body update
        that needs a rebuild, before its forces. Returns 2 * (body updates done) + 1 if
        it stopped for a rebuild."""
        self.moved[None] = 0
        self.stop[None] = 0
        self.done[None] = 0
        for c in ti.static(range(n)):
            self._update_bodies(pl, affine, gather or c > 0)
            if ti.static(stiffness):
                self._stiffness_func(pl)
            self._contact_forces(pl, friction, self.params[7])
        return 2 * self.done[None] + self.stop[None]

    @ti.kernel
    def _serial_cycles(self, pl: ti.template(), friction: ti.template(), affine: ti.template(),
                       gather: ti.i32, first: ti.i32, n: ti.i32, shrink: ti.f64,
                       increment: ti.f64, skin: ti.f64, reach: ti.f64) -> ti.i32:
        """`_cycles` where every loop is serial: up to `n` cycles from cycle `first`, looped
        at run time (one copy of the cycle's code, any n), stopping after a body update
        that needs a rebuild or a contact the shape could not resolve (`failed`); the
        Eq. 1 update in the cycles that end on a multiple of `update_every`. gather (0/1):
        the first body update must add the partner sides of the last forces. The walls'
        affine compaction: `shrink`, the strain since the last rebuild, grows by
        `increment` a cycle and sets the Verlet criterion (`_verlet_half`, skin and reach
        in m); before a cycle that would leave it below COMPACTION_FLOOR skins, the launch
        stops for a rebuild (not right after one). Returns 4 * (body updates done) + 2 if
        it stopped before a cycle for that rebuild + 1 if after a body update (`_cycles`)."""
        self.moved[None] = 0
        self.stop[None] = 0
        self.done[None] = 0
        refresh = 0
        strain = shrink
        ti.loop_config(serialize=True)
        for c in range(n):
            if ti.static(affine and not self.periodic):
                grown = strain + increment
                if strain > 0 and 0.5 * (skin - grown * reach) < COMPACTION_FLOOR * skin:
                    refresh = 1
                    break
                strain = grown
                self.params[13] = 0.5 * (skin - strain * reach)
            self._update_bodies(pl, affine, gather or c > 0)
            if ti.static(self.with_scale):
                if (first + c + 1) % ti.static(self.numerics.update_every) == 0:
                    self._stiffness_func(pl)
            self._contact_forces(pl, friction, self.params[7])
            if self.stop[None] != 0 or self.shape.failed():
                break
        return 4 * self.done[None] + 2 * refresh + self.stop[None]

    @ti.func
    def _update_bodies(self, pl: ti.template(), affine: ti.template(), gather):
        """Leapfrog update of bodies and walls, unless `stop` is set; counts itself in
        `done` and sets `stop` if a disk moved far enough since the last rebuild (half
        the skin, less the affine shrink) to need one. gather: the body forces still
        lack their partner sides: add them first (a Python bool or a run-time value).
        Clumps place their members and check their displacement in the same body loop."""
        dt = self.params[7]
        alpha = self.params[6]
        rate = self.params[12]
        half = self.params[13]
        centre = 0.5 * ti.Vector([self.wall_pos[LEFT] + self.wall_pos[RIGHT],
                                  self.wall_pos[BOTTOM] + self.wall_pos[TOP]])
        field = ti.Vector.zero(self.pos_real, 7)
        home_map = ti.Vector.zero(self.pos_real, 5)
        if ti.static(self.periodic):   # the cycle's affine field, and the skin it leaves
            self._update_cell(affine, dt, rate, centre)
            field, home_map = self.cell_field[None], self._home_map()
            half -= 0.5 * self.cell_strain[None] * ti.static(self._reach)
        ti.loop_config(serialize=self.serial_light)
        for b in range(self.nb):
            if self.stop[None] == 0:
                force = self.f[b]
                torque = self.torque[b]
                if gather:
                    load = self._body_load(pl, b)
                    force = ti.Vector([load[0], load[1]])
                    torque = load[2]
                if ti.static(self.damped):
                    for d in ti.static(range(2)):
                        force[d] -= alpha * ti.abs(force[d]) * self._sign(self.v[b][d])
                    torque -= alpha * ti.abs(torque) * self._sign(self.w[b])
                self.v[b] += dt * force / self.mass[b]
                if ti.static(self.periodic):   # the fluctuation plus the faces' field
                    self.x[b] += dt * (self.v[b] + self._affine_velocity(self.x[b], field))
                else:
                    self.x[b] += dt * self.v[b]
                    if ti.static(affine):
                        self.x[b] -= dt * rate * (self.x[b] - centre)
                self.w[b] += dt * torque / self.inertia[b]
                self.angle[b] += dt * self.w[b]
                if ti.static(self.clumped):
                    sin_a, cos_a = sincos(self.angle[b])
                    self.rot[b] = ti.Vector([cos_a, sin_a])
                    for i in range(self.body_start[b], self.body_start[b] + self.body_count[b]):
                        self._place_disk(i)
                        self._check_moved(pl, i, affine, rate, centre, half, home_map)
                else:
                    self.shape.orient(self, b)
                    self._check_moved(pl, b, affine, rate, centre, half, home_map)
        if ti.static(not self.periodic):   # a cell's faces moved in `_update_cell`
            ti.loop_config(serialize=True)
            for wall in range(4):
                if self.stop[None] == 0:
                    self._set_wall_velocity(wall, affine, dt, rate, centre)
                    self.wall_pos[wall] += dt * self.wall_vel[wall]
                    if ti.static(affine):   # the candidates' references move with the field
                        mid = centre[0] if wall < BOTTOM else centre[1]
                        self.wall_ref[wall] -= dt * rate * (self.wall_ref[wall] - mid)
                    if ti.abs(self.wall_pos[wall] - self.wall_ref[wall]) > self.wall_margin:
                        self.moved[None] = 1
        if self.stop[None] == 0:
            self.done[None] += 1
            self.stop[None] = self.moved[None]

    @ti.func
    def _set_wall_velocity(self, wall, affine: ti.template(), dt, rate, centre):
        """This cycle's velocity of a servo wall (or face), or its affine compaction's."""
        if ti.static(affine):
            middle = centre[0] if wall < BOTTOM else centre[1]
            self.wall_vel[wall] = -rate * self._rel(self.wall_pos[wall] - middle)
        elif self.wall_servo[wall] == 1:
            self.wall_vel[wall] = self._servo_velocity(wall, dt)

    @ti.func
    def _check_moved(self, pl: ti.template(), i, affine: ti.template(), rate, centre, half,
                     home_map):
        """Flag a rebuild if disk i moved `half` (m) from its Verlet reference (moved with
        the affine field: in a periodic cell the reference is carried by the cell's
        deformation since the rebuild, `home_map`, and `half` is what the cell's strain
        leaves of half the skin)."""
        if ti.static(self.periodic):
            if (self._pos(i) - self._carried(pl.reference[i], home_map)).norm_sqr() > half * half:
                self.moved[None] = 1
        else:
            if ti.static(affine):
                pl.reference[i] -= self.params[7] * rate * (pl.reference[i] - centre)
            if (self._pos(i) - pl.reference[i]).norm_sqr() > half * half:
                self.moved[None] = 1

    @ti.func
    def _wall_length(self, wall):
        length = self._rel(self.wall_pos[TOP] - self.wall_pos[BOTTOM])
        if wall >= BOTTOM:
            length = self._rel(self.wall_pos[RIGHT] - self.wall_pos[LEFT])
        return length

    @ti.func
    def _servo_velocity(self, wall, dt):
        """PFC servo: inward speed G (target - stress), G = alpha L t / (sum k dt).

        The speed cap is max_wall_speed for the walls of the longer box side and scales
        with the box extent for the others, so a capped compaction keeps the box shape.
        """
        area = self._wall_length(wall) * self.params[8]
        error = self.wall_target[wall] - self.wall_force[wall] / area
        width = self._rel(self.wall_pos[RIGHT] - self.wall_pos[LEFT])
        height = self._rel(self.wall_pos[TOP] - self.wall_pos[BOTTOM])
        extent = height if wall >= BOTTOM else width
        vmax = self.params[10] * extent / ti.max(width, height)
        speed = vmax * self._sign(error)
        if self.wall_stiffness[wall] == 0:   # no grain touches the wall: approach faster
            vmax *= self.params[11]
            speed *= self.params[11]
        else:
            speed = self.params[9] * area * error / (self.wall_stiffness[wall] * dt)
        speed = ti.min(ti.max(speed, -vmax), vmax)
        inward = 1.0
        if wall == RIGHT or wall == TOP:
            inward = -1.0
        return inward * speed

    @ti.func
    def _place_disk(self, i):
        b = self.body[i]
        c, s = self.rot[b][0], self.rot[b][1]
        o = self.offset[i]
        self.p[i] = self.x[b] + ti.Vector([c * o[0] - s * o[1], s * o[0] + c * o[1]])

    @ti.kernel
    def _place_disks(self):
        for b in range(self.nb):
            sin_a, cos_a = sincos(self.angle[b])
            self.rot[b] = ti.Vector([cos_a, sin_a])
        for i in range(self.nd):
            self._place_disk(i)

    @ti.func
    def _surface_velocity(self, b, c, xb):
        """Velocity (m/s) of body b (centre, or its image's, at xb) at its material point c
        (a `_pair_arms` point), less the affine field at its centre (periodic cell)."""
        r = self._arm(c, xb)
        return self.v[b] + self.w[b] * ti.Vector([-r[1], r[0]])

    @ti.func
    def _arm(self, c, xb):
        """Lever arm (working precision) of a `_pair_arms` / `_wall_arm` contact point c
        about the body centre xb: c - xb, or c itself where c is that arm already."""
        arm = ti.cast(c, self.real)
        if ti.static(not self.local_arms):
            arm = self._rel(c - xb)
        return arm

    @ti.func
    def _wall_gap(self, p, wall):
        """Signed distance (m) from the wall to point p, positive inside the box, in the
        working precision."""
        gap = ti.cast(0.0, self.pos_real)
        if wall == LEFT:
            gap = p[0] - self.wall_pos[LEFT]
        elif wall == RIGHT:
            gap = self.wall_pos[RIGHT] - p[0]
        elif wall == BOTTOM:
            gap = p[1] - self.wall_pos[BOTTOM]
        else:
            gap = self.wall_pos[TOP] - p[1]
        return self._rel(gap)

    @ti.func
    def _pair_contact(self, i, j, start, shift):
        """The shape's `pair_contact` (`shapes.py`): overlap (m, <= 0: no contact), unit
        normal from i to j and contact point (float64) of members i and j, j moved by
        `shift` (its nearest image in a periodic cell, `_image_shift`); start: the
        pair's normal of the last step (`_last_normal`)."""
        return self.shape.pair_contact(self, i, j, start, shift)

    @ti.func
    def _last_normal(self, pl: ti.template(), s):
        """Pair slot s's n of the last step, where the shape keeps it: the unit normal of
        a contact, or the shape's memo for a pair apart (ellipses: a separating axis of
        length `ellipse.SEPARATED`); (0, 0) if none."""
        start = ti.Vector([0.0, 0.0])
        if ti.static(self.shape.keeps_normal):
            start = pl.normal[s]
        return start

    @ti.func
    def _wall_contact(self, i, wall: ti.template()):
        """The shape's `wall_contact`: overlap (m, <= 0: no contact) and contact point
        (float64) of member i with `wall`."""
        return self.shape.wall_contact(self, i, wall)

    @ti.func
    def _member_arm(self, i, b):
        """Member disk i's centre from its body b's (working precision; 0 for disks)."""
        arm = ti.Vector([0.0, 0.0])
        if ti.static(self.clumped):
            arm = self._rel(self.p[i] - self.x[b])
        return arm

    @ti.func
    def _pair_arms(self, i, j, bj, oi, start, shift):
        """`_pair_contact` for the force loop: overlap, normal and the contact point as
        seen from body i and from body j (bj), for `_arm`: the float64 point twice, or,
        with `local_arms` (float32 disks and clumps), its lever arms about the two body
        centres built from the float32 branch vector, no float64 arithmetic but that
        vector's. oi: disk i's `_member_arm`."""
        overlap = -1.0
        n = ti.Vector([1.0, 0.0])
        ai = ti.Vector.zero(self.arm_real, 2)
        aj = ti.Vector.zero(self.arm_real, 2)
        if ti.static(not self.local_arms):
            overlap, n, ai = self._pair_contact(i, j, start, shift)
            aj = ai
        else:
            d = ti.Vector([0.0, 0.0])
            overlap, n, d = self.shape.overlap(self, i, j, shift)
            if overlap > 0:
                arm = (self.radius[i] - 0.5 * overlap) * n   # contact point from disk i's centre
                ai = oi + arm
                aj = arm - d + self._member_arm(j, bj)
        return overlap, n, ai, aj

    @ti.func
    def _wall_arm(self, i, wall: ti.template(), oi):
        """`_wall_contact` for the force loop: overlap and the contact point for `_arm`,
        as in `_pair_arms`."""
        overlap = -1.0
        arm = ti.Vector.zero(self.arm_real, 2)
        if ti.static(not self.local_arms):
            overlap, arm = self._wall_contact(i, wall)
        else:
            overlap = self.radius[i] - self._wall_gap(self._pos(i), wall)
            arm = oi - (self.radius[i] - 0.5 * overlap) * ti.Vector(INWARD[wall])
        return overlap, arm

    @ti.kernel
    def _forces(self, pl: ti.template(), friction: ti.template(), dt: float):
        """Contact forces at the current positions; shear springs advance by `dt` (s).

        Two passes, no atomics on bodies: each disk sums its wall contacts and the pairs
        it owns (lower index) and stores what each pair puts on its partner; then each
        body gathers those from the reverse lists of its disks (pass 2, left to the next
        body update or `finish_forces`).
        """
        self.stop[None] = 0
        self._contact_forces(pl, friction, dt)

    @ti.func
    def _contact_forces(self, pl: ti.template(), friction: ti.template(), dt):
        """Pass 1 of `_forces` (nothing once `stop` is set)."""
        kn, kt, mu = self.params[0], self.params[1], self.params[2]
        wkn, wkt, wmu = self.params[3], self.params[4], self.params[5]
        cell = self._cell_geometry()
        if ti.static(self.cell_by_block):
            self._cell_forces(pl, friction, dt, kn, kt, mu, cell)
        else:
            ti.loop_config(serialize=self.serial_heavy)
            for i in range(self.nd):
                if self.stop[None] == 0:
                    part = self._disk_forces(pl, friction, dt, i, kn, kt, mu, wkn, wkt, wmu, cell)
                    if ti.static(self.periodic):
                        self.cell_part[i] = part
        if ti.static(self.periodic):
            self._cell_sums()
        else:
            self._wall_sums()

    @ti.func
    def _wall_sums(self):
        """wall_force, wall_stiffness: the candidates' wall loads summed in a fixed order
        (by block of candidates c = block + k * blocks, then over blocks; one block on
        CPU), the same on any number of threads. Nothing once `stop` is set."""
        nblk = ti.static(self.wall_blocks)
        if ti.static(nblk == 1):
            ti.loop_config(serialize=True)
            for _ in range(1):
                if self.stop[None] == 0:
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
                        self.wall_force[wall] = fs[wall]
                        self.wall_stiffness[wall] = ks[wall]
        else:
            for blk in range(nblk):
                if self.stop[None] == 0:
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
                if self.stop[None] == 0:
                    fs = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    ks = ti.Vector([0.0, 0.0, 0.0, 0.0])
                    for blk in range(nblk):
                        fs += self.block_fn[blk]
                        ks += self.block_k[blk]
                    for wall in ti.static(range(4)):
                        self.wall_force[wall] = fs[wall]
                        self.wall_stiffness[wall] = ks[wall]

    @ti.kernel
    def _find_wall_candidates(self, pl: ti.template()):
        """The disks that may touch a wall before the next rebuild, ascending: a disk
        stays within half the skin of its reference (else a rebuild) and a wall within
        `wall_margin` of `wall_ref` (else a rebuild), so a disk whose reference is farther
        than r + skin / 2 + wall_margin from every wall cannot touch one."""
        ti.loop_config(serialize=True)
        for wall in range(4):
            self.wall_ref[wall] = self.wall_pos[wall]
        ti.loop_config(serialize=self.serial_light)
        for i in range(self.nd):
            near = 0
            for wall in ti.static(range(4 if not self.periodic else 0)):   # a cell: none
                if self._wall_gap(pl.reference[i], wall) < \
                        self.radius[i] + 0.5 * self.skin + self.wall_margin:
                    near = 1
            self.cand_slot[i] = near
        self.cand_count[None] = 0
        ti.loop_config(serialize=True)
        for i in range(self.nd):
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

    @ti.func
    def _disk_forces(self, pl: ti.template(), friction: ti.template(), dt, i,
                     kn, kt, mu, wkn, wkt, wmu, cell):
        """Disk i's wall contacts and owned pairs: its own force and torque sums, and
        what each owned pair puts on its partner (cell: `_cell_geometry`). Returns the
        pairs' share of the cell sums (`_stress_part`; zero with walls)."""
        disk_f, disk_t = ti.static(self._disk_force_field(), self._disk_torque_field())
        bi = self._body_of(i)
        xi = self.x[bi]
        oi = ti.Vector([0.0, 0.0])
        if ti.static(self.local_arms):
            oi = self._member_arm(i, bi)
        fi = ti.Vector([0.0, 0.0])
        ti_ = 0.0
        part = ti.Vector([0.0, 0.0, 0.0, 0.0])   # periodic cell: its share of the cell sums
        for s in range(pl.start[i], pl.start[i] + pl.count[i]):
            j = pl.partner[s]
            bj = self._body_of(j)
            shift = self._image_shift(pl, s, cell)
            xj = self.x[bj] + shift
            overlap, n, ci, cj = self._pair_arms(i, j, bj, oi, self._last_normal(pl, s), shift)
            if ti.static(self.shape.keeps_normal):
                pl.normal[s] = n   # the shape's own memo where they do not touch
            force = ti.Vector([0.0, 0.0])
            torque_j = 0.0
            if overlap > 0:
                scale = 1.0
                if ti.static(self.with_scale):
                    scale = pl.scale[s]
                fn = normal_force(kn * scale, overlap)
                force = fn * n
                if ti.static(friction):
                    t = tangent(n)
                    dv = self._surface_velocity(bj, cj, xj) - self._surface_velocity(bi, ci, xi)
                    if ti.static(self.periodic):   # the affine field's part: L l
                        dv += self._affine_difference(self._rel(xj - xi), cell)
                    slip = dv.dot(t)
                    ft = tangential_force(pl.shear[s], kt * scale, slip, dt, fn, mu)
                    pl.shear[s] = ft
                    force += ft * t
                fi -= force
                ti_ -= cross2(self._arm(ci, xi), force)
                torque_j = cross2(self._arm(cj, xj), force)
                if ti.static(self.periodic):
                    part += self._stress_part(force, n, self._rel(xj - xi), kn * scale)
            elif ti.static(friction):
                pl.shear[s] = 0.0
            pl.pair_load[s] = ti.Vector([force[0], force[1], torque_j])
        if ti.static(not self.periodic):
            fi, ti_ = self._disk_wall_forces(friction, dt, i, bi, xi, oi, wkn, wkt, wmu, fi, ti_)
        disk_f[i] = fi
        disk_t[i] = ti_
        return part

    @ti.func
    def _disk_wall_forces(self, friction: ti.template(), dt, i, bi, xi, oi, wkn, wkt, wmu,
                          fi, ti_):
        """Disk i's wall contacts added, one by one, to its force (N) and torque (N m)
        sums fi, ti_ (returned), and its candidate slot's wall loads."""
        slot = self.cand_slot[i]
        if slot >= 0:   # only candidates can touch a wall (`_find_wall_candidates`)
            fns = ti.Vector([0.0, 0.0, 0.0, 0.0])
            ks = ti.Vector([0.0, 0.0, 0.0, 0.0])
            for wall in ti.static(range(4)):
                overlap, c = self._wall_arm(i, wall, oi)
                if overlap > 0:
                    n = ti.Vector(INWARD[wall])
                    scale = 1.0
                    if ti.static(self.with_scale):
                        scale = self.wall_scale[i, wall]
                    fn = normal_force(wkn * scale, overlap)
                    force = fn * n
                    if ti.static(friction):
                        t = tangent(n)
                        slip = self._surface_velocity(bi, c, xi).dot(t)
                        ft = tangential_force(self.wall_shear[i, wall], wkt * scale, slip, dt, fn, wmu)
                        self.wall_shear[i, wall] = ft
                        force += ft * t
                    fi += force
                    ti_ += cross2(self._arm(c, xi), force)
                    fns[wall] = fn
                    ks[wall] = wkn * scale
                elif ti.static(friction):
                    self.wall_shear[i, wall] = 0.0
            self.cand_fn[slot] = fns
            self.cand_k[slot] = ks
        return fi, ti_

    @ti.func
    def _body_load(self, pl: ti.template(), b):
        """Force (x, y) and torque on body b from its disks' gathered loads."""
        load = ti.Vector([0.0, 0.0, 0.0])
        if ti.static(self.clumped):
            for i in range(self.body_start[b], self.body_start[b] + self.body_count[b]):
                load += self._gathered(pl, i)
        else:
            load = self._gathered(pl, b)
        return load

    @ti.kernel
    def _gather(self, pl: ti.template()):
        """Pass 2: body forces and torques from their disks' sums and reverse lists."""
        ti.loop_config(serialize=self.serial_light)
        for b in range(self.nb):
            load = self._body_load(pl, b)
            self.f[b] = ti.Vector([load[0], load[1]])
            self.torque[b] = load[2]

    @ti.func
    def _gathered(self, pl: ti.template(), j):
        """Force (x, y) and torque on disk j: its own sums plus its reverse-list slots."""
        disk_f, disk_t = ti.static(self._disk_force_field(), self._disk_torque_field())
        load = ti.Vector([disk_f[j][0], disk_f[j][1], disk_t[j]])
        for r in range(pl.rev_count[j]):
            load += pl.pair_load[pl.rev[j, r]]
        return load

    @ti.func
    def _pair_overlap(self, pl: ti.template(), s, i, j):
        """Overlap (m) of pair slot s, member disks (or ellipses) i and j."""
        return self.shape.pair_overlap(self, i, j, self._image_shift(pl, s, self._cell_geometry()))

    @ti.kernel
    def _update_stiffness(self, pl: ti.template()):
        """Paper Eq. 1 now (see `_stiffness_func`)."""
        self.stop[None] = 0
        self._stiffness_func(pl)

    @ti.func
    def _stiffness_func(self, pl: ti.template()):
        """Paper Eq. 1: member stiffness scale u_max / sum(u) over each grain contact
        (grain-grain and grain-wall). Nothing once `stop` is set."""
        # by body: every pair of a grain contact is owned by a member of the lower body
        # (members are numbered body by body) and `build_groups` gives it that body's
        # group, so each body sums its own groups, in member and slot order: no atomics,
        # the same sums on any number of threads
        ti.loop_config(serialize=self.serial_heavy)
        for b in range(self.nb):
            if self.stop[None] == 0:
                for k in range(pl.group_capacity):
                    pl.group_sum[b * pl.group_capacity + k] = 0.0
                    pl.group_max[b * pl.group_capacity + k] = 0.0
                for wall in ti.static(range(self._walls())):
                    self.wall_group_sum[b, wall] = 0.0
                    self.wall_group_max[b, wall] = 0.0
                for i in range(self.body_start[b], self.body_start[b] + self.body_count[b]):
                    for s in range(pl.start[i], pl.start[i] + pl.count[i]):
                        u = self._pair_overlap(pl, s, i, pl.partner[s])
                        if u > 0:
                            g = pl.group[s]
                            pl.group_sum[g] += u
                            pl.group_max[g] = ti.max(pl.group_max[g], u)
                    for wall in ti.static(range(self._walls())):
                        u = self.radius[i] - self._wall_gap(self.p[i], wall)
                        if u > 0:
                            self.wall_group_sum[b, wall] += u
                            self.wall_group_max[b, wall] = ti.max(self.wall_group_max[b, wall], u)
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(self.nd):
            if self.stop[None] == 0:
                for s in range(pl.start[i], pl.start[i] + pl.count[i]):
                    if self._pair_overlap(pl, s, i, pl.partner[s]) > 0:
                        g = pl.group[s]
                        pl.scale[s] = pl.group_max[g] / pl.group_sum[g]
                for wall in ti.static(range(self._walls())):
                    if self.radius[i] > self._wall_gap(self.p[i], wall):
                        b = self.body[i]
                        self.wall_scale[i, wall] = self.wall_group_max[b, wall] / self.wall_group_sum[b, wall]

    # ---------------------------------------------------------------- health
    @ti.kernel
    def _health(self, pl: ti.template()):
        """health[0]: 1 if any state is non-finite; health[1]: largest overlap over the
        equivalent radius of the smaller grain."""
        self.health[0] = 0.0
        self.health[1] = 0.0
        ti.loop_config(serialize=self.serial_light)
        for b in range(self.nb):
            s = self.x[b].sum() + self.v[b].sum() + self.w[b] + self.angle[b]
            if s != s or ti.abs(s) > 1e30:
                self.health[0] = 1.0
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(self.nd):
            for s in range(pl.start[i], pl.start[i] + pl.count[i]):
                j = pl.partner[s]
                u = self._pair_overlap(pl, s, i, j)
                size = ti.min(self.size[self._body_of(i)], self.size[self._body_of(j)])
                ti.atomic_max(self.health[1], u / size)

    def check_health(self, max_overlap=0.5):
        """Raise InstabilityError if the state is non-finite or an overlap exceeds
        `max_overlap` of the equivalent radius of the smaller grain (not of the member
        disk: the tip members of a2 = 3 clumps are 0.085 R and at 400 kPa overlap by
        their whole radius, which is 0.09 R of the grain).

        The message names one cause, "cause: time step" (dt above the critical time
        step, which only `allow_unstable_dt` lets through), else "cause: non-finite
        state" (NaN or inf with a stable time step: a bad input state, two disks at the
        same centre), else "cause: overlap" (contacts too soft for the stress they
        carry, with the measured kN / (stress t))."""
        self._health(self.pairs)
        # the kernel's flag misses NaN (Taichi's fast math folds `s != s` away): the body
        # positions, where any NaN of the state arrives within two cycles, are summed here
        bad = self.health[0] or not math.isfinite(float(self.x.to_numpy().sum()))
        worst = self.health[1]
        if not (bad or not math.isfinite(worst) or worst > max_overlap):
            return
        symptom = "non-finite positions or velocities" if bad or not math.isfinite(worst) \
            else f"an overlap of {worst:.2f} of a grain radius"
        head = f"unstable run at cycle {self.cycle}"
        if self.dt_value > self.dt_critical:
            raise InstabilityError(
                f"{head}, cause: time step. dt={self.dt_value:.3e} s is "
                f"{self.dt_value / self.dt_critical:.2f} times the critical time step "
                f"sqrt(m_min/k_max)={self.dt_critical:.3e} s ({symptom}). Lower numerics.dt "
                f"or use numerics.safety <= 1.")
        if bad or not math.isfinite(worst):
            raise InstabilityError(
                f"{head}, cause: non-finite state: {symptom} with dt "
                f"{self.dt_value / self.dt_critical:.2f} of its critical value. Look for NaN "
                f"or inf in the state given to the engine, or two disks with the same "
                f"centre (no contact normal).")
        length = np.array([self.wall_pos[TOP] - self.wall_pos[BOTTOM]] * 2 +
                          [self.wall_pos[RIGHT] - self.wall_pos[LEFT]] * 2)
        measured = self.wall_force.to_numpy() / (length * self.material.thickness)
        servo = self.wall_servo.to_numpy() == 1
        stress = float(max(self.wall_target.to_numpy()[servo].max(initial=0.0),
                           measured.max(initial=0.0)))
        ratio = f"{self.material.kn / (stress * self.material.thickness):.3g}" if stress > 0 \
            else "unknown (no wall stress)"
        raise InstabilityError(
            f"{head}, cause: overlap: {symptom} (limit {max_overlap}). The contacts are too "
            f"soft for the stress they carry: kN / (stress t) = {ratio} (the paper's 150 "
            f"gives overlaps of about 1 % of a radius). Raise material.kn or lower the "
            f"confining stress; a servo that overshoots (lower protocol.max_wall_speed) "
            f"gives the same symptom.")

    # ------------------------------------------------------------ state copy
    _STATE_FIELDS = ("x", "v", "f", "angle", "w", "torque", "wall_pos", "wall_vel", "wall_servo",
                     "wall_target", "wall_force", "wall_stiffness", "wall_shear")

    def get_state(self):
        """A NumPy copy of everything that evolves: bodies, walls, contact history, clock."""
        state = {name: getattr(self, name).to_numpy() for name in self._STATE_FIELDS}
        if self.with_scale and not self.periodic:
            state["wall_scale"] = self.wall_scale.to_numpy()
        if self.periodic:   # tilt (m), shear rate L_xy (1/s), the strain since the last rebuild
            self._rebase_references(self.pairs)   # the references of now, as with walls
            self._set_cell_home()
            state["cell"] = np.array([self.tilt[None], self.shear_rate, self.cell_strain[None],
                                      *self.cell_strain_sum[None]])
        count, partner, shear, scale, group, normal = self.pairs.state()
        state.update(pair_count=count, pair_partner=partner, pair_shear=shear,
                     pair_reference=self.pairs.reference.to_numpy())
        if normal is not None:
            state["pair_normal"] = normal
        state.update(self.shape.get_state())
        if scale is not None:
            state["pair_scale"] = scale
            state["pair_group"] = group
            state["group_capacity"] = np.array(self.pairs.group_capacity)
        state.update(cycle=np.array(self.cycle), time=np.array(self.time),
                     mu=np.array(self.material.mu), wall_mu=np.array(self.material.wall_mu),
                     servo=np.array([self.servo_alpha, self.max_wall_speed, self.approach_factor]),
                     affine=np.array([self.affine_rate, self._affine_shrink]))
        return state

    def set_state(self, state):
        """Restore a state from `get_state` (of an engine with the same bodies and disks)."""
        if state["x"].shape[0] != self.nb or state["wall_shear"].shape[0] != self.nd:
            raise ValueError("state was taken from an engine with other bodies or disks")
        for name in self._STATE_FIELDS:
            getattr(self, name).from_numpy(state[name])
        if self.with_scale and not self.periodic and "wall_scale" in state:
            self.wall_scale.from_numpy(state["wall_scale"])
        if self.periodic:
            tilt, self.shear_rate, strain, *strain_sum = (float(v) for v in state["cell"])
            self.tilt[None], self.cell_strain[None] = tilt, strain
            self.cell_strain_sum[None] = strain_sum
        if self.clumped:
            self._place_disks()
        self.shape.orient_all(self)
        capacity = state["pair_partner"].shape[1]
        groups = int(state.get("group_capacity", self.pairs.group_capacity))
        pairs = int(np.sum(state["pair_count"]))
        if (capacity, groups) != (self.pairs.capacity, self.pairs.group_capacity) or \
                pairs > self.pairs.slots:
            self.pairs = self._new_pairs(capacity, groups, max(self.pairs.slots, pairs + 64))
        self.pairs.load(state["pair_count"], state["pair_partner"], state["pair_shear"],
                        state.get("pair_scale"), state.get("pair_group"), state.get("pair_normal"))
        self.pairs.reference.from_numpy(state["pair_reference"])
        self.shape.set_state(self, state)
        if self.periodic:   # references of the cell now
            self._set_cell_home()
            self._find_images(self.pairs)
        self._find_wall_candidates(self.pairs)
        self.cycle, self.time = int(state["cycle"]), float(state["time"])
        self.servo_alpha, self.max_wall_speed, self.approach_factor = (float(v) for v in state["servo"])
        self.affine_rate, self._affine_shrink = (float(v) for v in state.get("affine", (0.0, 0.0)))
        self.set_friction(mu=float(state["mu"]), wall_mu=float(state["wall_mu"]))
