"""The periodic cell (`protocol.boundary = "periodic"`): a volume element without walls.

The cell is a Lees-Edwards parallelogram, h = [[Lx, tilt], [0, Ly]]: its lower-left corner
and the lengths Lx, Ly are the four face positions (`wall_pos`: left, right, bottom, top,
m, as the box of walls, so every measure of the box applies to it), and `tilt` (m) is the x
offset of the images above and below. Grains leaving through a face come back through
the opposite one; a contact across a face uses the nearest image of the partner.

Kinematics (as YADE's periodic cell): body velocities are the fluctuation about the
affine field u(x) = u_0 + L (x - x_0) of the faces' motion; each cycle the bodies move
by dt (v + u(x)), the faces by dt u, and contact slips include L times the branch vector.
Bodies are wrapped into the cell at each pair-list rebuild, and each pair stores the
whole cell vectors to its partner's nearest image then (`image_numbers`): between
rebuilds a body moves less than half the skin, so the image stays the nearest, and a
contact's branch vector costs two multiply-adds (`lattice_vector`) instead of a search.
The faces keep the walls' interface: a face is "servo" (a target stress on its axis) or
moves at a set velocity, so the protocol drives a cell as it drives a box. The stress is
the contacts' sigma = (1/V) sum f l (V = Lx Ly t), exact, no wall term; the servo sees it
through the face forces sigma_xx Ly t and sigma_yy Lx t, and through the face stiffness
2 L_face t K / L_axis with K = (1/V) sum k_n (n_a l_a)^2 (the stress change per strain on
that axis), which makes the walls' gain close a fraction alpha of the error per cycle.
"""
import numpy as np
import taichi as ti


@ti.func
def image_numbers(d, size, tilt):
    """The whole cell vectors (kx, ky) to take from separation d (m) for the image nearest
    to 0, in a cell of sides size = (Lx, Ly) tilted by `tilt` (m): whole rows of images
    first (each shifted by the tilt), then columns. The nearest image is
    d - (kx Lx + ky tilt, ky Ly)."""
    ky = ti.floor(d[1] / size[1] + 0.5)
    kx = ti.floor((d[0] - ky * tilt) / size[0] + 0.5)
    return ti.cast(kx, ti.i32), ti.cast(ky, ti.i32)


@ti.func
def image_code(kx, ky):
    """Image numbers kx, ky in -1..1 packed into one number 0..8 (4: the cell itself)."""
    return 3 * (kx + 1) + (ky + 1)


@ti.func
def lattice_vector(kx, ky, size, tilt):
    """kx times the cell's first vector plus ky times its second, m."""
    return ti.Vector([kx * size[0] + ky * tilt, ky * size[1]])


@ti.func
def fractional(p, origin, size, tilt):
    """Cell coordinates (sx, sy) of point p: p = origin + h (sx, sy)."""
    sy = (p[1] - origin[1]) / size[1]
    sx = (p[0] - origin[0] - tilt * sy) / size[0]
    return sx, sy


@ti.func
def wrap(p, origin, size, tilt):
    """Point p moved by whole cell vectors into the cell (0 <= sx, sy < 1)."""
    ky = ti.floor((p[1] - origin[1]) / size[1])
    p[0] -= ky * tilt
    p[1] -= ky * size[1]
    sx, _ = fractional(p, origin, size, tilt)
    p[0] -= ti.floor(sx) * size[0]
    return p


def nearest_image_np(d, size, tilt=0.0):
    """Separations d (..., 2) at their nearest images (NumPy; `image_numbers`)."""
    d = np.array(d, float, copy=True)
    k = np.floor(d[..., 1] / size[1] + 0.5)
    d[..., 0] -= k * tilt
    d[..., 1] -= k * size[1]
    d[..., 0] -= np.floor(d[..., 0] / size[0] + 0.5) * size[0]
    return d


def grid_cells(size, tilt, cell, capacity):
    """Cells (nx, ny) of the periodic grid, each at least `cell` (m) wide across (the
    tilted side faces are Lx Ly / sqrt(Ly^2 + tilt^2) apart) and at most `capacity`.
    ValueError if the cell is less than 3 cells wide: a grain would touch two images of
    one partner."""
    across = (size[0] * size[1] / np.hypot(size[1], tilt), size[1])
    used = tuple(int(min(c, np.floor(w / cell))) for w, c in zip(across, capacity))
    if min(used) < 3:
        raise ValueError(f"the periodic cell ({size[0]:.3g} x {size[1]:.3g} m, tilt {tilt:.3g} m) "
                         f"is less than 3 contact ranges ({cell:.3g} m) wide: use more grains")
    return used


#: Solid fraction of a packing at the confinement, a little above the densest the protocol
#: makes (disks 0.85-0.86, grains up to 0.90)
CONFINED_SOLID_FRACTION = 0.92


def check_cell_size(n, area, aspect, reach, what):
    """SceneError unless a periodic cell of `n` grains of total area `area` (m^2) at box
    aspect `aspect`, once confined, stays 3 contact ranges `reach` (m) wide (the grid's
    minimum, `grid_cells`); `what` names the phase's bodies."""
    from .scene import SceneError
    height = np.sqrt(area / (CONFINED_SOLID_FRACTION * aspect))
    side = min(height, aspect * height)
    if side < 3 * reach:
        needed = int(np.ceil(n * (3 * reach / side) ** 2))
        raise SceneError(f"grains.n={n}: a periodic cell of {n} {what} is about {side:.3g} m "
                         f"across once confined, less than 3 contact ranges ({3 * reach:.3g} m); "
                         f"use at least {needed} grains (or protocol.boundary='walls')")


def image_copies(xy, r, box, tilt=0.0):
    """Indices and shifted centres of the images of disks (centres xy, radii r) that
    reach into the cell `box` from outside it (for drawing a cell with grains crossing
    its faces): one row of `(index, x, y)` per image."""
    x0, x1, y0, y1 = box
    size = (x1 - x0, y1 - y0)
    rows = []
    for kx in (-1, 0, 1):
        for ky in (-1, 0, 1):
            if kx == 0 and ky == 0:
                continue
            shifted = xy + np.array([kx * size[0] + ky * tilt, ky * size[1]])
            near = ((shifted[:, 0] + r > x0) & (shifted[:, 0] - r < x1) &
                    (shifted[:, 1] + r > y0) & (shifted[:, 1] - r < y1))
            idx = np.nonzero(near)[0]
            rows.append(np.column_stack([idx, shifted[idx]]))
    return np.concatenate(rows) if rows else np.zeros((0, 3))
