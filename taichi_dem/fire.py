"""FIRE relaxation (Bitzek et al., PRL 97, 170201, 2006; the parameters of FIRE 2.0,
Guenole et al., Comput. Mater. Sci. 175, 109584, 2020) in place of local damping: the
frictionless preparation's phases as a minimisation of the elastic energy, the servo
faces following the stress as they do under damping.

Each cycle, before the bodies move, from the loads of the last force pass:
- the power P = sum F.v + T w over the bodies;
- P >= 0: after N_DELAY such cycles in a row the time step grows by F_INC (to at most
  `dt_max`) and the mixing alpha shrinks by F_ALPHA; the velocities turn towards the
  loads, v -> (1 - alpha) v + alpha |v| F / |F| (and w with |w| T / |T|), the norms
  taken over all bodies;
- P < 0: every velocity is zeroed, the time step falls by F_DEC (to at least DT_MIN of
  the engine's) and alpha starts again at ALPHA_START.
Then the leapfrog step without damping at FIRE's time step (`par.dt`), which the walls'
affine compaction holds fixed (its Verlet criterion counts the engine's time step).

The sums run over a fixed number of blocks (bodies b = block + k x blocks, then over the
blocks), so they are the same on any number of threads.
"""
import taichi as ti

from .backend import GPU_BLOCKS

N_DELAY = 20        # cycles of P >= 0 before the time step grows
F_INC = 1.1         # time step growth factor
F_DEC = 0.5         # time step cut at P < 0
ALPHA_START = 0.25  # mixing after a reset
F_ALPHA = 0.99      # mixing decay while P >= 0
DT_MIN = 0.02       # smallest time step, fraction of the engine's
CPU_BLOCKS = 64


@ti.data_oriented
class Fire:
    """FIRE's state (time step, mixing, cycles of P >= 0) and its per-cycle sums."""

    def __init__(self, e):
        real = e.real
        self.dt = ti.field(real, ())
        self.alpha = ti.field(real, ())
        self.positive = ti.field(ti.i32, ())      # cycles in a row with P >= 0
        self.resets = ti.field(ti.i32, ())        # cycles with P < 0 since `start`
        self.mix = ti.Vector.field(3, real, ())   # this cycle: keep, towards F, towards T
        self.dt_max = ti.field(real, ())
        self.dt_min = ti.field(real, ())
        self.blocks = 1 if e.backend.serial_light else (CPU_BLOCKS if e.arch == "cpu" else GPU_BLOCKS)
        self.sums = ti.Vector.field(5, real, self.blocks)   # P, |v|^2, |F|^2, |w|^2, |T|^2

    def start(self, dt, dt_max):
        """A new relaxation: time step dt (s), growing to at most dt_max (s)."""
        self.dt[None] = dt
        self.dt_max[None] = dt_max
        self.dt_min[None] = DT_MIN * dt
        self.alpha[None] = ALPHA_START
        self.positive[None] = 0
        self.resets[None] = 0
        self.mix[None] = [1.0, 0.0, 0.0]

    @ti.func
    def loads(self, e: ti.template(), pl: ti.template(), gather):
        """The bodies' loads into f and torque (gathered first if `gather`), and this
        cycle's power and norms into `sums` (by blocks)."""
        nblk = ti.static(self.blocks)
        ti.loop_config(serialize=nblk == 1)
        for blk in range(nblk):
            if e.stop[None] == 0:
                s = ti.Vector.zero(e.real, 5)
                for k in range((e.nb - blk + nblk - 1) // nblk):
                    b = blk + k * nblk
                    if gather:
                        load = e.bodies.body_load(e, pl, b)
                        e.f[b] = ti.Vector([load[0], load[1]])
                        e.torque[b] = load[2]
                    f, t, v, w = e.f[b], e.torque[b], e.v[b], e.w[b]
                    s += ti.Vector([f.dot(v) + t * w, v.norm_sqr(), f.norm_sqr(), w * w, t * t])
                self.sums[blk] = s

    @ti.func
    def adapt(self, e: ti.template(), grow: ti.template()):
        """FIRE's decision for this cycle from `sums`: the mixing (`mix`) and the time
        step into `par.dt` (held unless `grow`)."""
        ti.loop_config(serialize=True)
        for _ in range(1):
            if e.stop[None] == 0:
                s = ti.Vector.zero(e.real, 5)
                for blk in range(ti.static(self.blocks)):
                    s += self.sums[blk]
                dt, alpha = self.dt[None], self.alpha[None]
                if s[0] >= 0:   # no load (P = 0, nothing touches) is not uphill
                    self.positive[None] += 1
                    if self.positive[None] > N_DELAY and ti.static(grow):
                        dt = ti.min(dt * F_INC, self.dt_max[None])
                        alpha *= F_ALPHA
                    towards_f = alpha * ti.sqrt(s[1] / ti.max(s[2], 1e-30))
                    towards_t = alpha * ti.sqrt(s[3] / ti.max(s[4], 1e-30))
                    self.mix[None] = ti.Vector([1.0 - alpha, towards_f, towards_t])
                else:
                    self.positive[None] = 0
                    self.resets[None] += 1
                    if ti.static(grow):
                        dt = ti.max(dt * F_DEC, self.dt_min[None])
                    alpha = ALPHA_START
                    self.mix[None] = ti.Vector([0.0, 0.0, 0.0])
                self.dt[None], self.alpha[None] = dt, alpha
                e.par.dt[None] = dt

    @ti.func
    def turn(self, e: ti.template(), b, force, torque):
        """Body b's velocities mixed towards its force and torque, or zeroed (`adapt`)."""
        m = self.mix[None]
        e.v[b] = m[0] * e.v[b] + m[1] * force
        e.w[b] = m[0] * e.w[b] + m[2] * torque
