"""Faces with a servo: the four sides of a box of walls or of a periodic cell.

Each face (LEFT, RIGHT, BOTTOM, TOP; `faces.py`) has a position `pos` (float64, m), a
velocity `vel` (m/s along +x or +y), a servo flag and target stress (Pa), and the normal
force of the grains on it (N) and their summed normal stiffness (N/m), which the
boundary's force sums write and the PFC servo reads:
inward speed G (target - stress), G = alpha L t / (sum k dt).
"""
import numpy as np
import taichi as ti

from ..faces import LEFT, RIGHT, BOTTOM, TOP


@ti.data_oriented
class Faces:
    """Fields and servo of four faces (see the module docstring)."""
    FIELDS = ("pos", "vel", "servo", "target", "force", "stiffness")

    def __init__(self, e):
        self.pos = ti.field(e.pos_real, 4)
        self.vel = ti.field(e.real, 4)
        self.servo = ti.field(ti.i32, 4)
        self.target = ti.field(e.real, 4)
        self.force = ti.field(e.real, 4)       # normal force of the grains on the face, N
        self.stiffness = ti.field(e.real, 4)   # sum of normal stiffness of its contacts, N/m

    @ti.func
    def set_velocity(self, e: ti.template(), wall, affine: ti.template(), dt, rate, centre):
        """This cycle's velocity of a servo face, or its affine compaction's."""
        if ti.static(affine):
            middle = centre[0] if wall < BOTTOM else centre[1]
            self.vel[wall] = -rate * e._rel(self.pos[wall] - middle)
        elif self.servo[wall] == 1:
            self.vel[wall] = self.servo_velocity(e, wall, dt)

    @ti.func
    def length(self, e: ti.template(), wall):
        length = e._rel(self.pos[TOP] - self.pos[BOTTOM])
        if wall >= BOTTOM:
            length = e._rel(self.pos[RIGHT] - self.pos[LEFT])
        return length

    @ti.func
    def servo_velocity(self, e: ti.template(), wall, dt):
        """PFC servo: inward speed G (target - stress), G = alpha L t / (sum k dt).

        The speed cap is max_wall_speed for the faces of the longer side and scales with
        the extent for the others, so a capped compaction keeps the box shape.
        """
        p = e.par
        area = self.length(e, wall) * p.thickness[None]
        error = self.target[wall] - self.force[wall] / area
        vmax = self.speed_cap(e, wall)
        speed = vmax * e._sign(error)
        if self.stiffness[wall] != 0:
            speed = p.servo_alpha[None] * area * error / (self.stiffness[wall] * dt)
        speed = ti.min(ti.max(speed, -vmax), vmax)
        inward = 1.0
        if wall == RIGHT or wall == TOP:
            inward = -1.0
        return inward * speed

    @ti.func
    def speed_cap(self, e: ti.template(), wall):
        """The servo's speed cap (m/s): max_wall_speed for the faces of the longer side,
        scaled with the extent for the others, times approach_factor while no grain
        touches the face."""
        p = e.par
        width = e._rel(self.pos[RIGHT] - self.pos[LEFT])
        height = e._rel(self.pos[TOP] - self.pos[BOTTOM])
        extent = height if wall >= BOTTOM else width
        vmax = p.max_wall_speed[None] * extent / ti.max(width, height)
        if self.stiffness[wall] == 0:   # no grain touches the face: approach faster
            vmax *= p.approach_factor[None]
        return vmax

    @ti.func
    def gap(self, e: ti.template(), p, wall):
        """Signed distance (m) from the face to point p, positive inside, in the working
        precision."""
        gap = ti.cast(0.0, e.pos_real)
        if wall == LEFT:
            gap = p[0] - self.pos[LEFT]
        elif wall == RIGHT:
            gap = self.pos[RIGHT] - p[0]
        elif wall == BOTTOM:
            gap = p[1] - self.pos[BOTTOM]
        else:
            gap = self.pos[TOP] - p[1]
        return e._rel(gap)


    def side_lengths(self):
        """The faces' lengths (m): Ly, Ly, Lx, Lx."""
        x0, x1, y0, y1 = (float(v) for v in self.pos.to_numpy())
        return np.array([y1 - y0, y1 - y0, x1 - x0, x1 - x0])
