"""Offscreen 2D scene snapshots with PyVista (VTK through EGL on Mesa, no display needed).

A scene is a set of plain arrays:

- disks: centres ``disk_xy`` (N, 2) and radii ``disk_r`` (N,), drawn as filled polygons, all
  merged into one PolyData (one draw call: 64,000 disks render in a fraction of a second);
- ellipses (optional): ``{'centre': (G, 2), 'A': (G,), 'B': (G,), 'angle': (G,)}``, drawn as
  outlines over the disks or as filled shapes;
- the box ``(xmin, xmax, ymin, ymax)``: the four walls as lines; the orthographic camera is
  fitted to it with the aspect ratio preserved;
- force chains (optional): ``{'centre_a': (M, 2), 'centre_b': (M, 2), 'fn': (M,)}``, drawn as
  flat bands from centre to centre, width and colour proportional to ``fn / max(fn)``.

Colours: ``orientation`` (major-axis angles, cyclic colour map, modulo pi), ``color`` (a scalar
field through a colour map), ``colors`` (explicit RGB), or one plain colour.  Per-grain
arrays are spread onto disks through ``disk_grain`` (the grain index of every disk).

Pixels are exact (no lighting, no anti-aliasing), so pictures can be checked by counting
pixels: see :meth:`SnapshotRenderer.world_to_pixel`.
"""
from __future__ import annotations

import atexit
import os
from pathlib import Path

import numpy as np

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")

import pyvista as pv  # noqa: E402

from ._atomic import save_png  # noqa: E402

pv.global_theme.multi_samples = 1  # MSAA costs 2-3x on the software renderer
pv.OFF_SCREEN = True

__all__ = [
    "SnapshotRenderer",
    "render_snapshot",
    "render_frame",
    "orientation_colors",
    "scalar_colors",
]

DEFAULT_PLAIN = (180, 180, 180)


# --------------------------------------------------------------------------- colours
def _rgb(c):
    """A colour name, hex string, 0-1 floats or 0-255 ints -> (3,) uint8."""
    if isinstance(c, str):
        from matplotlib.colors import to_rgb

        return (np.array(to_rgb(c)) * 255 + 0.5).astype(np.uint8)
    c = np.asarray(c, dtype=float).reshape(-1)[:3]
    if c.max() <= 1.0:
        c = c * 255
    return (np.clip(c, 0, 255) + 0.5).astype(np.uint8)


def scalar_colors(values, cmap="viridis", clim=None) -> np.ndarray:
    """Map a scalar array through a matplotlib colour map -> (n, 3) uint8 RGB.

    ``clim=(lo, hi)`` fixes the range (default: min and max of the finite values).
    NaN values get mid-grey.
    """
    import matplotlib

    values = np.asarray(values, dtype=float).reshape(-1)
    finite = np.isfinite(values)
    if clim is None:
        if finite.any():
            clim = (values[finite].min(), values[finite].max())
        else:
            clim = (0.0, 1.0)
    lo, hi = float(clim[0]), float(clim[1])
    span = hi - lo if hi > lo else 1.0
    t = np.clip((np.where(finite, values, lo) - lo) / span, 0.0, 1.0)
    cm = matplotlib.colormaps[cmap] if isinstance(cmap, str) else cmap
    lut = (np.asarray(cm(np.linspace(0.0, 1.0, 256)))[:, :3] * 255 + 0.5).astype(np.uint8)
    out = lut[np.minimum((t * 256).astype(np.int64), 255)]
    out[~finite] = 128
    return out


def orientation_colors(angle, cmap="twilight") -> np.ndarray:
    """Major-axis angles (radians) -> (n, 3) uint8 RGB through a cyclic map, modulo pi.

    ``angle`` and ``angle + pi`` give the same colour (an ellipse is symmetric under a half
    turn), and so do ``0`` and ``pi`` when the map is cyclic (``twilight``, ``hsv``...).
    """
    return scalar_colors(np.mod(np.asarray(angle, dtype=float), np.pi), cmap, (0.0, np.pi))


def _spread(values, n_disk, disk_grain, name):
    """A per-disk array, or a per-grain one spread to disks through ``disk_grain``."""
    values = np.asarray(values)
    if values.shape[0] == n_disk:
        return values
    if disk_grain is not None:
        return values[np.asarray(disk_grain, dtype=np.int64)]
    raise ValueError(
        f"{name} has {values.shape[0]} rows but there are {n_disk} disks; "
        "pass disk_grain (grain index of every disk) for per-grain values"
    )


def _resolve_colors(n, *, color, colors, orientation, cmap, clim, plain, disk_grain, what):
    given = [x is not None for x in (color, colors, orientation)]
    if sum(given) > 1:
        raise ValueError("give at most one of color, colors, orientation")
    if orientation is not None:
        ang = _spread(np.asarray(orientation, dtype=float), n, disk_grain, "orientation")
        return orientation_colors(ang, cmap or "twilight")
    if color is not None:
        val = _spread(np.asarray(color, dtype=float), n, disk_grain, "color")
        return scalar_colors(val, cmap or "viridis", clim)
    if colors is not None:
        rgb = np.asarray(colors)
        if rgb.ndim != 2 or rgb.shape[1] not in (3, 4):
            raise ValueError(f"colors must be (n, 3) RGB, got shape {rgb.shape}")
        rgb = rgb[:, :3]
        if rgb.dtype.kind == "f":
            rgb = (np.clip(rgb, 0.0, 1.0) * 255 + 0.5).astype(np.uint8)
        rgb = _spread(rgb.astype(np.uint8), n, disk_grain, "colors")
        return rgb
    return np.broadcast_to(_rgb(plain), (n, 3)).copy()


# --------------------------------------------------------------------------- geometry
def _points3(pts, z):
    """(n, k, 2) vertex loops -> (n k, 3) float32 points at height z, and their ids (n, k)."""
    n, k, _ = pts.shape
    p3 = np.empty((n * k, 3), dtype=np.float32)
    p3[:, :2] = pts.reshape(-1, 2)
    p3[:, 2] = z
    return p3, np.arange(n * k, dtype=np.int64).reshape(n, k)


def _polygon_mesh(pts, z):
    """(n, k, 2) polygon vertices -> PolyData of n k-gons at height z."""
    p3, faces = _points3(pts, z)
    return pv.PolyData.from_regular_faces(p3, faces)


def _disk_polygons(xy, r, sides):
    """Regular ``sides``-gons with the area of the disks (vertex radius scaled up)."""
    return _ellipse_points(xy, r, r, np.zeros(len(r)), sides)


def _ellipse_points(centre, A, B, angle, m):
    """(G, m, 2) points on the ellipses, with the ellipses' area (for filled drawing)."""
    scale = np.sqrt(np.pi / (0.5 * m * np.sin(2 * np.pi / m)))
    t = np.arange(m) * (2 * np.pi / m)
    ex = (A * scale)[:, None] * np.cos(t)
    ey = (B * scale)[:, None] * np.sin(t)
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    pts = np.empty((len(A), m, 2))
    pts[..., 0] = centre[:, 0, None] + c * ex - s * ey
    pts[..., 1] = centre[:, 1, None] + s * ex + c * ey
    return pts


def _closed_lines(pts, z):
    """(n, k, 2) vertex loops -> PolyData of n closed polylines."""
    n, k, _ = pts.shape
    p3, ids = _points3(pts, z)
    cells = np.hstack([np.full((n, 1), k + 1), ids, ids[:, :1]]).reshape(-1)
    return pv.PolyData(p3, lines=cells)


def _as_contacts(contacts):
    if isinstance(contacts, dict):
        a, b, fn = contacts["centre_a"], contacts["centre_b"], contacts["fn"]
    else:
        a, b, fn = contacts
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    fn = np.asarray(fn, dtype=float).reshape(-1)
    if not (len(a) == len(b) == len(fn)):
        raise ValueError(f"contacts: centre_a {len(a)}, centre_b {len(b)}, fn {len(fn)} rows differ")
    return a, b, fn


# --------------------------------------------------------------------------- renderer
class SnapshotRenderer:
    """One offscreen PyVista plotter kept alive for many frames (videos, time series).

    >>> with SnapshotRenderer(size=(1600, 800)) as r:          # doctest: +SKIP
    ...     img = r.frame(disk_xy=xy, disk_r=r_, box=box, orientation=ang, disk_grain=g)
    ...     r.save("snap.png", disk_xy=xy, disk_r=r_, box=box)

    ``size`` is ``(width, height)`` in pixels.  ``margin`` is the blank border around the
    box, as a fraction of the box's larger half-extent on screen.  Not thread-safe.
    """

    def __init__(self, size=(1600, 800), *, background="white", margin=0.03):
        w, h = int(size[0]), int(size[1])
        if w < 16 or h < 16:
            raise ValueError(f"size too small: {size}")
        self.size = (w, h)
        self.background = _rgb(background)
        self.margin = float(margin)
        self._plotter = pv.Plotter(off_screen=True, window_size=[w, h])
        self._plotter.set_background(self.background / 255.0)
        self._actors = []
        self._view = None  # (cx, cy, half_height)

    # -- context manager
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        if self._plotter is not None:
            self._plotter.close()
            self._plotter = None

    # -- camera
    def _fit(self, box):
        xmin, xmax, ymin, ymax = (float(v) for v in box)
        if not (xmax > xmin and ymax > ymin):
            raise ValueError(f"box must be (xmin, xmax, ymin, ymax) with max > min, got {box}")
        w, h = self.size
        cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
        half_h = max(0.5 * (ymax - ymin), 0.5 * (xmax - xmin) * h / w) * (1.0 + self.margin)
        self._view = (cx, cy, half_h)
        return cx, cy, half_h

    @property
    def pixels_per_unit(self) -> float:
        """Screen pixels per world length unit of the last frame."""
        if self._view is None:
            raise RuntimeError("no frame rendered yet")
        return self.size[1] / (2.0 * self._view[2])

    def world_to_pixel(self, xy) -> np.ndarray:
        """World points (n, 2) -> continuous (column, row) image coordinates (n, 2).

        Pixel ``img[row, col]`` covers ``[col, col+1) x [row, row+1)``; row 0 is the top.
        Valid for the camera of the last frame.
        """
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        cx, cy, _ = self._view if self._view is not None else (None, None, None)
        if cx is None:
            raise RuntimeError("no frame rendered yet")
        s = self.pixels_per_unit
        w, h = self.size
        return np.column_stack([0.5 * w + (xy[:, 0] - cx) * s, 0.5 * h - (xy[:, 1] - cy) * s])

    # -- drawing
    def _add(self, mesh, **kw):
        kw.setdefault("lighting", False)
        kw.setdefault("show_scalar_bar", False)
        kw.setdefault("render", False)
        self._actors.append(self._plotter.add_mesh(mesh, **kw))

    def _clear(self):
        for a in self._actors:
            self._plotter.remove_actor(a, render=False)
        self._actors = []

    def frame(
        self,
        *,
        box,
        disk_xy=None,
        disk_r=None,
        disk_grain=None,
        color=None,
        colors=None,
        orientation=None,
        cmap=None,
        clim=None,
        plain_color=DEFAULT_PLAIN,
        disk_sides=None,
        ellipses=None,
        ellipse_style="outline",
        ellipse_color="black",
        ellipse_width=1.0,
        contacts=None,
        chain_width=None,
        chain_cmap="inferno_r",
        chain_color=None,
        chain_threshold=0.0,
        show_walls=True,
        wall_color="black",
        wall_width=2.0,
        title=None,
        title_size=14,
    ) -> np.ndarray:
        """Render one scene; return the image as an ``(height, width, 3)`` uint8 array.

        Parameters (all keyword):

        box: ``(xmin, xmax, ymin, ymax)``; fits the camera and places the walls.
        disk_xy, disk_r: (N, 2) centres, (N,) radii of the disks (member disks of clumps).
        disk_grain: (N,) grain index of each disk; lets the colour arrays be per grain.
        orientation: major-axis angles (per disk or per grain), cyclic map ``cmap``
            (default ``'twilight'``), modulo pi.
        color: a scalar field (per disk or per grain) through ``cmap`` (default
            ``'viridis'``) over ``clim`` (default: its range).
        colors: explicit (N, 3) or (G, 3) RGB, uint8 or floats in [0, 1].
        plain_color: the colour when none of the three above is given.
        disk_sides: polygon sides per disk; default chosen from the size on screen (8 for
            disks under 6 pixels in radius, up to 64 for large ones).  Polygons keep the disks' area.
        ellipses: ``{'centre', 'A', 'B', 'angle'}`` arrays (G grains).  ``ellipse_style``
            ``'outline'`` draws outlines (``ellipse_color``, ``ellipse_width`` pixels) over
            the disks; ``'filled'`` fills them with the colours (then per grain) instead.
        contacts: ``{'centre_a', 'centre_b', 'fn'}`` or a tuple of the three; force chains
            from centre to centre.  Band width ``chain_width * fn / max(fn)`` in world units
            (default: 0.35 x the median centre distance), colour ``chain_cmap`` over
            ``[-max fn / 4, max fn]`` (so the weakest drawn are not near-white) or one
            ``chain_color``.  Contacts with ``fn <= chain_threshold *
            max(fn)`` (and ``fn <= 0``) are not drawn.
        show_walls, wall_color, wall_width: the box outline (width in pixels).
        title: text at the top edge.
        """
        if self._plotter is None:
            raise RuntimeError("renderer is closed")
        self._clear()
        cx, cy, half_h = self._fit(box)
        c0 = np.array([cx, cy])
        s = self.pixels_per_unit
        dz = 1e-3 * half_h  # layer spacing: disks < ellipses < chains < walls

        if disk_xy is not None:
            xy = np.asarray(disk_xy, dtype=float).reshape(-1, 2) - c0
            r = np.broadcast_to(np.asarray(disk_r, dtype=float), (len(xy),))
            if len(xy):
                rgb = _resolve_colors(len(xy), color=color, colors=colors,
                                      orientation=orientation, cmap=cmap, clim=clim,
                                      plain=plain_color, disk_grain=disk_grain, what="disks")
                if disk_sides is None:
                    rpx = float(np.median(r)) * s
                    disk_sides = next((k for lim, k in ((6, 8), (12, 12), (24, 16), (60, 32))
                                       if rpx < lim), 64)
                mesh = _polygon_mesh(_disk_polygons(xy, r, int(disk_sides)), 0.0)
                mesh.cell_data["rgb"] = rgb
                self._add(mesh, scalars="rgb", rgb=True)

        if ellipses is not None:
            cen = np.asarray(ellipses["centre"], dtype=float).reshape(-1, 2) - c0
            A = np.asarray(ellipses["A"], dtype=float).reshape(-1)
            B = np.broadcast_to(np.asarray(ellipses["B"], dtype=float), A.shape)
            ang = np.broadcast_to(np.asarray(ellipses["angle"], dtype=float), A.shape)
            if len(cen):
                m = int(np.clip(2 * np.pi * float(np.max(A)) * s / 3, 16, 96))
                pts = _ellipse_points(cen, A, B, ang, m)
                if ellipse_style == "filled":
                    rgb = _resolve_colors(len(cen), color=color, colors=colors,
                                          orientation=orientation, cmap=cmap, clim=clim,
                                          plain=plain_color, disk_grain=None, what="ellipses")
                    mesh = _polygon_mesh(pts, dz)
                    mesh.cell_data["rgb"] = rgb
                    self._add(mesh, scalars="rgb", rgb=True)
                elif ellipse_style == "outline":
                    self._add(_closed_lines(pts, 2 * dz), color=_rgb(ellipse_color) / 255.0,
                              line_width=float(ellipse_width))
                else:
                    raise ValueError(f"ellipse_style must be 'outline' or 'filled', got {ellipse_style!r}")

        if contacts is not None:
            a, b, fn = _as_contacts(contacts)
            a, b = a - c0, b - c0
            d = b - a
            length = np.hypot(d[:, 0], d[:, 1])
            fmax = float(fn.max()) if len(fn) else 0.0
            keep = (fn > 0) & (fn > chain_threshold * fmax) & (length > 0)
            if keep.any():
                a, b, d, length, fn = a[keep], b[keep], d[keep], length[keep], fn[keep]
                width = chain_width if chain_width is not None else 0.35 * float(np.median(length))
                nrm = np.column_stack([-d[:, 1], d[:, 0]]) / length[:, None]
                hw = (0.5 * width * fn / fmax)[:, None] * nrm
                quads = np.stack([a + hw, b + hw, b - hw, a - hw], axis=1)
                mesh = _polygon_mesh(quads, 3 * dz)
                if chain_color is not None:
                    mesh.cell_data["rgb"] = np.broadcast_to(_rgb(chain_color), (len(fn), 3)).copy()
                else:
                    mesh.cell_data["rgb"] = scalar_colors(fn, chain_cmap, (-0.25 * fmax, fmax))
                self._add(mesh, scalars="rgb", rgb=True)

        if show_walls:
            xmin, xmax, ymin, ymax = (float(v) for v in box)
            corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]]) - c0
            self._add(_closed_lines(corners[None], 4 * dz), color=_rgb(wall_color) / 255.0,
                      line_width=float(wall_width))

        if title:
            self._actors.append(
                self._plotter.add_text(str(title), position="upper_edge", font_size=int(title_size),
                                       color="black", render=False)
            )

        cam = self._plotter.camera
        cam.parallel_projection = True
        cam.focal_point = (0.0, 0.0, 0.0)
        cam.position = (0.0, 0.0, 10.0 * half_h)
        cam.up = (0.0, 1.0, 0.0)
        cam.parallel_scale = half_h
        cam.clipping_range = (5.0 * half_h, 15.0 * half_h)
        self._plotter.render()  # needed before every screenshot, else frames repeat
        img = self._plotter.screenshot(return_img=True)
        img = np.ascontiguousarray(img[..., :3])
        if img.shape[:2] != (self.size[1], self.size[0]):
            raise RuntimeError(f"screenshot is {img.shape}, expected {self.size[::-1]}")
        return img

    def save(self, path, **scene) -> Path:
        """Render ``scene`` (keywords of :meth:`frame`) and write a PNG atomically."""
        return save_png(path, self.frame(**scene))


# --------------------------------------------------------------------------- one-shot API
_shared = {"renderer": None}


def _shared_renderer(size, background, margin):
    r = _shared["renderer"]
    key = (int(size[0]), int(size[1]))
    if r is None or r._plotter is None or r.size != key:
        if r is not None:
            r.close()
        r = SnapshotRenderer(key, background=background, margin=margin)
        _shared["renderer"] = r
    r.background = _rgb(background)
    r._plotter.set_background(r.background / 255.0)
    r.margin = float(margin)
    return r


@atexit.register
def _close_shared():
    r = _shared.get("renderer")
    if r is not None:
        r.close()
        _shared["renderer"] = None


def render_frame(*, size=(1600, 800), background="white", margin=0.03, **scene) -> np.ndarray:
    """Render a scene to an ``(height, width, 3)`` uint8 array.

    ``size=(width, height)`` pixels; the other keywords are those of
    :meth:`SnapshotRenderer.frame`.  Reuses one module-level renderer between calls (the
    offscreen context costs ~1 s to create); use :class:`SnapshotRenderer` directly to hold
    several sizes or to control its lifetime.
    """
    return _shared_renderer(size, background, margin).frame(**scene)


def render_snapshot(path, *, size=(1600, 800), background="white", margin=0.03, **scene) -> Path:
    """Render a scene (keywords of :meth:`SnapshotRenderer.frame`) to a PNG, atomically.

    Returns ``path``.
    """
    return save_png(path, render_frame(size=size, background=background, margin=margin, **scene))
