"""The DEM engine: the wiring of its parts, each a module with one contract
(docs/engine.md draws them).

- bodies (`bodies.py`: `Singles`, `Clumps`) and the members' shape (`shapes.py`);
- the force loop (`forces.py`) on the contact law (`contact_law.py`), Eq. 1
  (`stiffness.py`), the broadphase and pair list (`neighbors.py`);
- the boundary (`boundaries/`: `Walls`, `PeriodicCell`, one servo in `servo.Faces`);
- the integrator and the walls' affine compaction (`integrate.py`);
- the scheduler (`schedule.py`), the backend policy (`backend.py`), named kernel
  parameters (`params.py`), health checks (`health.py`), state (`state.py`) and the
  per-contact query (`contacts.py`).

Each part is an object chosen at construction and passed to the kernels as
`ti.template()`, so a scene compiles only the parts it installs; the engine shows the
fields its parts share under their public names (`x`, `v`, `wall_pos`, ...).

Precision. `numerics.precision` sets the type of everything but positions (velocities,
forces, masses, contact history, the contact arithmetic). Positions (body centres and
angles, members and their (cos, sin), walls, the Verlet and wall-candidate references)
are float64 in both: a float32 position in box coordinates resolves only ~1e-8 m, as
much as an overlap changes in a step. Every branch vector and gap is a difference of
float64 positions cast to the working type (`_rel`); the float32 force loop of disks and
clumps takes its lever arms from the float32 branch vectors (`forces.pair_arms`).
"""
import math
from dataclasses import replace

import numpy as np
import taichi as ti

from . import forces, health, periodic, runtime, schedule, shapes, state, stiffness
from .backend import Backend
from .bodies import Clumps, Singles
from .boundaries import BOUNDARIES, make_boundary
from .boundaries.cell import GridError
from .faces import LEFT, RIGHT, BOTTOM, TOP, WALL_NAMES, INWARD  # noqa: F401  (imported from here too)
from .health import InstabilityError
from .integrate import critical_time_step, verlet_half
from .neighbors import PairList
from .params import Parameters
from .scene import Material, Numerics, SceneError, validate


@ti.data_oriented
class Engine:
    """Bodies, member disks, a boundary and their contacts, advanced by `step`.

    box: (xmin, xmax, ymin, ymax) wall positions, m. Walls start fixed.
    boundary: "walls" (the paper's box) or "periodic" (a cell whose faces are at `box`).
    pair_capacity: initial partners per disk in the pair list (grown on overflow).
    backend: a `Backend` policy in place of `Backend.choose`'s (tests).
    """

    def __init__(self, assembly, box, material=Material(), numerics=Numerics(),
                 pair_capacity=12, allow_unstable_dt=False, boundary="walls", backend=None):
        validate(material, "material.")
        validate(numerics, "numerics.")
        if boundary not in BOUNDARIES:
            raise SceneError(f"protocol.boundary={boundary!r} must be one of {list(BOUNDARIES)}")
        self.boundary, self.periodic = boundary, boundary == "periodic"
        # the arch that runs ('cpu' for --arch gpu on a machine without one) sets the tuning
        self.arch = runtime.init(numerics.arch, numerics.precision, numerics.threads)
        self.real = runtime.real_type(numerics.precision)
        self.np_real = np.float64 if numerics.precision == "float64" else np.float32
        self.pos_real, self.np_pos = ti.f64, np.float64   # positions (module docstring)
        self.material, self.numerics, self.assembly = material, numerics, assembly
        self.clumped = assembly.clumped
        self.ellipses = assembly.semi_axes is not None
        self.nb, self.nd = assembly.n_bodies, assembly.n_disks
        self.skin = numerics.skin * float(assembly.disk_radius.min())   # Verlet skin, m
        self.backend = backend or Backend.choose(self.arch, numerics, self.nd)
        self.with_scale = self.clumped and numerics.update_every > 0
        self.damped = numerics.damping > 0
        box = tuple(float(b) for b in box)
        if not (box[1] > box[0] and box[3] > box[2]):
            raise SceneError(f"box={box} must have xmax > xmin and ymax > ymin")
        self.dt_critical = critical_time_step(assembly, material)
        dt = numerics.dt if numerics.dt is not None else numerics.safety * self.dt_critical
        if dt > self.dt_critical and not allow_unstable_dt:
            raise SceneError(f"numerics.dt={dt:.3e} s exceeds the critical time step "
                             f"sqrt(m_min/k_max)={self.dt_critical:.3e} s; lower it or use safety <= 1")
        self.dt_value = dt
        self.rmax = float(assembly.disk_radius.max())
        self.reach = 2 * self.rmax + self.skin

        self.bodies = (Clumps if self.clumped else Singles)(self)
        for name in self.bodies.FIELDS:   # the bodies' fields under the engine's names
            setattr(self, name, getattr(self.bodies, name))
        # the members' geometry, an interchangeable part (`shapes.py`)
        self.shape = (shapes.Ellipse if self.ellipses else shapes.Disk)(self)
        self.local_arms = numerics.precision == "float32" and self.shape.local_arms
        self.arm_real = self.real if self.local_arms else self.pos_real
        self.domain = make_boundary(boundary, self)   # the boundary part
        for name in ("pos", "vel", "servo", "target", "force", "stiffness", "shear"):
            if hasattr(self.domain, name):
                setattr(self, "wall_" + name, getattr(self.domain, name))
        if self.periodic:
            self.tilt = self.domain.tilt
        self.par = Parameters(self.real, self.np_real)
        self.moved = ti.field(ti.i32, ())   # a disk needs a rebuild
        self.stop = ti.field(ti.i32, ())    # a launch stopped for a rebuild
        self.done = ti.field(ti.i32, ())    # body updates a launch did
        self.health = ti.field(self.real, 2)   # [non-finite flag, largest overlap / radius]

        self.bodies.load(self, assembly)
        self.shape.load(assembly)
        self.shape.orient_all(self)
        self.wall_pos.from_numpy(np.array(box, self.np_pos))
        self.servo_alpha, self.max_wall_speed, self.approach_factor = 0.5, 0.05, 1.0
        self.affine_rate = 0.0     # isotropic compaction strain rate of the affine field, 1/s
        self.shear_rate = 0.0      # periodic cell: L_xy, 1/s
        self._affine_shrink = 0.0  # affine strain since the last rebuild
        self.fire, self.relaxing = None, False   # FIRE's part once asked for, and in use
        self._write_params()
        self.cycle, self.time, self.rebuilds = 0, 0.0, 0

        # cells at least 2 r_max + skin wide, and no more than about 4 per disk (sparse scenes)
        area = 1.5625 * (box[1] - box[0]) * (box[3] - box[2])
        self.cell_size = max(self.reach, math.sqrt(area / (4 * self.nd + 64)))
        self.grid_cells = (int(1.25 * (box[1] - box[0]) / self.cell_size) + 4,
                           int(1.25 * (box[3] - box[2]) / self.cell_size) + 4)
        if self.periodic:   # the grid of the cell's own coordinates, never more than this
            self.grid_cells = periodic.grid_cells((box[1] - box[0], box[3] - box[2]), 0.0,
                                                  self.cell_size, (10**9, 10**9))
        self.pairs = self._new_pairs(pair_capacity)
        self._pending = False   # pair forces not yet gathered into the bodies
        self.rebuild()
        # compiles, before any run, the kernels a run needs besides the launches: the
        # force pass of a rebuild inside a launch, the gather, the health check (a start
        # may overlap: it is judged from the first check of a run on)
        self._forces(self.pairs, self.frictional, 0.0)
        self._gather(self.pairs)
        health.measure(self, self.pairs)

    def _write_params(self):
        m, n = self.material, self.numerics
        self.par.write(kn=m.kn, kt=m.kt, mu=m.mu, wall_kn=m.wall_kn, wall_kt=m.wall_kt,
                       wall_mu=m.wall_mu, damping=n.damping, dt=self.dt_value,
                       thickness=m.thickness, servo_alpha=self.servo_alpha,
                       max_wall_speed=self.max_wall_speed, approach_factor=self.approach_factor,
                       affine_rate=self.affine_rate, verlet_half=self._verlet_half(),
                       shear_rate=self.shear_rate)

    def _verlet_half(self):
        """The Verlet criterion now (`integrate.verlet_half`), m."""
        return verlet_half(self.skin, self._affine_shrink, self.reach)

    @property
    def frictional(self):
        return self.material.mu > 0 or self.material.wall_mu > 0

    @property
    def dt(self):
        return self.dt_value

    # ---------------------------------------------------------------- control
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

    def set_relaxation(self, mode, dt_max=2.0):
        """'damped': local damping (numerics.damping) at the engine's time step; 'fire':
        FIRE (`fire.py`), no damping, its own time step from dt up to dt_max x dt.
        Either starts from the engine's time step; `time` counts cycles x dt."""
        if mode not in ("damped", "fire"):
            raise SceneError(f"protocol.relaxation={mode!r} must be 'damped' or 'fire'")
        if not 1.0 <= dt_max <= 10.0:
            raise SceneError(f"protocol.fire_dt_max={dt_max} must be in [1, 10] (x numerics.dt)")
        if mode == "fire" and self.fire is None:
            from .fire import Fire
            self.fire = Fire(self)
        self.relaxing = mode == "fire"
        if self.relaxing:
            self.fire.start(self.dt_value, dt_max * self.dt_value)
        self._write_params()

    def set_affine_compaction(self, rate):
        """Compact the whole box isotropically at strain rate `rate` (1/s, 0: off): body
        centres and walls drift with the affine field -rate (x - box centre) on top of
        their own motion, so a loose packing densifies everywhere at once instead of
        being swept up by the walls. The walls follow the field, not their servo."""
        self.affine_rate = float(rate)
        self._write_params()

    def set_cell_shear(self, rate):
        """Shear a periodic cell at rate L_xy (1/s): the images above and below move
        apart along x at rate * Ly (m/s), the grains with them."""
        if not self.periodic:
            raise SceneError("set_cell_shear needs protocol.boundary='periodic'")
        self.shear_rate = float(rate)
        self._write_params()

    # ------------------------------------------------------------- neighbours
    def _new_pairs(self, capacity, group_capacity=16, slots=None):
        """A pair list of `capacity` partners per disk and `slots` pairs in all (default
        half the capacity per disk: dense packings own about 2-3 pairs per disk)."""
        slots = slots or self.nd * max(capacity // 2, 1) + 64
        b = self.backend
        return PairList(self.nd, capacity, slots, self.real, self.cell_size, self.grid_cells,
                        self.with_scale, self.clumped, self.nb, group_capacity,
                        serial=(b.serial_light, b.serial_heavy), with_normal=self.shape.keeps_normal,
                        pos_real=self.pos_real, grid=self.domain.grid)

    def rebuild(self):
        """Rebuild the grid and pair list, growing the capacity on overflow."""
        self.finish_forces()    # pending pair forces live in the old list's slots
        try:
            origin, cell, used = self.domain.grid_frame(self)
        except GridError as err:
            raise InstabilityError(f"unstable run at cycle {self.cycle}, cause: cell: {err}")
        pos, body = self.bodies.disk_pos, self.body if self.clumped else self.radius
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
        self.domain.after_rebuild(self, self.pairs)
        self.rebuilds += 1
        if self._affine_shrink:
            self._affine_shrink = 0.0
            self._write_params()

    # ------------------------------------------------------------------ steps
    def step(self, n=1):
        """Advance `n` cycles (`schedule.py`). Forces, torques and wall sums are those
        of the final state."""
        schedule.step(self, n)

    def _launch(self, left):
        schedule.launch(self, left)

    def _forces(self, pl, friction, dt):
        forces.forces(self, pl, friction, dt)

    def _gather(self, pl):
        forces.gather(self, pl)

    def finish_forces(self):
        """Add the partner sides of the last pair forces to the bodies if still pending."""
        if self._pending:
            self._gather(self.pairs)
            self._pending = False

    def update_stiffness(self):
        """Apply the grain-level stiffness rule (paper Eq. 1) now."""
        if self.with_scale:
            stiffness.update(self, self.pairs)

    def check_health(self, max_overlap=0.5):
        """Raise InstabilityError on a non-finite state or an overlap beyond
        `max_overlap` of a grain's equivalent radius (`health.check`)."""
        health.check(self, max_overlap)

    def get_state(self):
        """A NumPy copy of everything that evolves: bodies, walls, contact history, clock."""
        return state.get_state(self)

    def set_state(self, s):
        """Restore a state from `get_state` (of an engine with the same bodies and disks)."""
        state.set_state(self, s)

    # ------------------------------------------ what the parts' kernels share
    @ti.func
    def _pos(self, i):
        """World position of member disk i (float64)."""
        return ti.static(self.bodies.disk_pos)[i]

    @ti.func
    def _rel(self, v):
        """A difference of positions (float64) in the working precision."""
        return ti.cast(v, self.real)

    @ti.func
    def _sign(self, a):
        return ti.cast(a > 0, self.real) - ti.cast(a < 0, self.real)

    @ti.func
    def _wall_gap(self, p, wall):
        """Signed distance (m) from the wall to point p, positive inside the box, in the
        working precision."""
        return self.domain.gap(self, p, wall)
