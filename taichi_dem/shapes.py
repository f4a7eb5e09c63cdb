"""Member shapes as interchangeable parts of the engine (issue 14): what the geometry of
a member (a single grain, or one disk of a clump) supplies to the loops of `engine.py`,
which call it and carry no branch per shape.

A shape supplies
- its fields, allocated by the constructor (`Shape(engine)`) and filled by `load(assembly)`;
- `orient(e, b)` (`ti.func`): what follows from body b's new angle, and `orient_all(e)`;
- `pair_contact(e, i, j, start, shift)` (`ti.func`): overlap (m; <= 0: none), the unit
  normal from i to j and the contact point (float64, m) of members i and j, j moved by
  `shift` (its nearest image in a periodic cell); where the shape `keeps_normal`, the
  pair list keeps that normal (or, for a pair apart, what the shape returns in its
  place) and passes it back as `start` the next step, else `start` is unused;
- `pair_overlap(e, i, j, shift)` (`ti.func`): the overlap alone (Eq. 1's member contacts);
- `wall_contact(e, i, wall)` (`ti.func`): overlap (m) and contact point with a wall;
- `local_arms`: True where float32 lever arms may be built from the branch vector
  (`Engine._pair_arms`: round members, whose contact point lies on the centre line);
- `failure(e)`: None, or what went wrong in a contact (checked after every launch), and
  `failed()` (`ti.func`): whether something did (a launch that loops over cycles stops);
- `tightens_list`: whether the pair list asks `lists(i, j, d)` (`ti.func`: keep members i
  and j, d: j's centre less i's, m) of the pairs the grid found closer than their
  bounding circles plus the skin; `commit(e)` after each rebuild, `get_state()` and
  `set_state(e, state)`: what the shape adds to the list's reference (a dict of arrays
  for the engine's state).

The broadphase radius is the assembly's `radius` (a member's bounding circle); mass and
inertia come with the assembly (`assembly.py`); drawing with `viz`.

`Disk`: round members (single disks and the member disks of clumps). `Ellipse`: one exact
ellipse per grain (`ellipse.py`). A new shape (superellipses, polygons) is one more class.
"""
import numpy as np
import taichi as ti

from . import ellipse
from .sincos import sincos
from .faces import INWARD

# Newton iterations of the ellipse contact normal (a few suffice: ellipse.py) and its
# tolerance (rad) per precision
ELLIPSE_ITERATIONS = 40
ELLIPSE_TOLERANCE = {"float64": 1e-12, "float32": 2e-6}
# The last Newton step of the contact normal is taken on the Taylor series of f (degree
# 4, `ellipse._newton`) where it turns the normal by less than this fraction of the
# series' radius of convergence (its sixth term is then (3e-4)^5 ~ 2e-18 of the first),
# and by at most 1e-4 rad (the series of the turn's cos and sin).
SERIES_FRACTION, SERIES_TURN = 3e-4, 1e-4
# The pair list of ellipses keeps the pairs whose exact gap is below (1 + 2 LIST_TURN)
# skins: each centre may move half a skin before a rebuild (the translation test) and
# each ellipse turn until its support function changed by LIST_TURN skins, i.e. by
# LIST_TURN skin / (A - B) rad (|dh/dtheta| <= A - B).
LIST_TURN = 0.25


def series_radius(A, B):
    """The smallest radius of convergence (rad) of the support function's Taylor series
    in the normal's angle over ellipses of semi-axes A >= B (arrays, m): h^2 = (A^2 +
    B^2) / 2 + (A^2 - B^2) / 2 cos 2psi vanishes at Im(psi) = acosh((A^2 + B^2) / (A^2 -
    B^2)) / 2, nearest where the normal is along the minor axis. inf for circles."""
    A, B = np.asarray(A, float), np.asarray(B, float)
    flat = A > B
    if not flat.any():
        return np.inf
    a2, b2 = A[flat] ** 2, B[flat] ** 2
    return float(0.5 * np.arccosh((a2 + b2) / (a2 - b2)).min())


def series_step(A, B):
    """The turn (rad) below which Newton's last step is taken on the series, for
    ellipses of semi-axes A >= B (arrays, m)."""
    return min(SERIES_TURN, SERIES_FRACTION * series_radius(A, B))


@ti.data_oriented
class Disk:
    """Round members of radius `radius` (m)."""
    keeps_normal = False
    local_arms = True
    tightens_list = False   # the grid's test is exact for round members

    def __init__(self, engine):
        pass

    def load(self, assembly):
        pass

    def orient_all(self, e):
        pass

    @ti.func
    def orient(self, e: ti.template(), b):
        pass

    @ti.func
    def overlap(self, e: ti.template(), i, j, shift):
        """Overlap (m, <= 0: no contact), unit normal from i to j and branch vector
        (working precision) of disks i and j (j moved by `shift`)."""
        overlap = -1.0
        n = ti.Vector([1.0, 0.0])
        d = e._rel(e._pos(j) + shift - e._pos(i))
        reach = e.radius[i] + e.radius[j]
        dist2 = d.norm_sqr()
        if dist2 < reach * reach:
            dist = ti.sqrt(dist2)
            n = d / dist
            overlap = reach - dist
        return overlap, n, d

    @ti.func
    def pair_contact(self, e: ti.template(), i, j, start, shift):
        c = ti.Vector.zero(e.pos_real, 2)
        overlap, n, _ = self.overlap(e, i, j, shift)
        if overlap > 0:
            c = e._pos(i) + (e.radius[i] - 0.5 * overlap) * n
        return overlap, n, c

    @ti.func
    def pair_overlap(self, e: ti.template(), i, j, shift):
        return e.radius[i] + e.radius[j] - e._rel(e._pos(j) + shift - e._pos(i)).norm()

    @ti.func
    def wall_contact(self, e: ti.template(), i, wall: ti.template()):
        p = e._pos(i)
        overlap = e.radius[i] - e._wall_gap(p, wall)
        return overlap, p - (e.radius[i] - 0.5 * overlap) * ti.Vector(INWARD[wall])

    def failure(self, e):
        return None

    @ti.func
    def failed(self):
        return False

    def commit(self, e):
        pass

    def get_state(self):
        return {}

    def set_state(self, e, state):
        pass


@ti.data_oriented
class Ellipse:
    """Exact ellipses of semi-axes A >= B (m) along their angle; `radius` is A."""
    keeps_normal = True    # the last normal starts the next step (apart: a separating axis)
    local_arms = False
    tightens_list = True   # pairs within `margin` of touching, not of the bounding circles

    def __init__(self, engine):
        self.tol = ELLIPSE_TOLERANCE[engine.numerics.precision]
        self.real, self.np_real = engine.real, engine.np_real
        self.axes = ti.Vector.field(2, engine.real, engine.nb)      # A, B, m
        self.shape_m = ti.Vector.field(3, engine.real, engine.nb)   # A^2 u u^T + B^2 v v^T, m^2
        self.fail = ti.field(ti.i32, 3)                             # [failed, grain a, grain b]
        axes = engine.assembly.semi_axes
        self.margin = (1.0 + 2.0 * LIST_TURN) * engine.skin   # the list's gap, m
        self.angle_ref = ti.field(engine.pos_real, engine.nb)    # angles at the rebuild, rad
        self.turn_limit = ti.field(engine.real, engine.nb)       # turn forcing one, rad
        flat = np.maximum(axes[:, 0] - axes[:, 1], 1e-9 * axes[:, 0])
        self._turn_limit = LIST_TURN * engine.skin / flat
        self.series_step = series_step(axes[:, 0], axes[:, 1])   # a constant of the loops

    def load(self, assembly):
        self.axes.from_numpy(assembly.semi_axes.astype(self.np_real))
        self.turn_limit.from_numpy(self._turn_limit.astype(self.np_real))

    @ti.kernel
    def orient_all(self, e: ti.template()):
        for b in range(e.nb):
            self.orient(e, b)

    @ti.func
    def orient(self, e: ti.template(), b):
        sin_a, cos_a = sincos(e.angle[b])
        u = e._rel(ti.Vector([cos_a, sin_a]))
        self.shape_m[b] = ellipse.shape_matrix(u, self.axes[b][0], self.axes[b][1])
        if ti.abs(e._rel(e.angle[b] - self.angle_ref[b])) > self.turn_limit[b]:
            e.moved[None] = 1   # the pair list no longer holds every pair that may touch

    @ti.func
    def pair_contact(self, e: ti.template(), i, j, start, shift):
        """A normal that did not converge is flagged in `fail` (no force)."""
        xj = e.x[j] + shift
        overlap, n, c, ok = ellipse.pair_contact(e.x[i], self.shape_m[i], xj, self.shape_m[j],
                                                 e.radius[i] + e.radius[j], self.tol,
                                                 ELLIPSE_ITERATIONS, start, e._rel(xj - e.x[i]),
                                                 self.series_step)
        if ok == 0:
            if ti.atomic_max(self.fail[0], 1) == 0:
                self.fail[1] = i
                self.fail[2] = j
            overlap = -1.0
        return overlap, n, c

    @ti.func
    def pair_overlap(self, e: ti.template(), i, j, shift):
        u, _, _ = self.pair_contact(e, i, j, ti.Vector([0.0, 0.0]), shift)
        return u

    @ti.func
    def wall_contact(self, e: ti.template(), i, wall: ti.template()):
        """The support point (a root and a division) only where the bounding circle
        crosses the wall; elsewhere the circle's overlap (< 0: no contact either)."""
        p = e._pos(i)
        gap = e._wall_gap(p, wall)
        overlap = e.radius[i] - gap
        c = p
        if overlap > 0:
            u, point = ellipse.wall_contact(p, self.shape_m[i], ti.Vector(INWARD[wall]), gap)
            overlap, c = e._rel(u), point
        return overlap, c

    @ti.func
    def lists(self, i, j, d):
        """Pairs closer than `margin` (`ellipse.within`)."""
        return ellipse.within(ti.cast(d, self.real), self.shape_m[i], self.shape_m[j],
                              self.margin, self.tol)

    @ti.kernel
    def commit(self, e: ti.template()):
        for b in range(e.nb):
            self.angle_ref[b] = e.angle[b]

    def get_state(self):
        return {"pair_reference_angle": self.angle_ref.to_numpy()}

    def set_state(self, e, state):
        """The list's reference angles; a state without them (saved before the list
        was cut to the ellipses' gap) carries a list of the bounding circles, which no
        turn invalidates: its reference is taken now."""
        if "pair_reference_angle" in state:
            self.angle_ref.from_numpy(state["pair_reference_angle"])
        else:
            self.commit(e)

    @ti.func
    def failed(self):
        return self.fail[0] != 0

    def failure(self, e):
        if not self.fail[0]:
            return None
        return (f"ellipse contact: the contact normal of grains {self.fail[1]} and "
                f"{self.fail[2]} did not converge in {ELLIPSE_ITERATIONS} Newton steps "
                f"(tolerance {self.tol:g} rad; overlap far beyond the grains' curvature "
                f"radius?). Raise material.kn or lower the confining stress.")
