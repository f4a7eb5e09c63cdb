"""Frames that read at a glance: a rendered scene with a title margin, colour keys and a curve.

:class:`FrameLayout` puts a scene image (from :class:`viz.render.SnapshotRenderer`, pixels
untouched) on a matplotlib canvas kept alive between frames, with:

- a title in a margin above the scene (never over the box's top edge);
- the keys of the colours: grain orientation (major-axis angle modulo 180 degrees, the
  cyclic map with ellipse glyphs at 0, 45, 90, 135 degrees) and the force chains' normal
  force in N (the renderer's map over ``[-max/4, max]``, drawn from 0 to the frame's max);
- optionally a curve panel under the scene: ``'preparation'`` (stress error and
  convergence criterion against cycles, log scale, targets dashed) or ``'test'`` (q and
  volumetric strain against axial strain), with a cursor at the current frame.

The scene sits at pixel offset :attr:`FrameLayout.scene_offset` ``(column, row)`` of the
composed image, so ``renderer.world_to_pixel(xy) + scene_offset`` finds world points in it.

    layout = FrameLayout(renderer.size, panel="test", strain_max=0.02)
    img = layout.compose(scene_img, title="full test", force_max=fn.max(),
                         curve=dict(x=ea, q=q, ev=ev), cursor=ea[-1])
"""
from __future__ import annotations

import numpy as np

__all__ = ["FrameLayout", "save_snapshot"]

PANELS = (None, "preparation", "test")


def _nice_up(v):
    """The smallest of 1, 2, 2.5, 5 x 10^k at or above `v` > 0 (axis limits that change
    seldom, so most frames redraw only the curves)."""
    if not np.isfinite(v) or v <= 0:
        return 1.0
    k = 10.0 ** np.floor(np.log10(v))
    return float(next(m * k for m in (1, 2, 2.5, 5, 10) if m * k >= v * (1 - 1e-12)))


def _nice_range(lo, hi):
    lo, hi = min(float(lo), 0.0), max(float(hi), 0.0)
    if hi - lo <= 0:
        return -1.0, 1.0
    return (-_nice_up(-lo * 1.05) if lo < 0 else 0.0), (_nice_up(hi * 1.05) if hi > 0 else 0.0)


def _bar_colors(cmap, lo, hi, n=256, clim=None):
    from .render import scalar_colors
    return scalar_colors(np.linspace(lo, hi, n), cmap, clim or (lo, hi))[None]


class FrameLayout:
    """A reusable canvas around scene images of size ``scene_size = (width, height)``.

    panel: None (title and keys only: snapshots), ``'preparation'`` or ``'test'``;
    strain_max: the test's target axial strain (the x range of a test panel);
    orientation_key / force_key: draw those keys (the keys of colours not shown are left out);
    chain_cmap, orientation_cmap: the maps the scene was rendered with.
    """

    def __init__(self, scene_size, *, panel=None, strain_max=None, orientation_key=True,
                 force_key=True, chain_cmap="inferno_r", orientation_cmap="twilight", dpi=100):
        from matplotlib.figure import Figure
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        if panel not in PANELS:
            raise ValueError(f"panel must be one of {PANELS}, got {panel!r}")
        w, h = int(scene_size[0]), int(scene_size[1])
        self.scene_size, self.panel, self.dpi = (w, h), panel, dpi
        self.font = max(7.0, w / 110.0)
        self.title_h = int(round(2.6 * self.font * dpi / 72))
        bottom = int(0.30 * w) if panel else int(round(5.2 * self.font * dpi / 72))
        total = self.title_h + h + bottom
        bottom += (-total) % 16                    # video-friendly: height a multiple of 16
        self.bottom_h = bottom
        self.size = (w, self.title_h + h + bottom)
        W, H = self.size
        self.scene_offset = (0, self.title_h)
        self.fig = Figure(figsize=(W / dpi, H / dpi), dpi=dpi, facecolor="white")
        self.canvas = FigureCanvasAgg(self.fig)
        self._title = self.fig.text(0.5, 1 - 0.5 * self.title_h / H, "", ha="center",
                                    va="center", fontsize=1.15 * self.font, animated=True)
        self._background, self._drawn_limits = None, None
        fy = lambda px: px / H   # noqa: E731  (figure fraction of a pixel height)
        fx = lambda px: px / W   # noqa: E731
        pad = 0.9 * self.font * dpi / 72
        label_h = 2.4 * self.font * dpi / 72     # room for tick labels and the axis label
        keys = [k for k, on in (("orientation", orientation_key), ("force", force_key)) if on]
        if panel:       # curve on the left, keys stacked on the right
            kx, kw = 0.70, 0.26
            slot = (bottom - pad) / max(len(keys), 1)
            boxes = {k: [kx, fy(bottom - (i + 1) * slot + label_h + pad), kw,
                         fy(min(0.2 * slot, 1.6 * self.font))] for i, k in enumerate(keys)}
            self.ax = self.fig.add_axes([fx(4.5 * self.font * dpi / 72), fy(label_h + pad),
                                         0.70 - fx(11 * self.font * dpi / 72),
                                         fy(bottom - label_h - 2.2 * pad)])
            self._setup_panel(strain_max)
        else:           # keys side by side under the scene
            bar_h = fy(0.2 * (bottom - label_h))
            boxes = {k: [0.06 + 0.5 * i, fy(label_h + 0.3 * pad), 0.38, bar_h]
                     for i, k in enumerate(keys)}
        self._orient_ax = self._force_ax = None
        if "orientation" in keys:
            self._orient_ax = self._orientation_key(boxes["orientation"], orientation_cmap)
        if "force" in keys:
            self._force_ax, self._force_img = self._force_key(boxes["force"], chain_cmap)
        self._pasted = []       # (row, col, pixels) drawn once, pasted on every frame
        if self._orient_ax is not None:     # a static key: drawn once, then only pasted
            self.canvas.draw()
            self._pasted.append(self._grab(self._orient_ax))
            self._orient_ax.remove()

    def _grab(self, ax):
        """The pixels of `ax` with its labels, as (row, col, array), from the last draw."""
        box = ax.get_tightbbox(self.canvas.get_renderer())
        W, H = self.size
        c0, c1 = max(0, int(box.x0) - 2), min(W, int(np.ceil(box.x1)) + 2)
        r0, r1 = max(0, int(H - box.y1) - 2), min(H, int(np.ceil(H - box.y0)) + 2)
        pixels = np.asarray(self.canvas.buffer_rgba())[r0:r1, c0:c1, :3].copy()
        return r0, c0, pixels

    # -- keys
    def _orientation_key(self, box, cmap):
        from matplotlib.markers import MarkerStyle
        from matplotlib.path import Path as MPath
        from matplotlib.transforms import Affine2D
        from .render import orientation_colors
        ax = self.fig.add_axes(box)
        ax.imshow(orientation_colors(np.linspace(0, np.pi, 256), cmap)[None], aspect="auto",
                  extent=(0, 180, 0, 1), interpolation="nearest")
        ax.set_yticks([])
        ax.set_xticks([0, 45, 90, 135, 180])
        ax.tick_params(labelsize=0.85 * self.font, length=2, pad=1)
        ax.set_xlabel("grain major axis (deg, mod 180)", fontsize=0.9 * self.font, labelpad=1)
        from matplotlib.transforms import ScaledTranslation, blended_transform_factory
        ellipse = MPath.unit_circle().transformed(Affine2D().scale(1.0, 0.42))
        above = blended_transform_factory(ax.transData, ax.transAxes) + ScaledTranslation(
            0, 1.0 * self.font / 72, self.fig.dpi_scale_trans)
        for deg in (0, 45, 90, 135, 180):      # glyphs of the major axis above the bar
            m = MarkerStyle(ellipse, transform=Affine2D().rotate_deg(deg))
            ax.plot([deg], [1.0], marker=m, markersize=1.5 * self.font, color="black",
                    markerfacecolor="none", markeredgewidth=0.9, clip_on=False, transform=above)
        ax.set_xlim(0, 180)
        return ax

    def _force_key(self, box, cmap):
        ax = self.fig.add_axes(box)
        img = ax.imshow(_bar_colors(cmap, 0.0, 1.0, clim=(-0.25, 1.0)), aspect="auto",
                        extent=(0, 1, 0, 1), interpolation="nearest", animated=True)
        ax.set_yticks([])
        ax.tick_params(labelsize=0.85 * self.font, length=2, pad=1)
        ax.set_xlabel("force chains: normal force (N)", fontsize=0.9 * self.font, labelpad=1)
        return ax, img

    def _set_force_max(self, fmax):
        if self._force_ax is None:
            return
        fmax = float(fmax) if fmax and np.isfinite(fmax) and fmax > 0 else 1.0
        self._force_img.set_extent((0, fmax, 0, 1))       # the bar up to this frame's max
        self._force_ax.set_xlim(0, _nice_up(fmax))
        self._force_ax.set_ylim(0, 1)

    # -- curve panel
    def _setup_panel(self, strain_max):
        ax, f = self.ax, self.font
        ax.tick_params(labelsize=0.85 * f)
        self._cursor = ax.axvline(0.0, color="tab:red", lw=1.0, animated=True)
        if self.panel == "preparation":
            ax.set_yscale("log")
            ax.set_xlabel("cycles in this phase", fontsize=0.9 * f, labelpad=1)
            ax.set_ylabel("relative value", fontsize=0.9 * f, labelpad=1)
            self._lines = {}
            self._targets = {}
        else:
            self.ax2 = ax.twinx()
            self.ax2.tick_params(labelsize=0.85 * f)
            (self._q,) = ax.plot([], [], color="tab:blue", lw=1.4, label="q", animated=True)
            (self._ev,) = self.ax2.plot([], [], color="tab:green", lw=1.2, ls="--",
                                        label=r"$\varepsilon_v$", animated=True)
            ax.set_xlabel("axial strain (%)", fontsize=0.9 * f, labelpad=1)
            ax.set_ylabel("q = s_axial - s_lateral (kPa)", fontsize=0.9 * f, color="tab:blue", labelpad=1)
            self.ax2.set_ylabel("volumetric strain (%)", fontsize=0.9 * f, color="tab:green", labelpad=1)
            if strain_max:
                ax.set_xlim(0, 100 * float(strain_max))

    def _update_panel(self, curve, cursor):
        ax = self.ax
        if self.panel == "preparation":
            x = np.asarray(curve["x"], float)
            for i, (name, y) in enumerate(curve["series"].items()):
                y = np.asarray(y, float)
                y = np.where(np.isfinite(y) & (y > 0), y, np.nan)
                if name not in self._lines:
                    color = f"C{i}"
                    (self._lines[name],) = ax.plot([], [], color=color, lw=1.3, label=name,
                                                   animated=True)
                    target = curve.get("targets", {}).get(name)
                    if target:
                        self._targets[name] = ax.axhline(target, color=color, lw=0.9, ls="--")
                    ax.legend(loc="upper right", fontsize=0.8 * self.font, frameon=False)
                self._lines[name].set_data(x, y)
            finite = [np.nanmin(l.get_ydata()) for l in self._lines.values()
                      if np.isfinite(l.get_ydata()).any()]
            tops = [np.nanmax(l.get_ydata()) for l in self._lines.values()
                    if np.isfinite(l.get_ydata()).any()]
            lows = finite + [t.get_ydata()[0] for t in self._targets.values()]
            if lows and tops:      # whole decades
                ax.set_ylim(10.0 ** np.floor(np.log10(0.5 * min(lows))),
                            10.0 ** np.ceil(np.log10(2.0 * max(tops + lows))))
            ax.set_xlim(0, _nice_up(max(float(x.max()) if len(x) else 1.0, 1.0)))
        else:
            x = 100 * np.asarray(curve["x"], float)
            q = 1e-3 * np.asarray(curve["q"], float)
            ev = 100 * np.asarray(curve["ev"], float)
            self._q.set_data(x, q)
            self._ev.set_data(x, ev)
            for a, y in ((ax, q), (self.ax2, ev)):
                if len(y):
                    a.set_ylim(*_nice_range(np.min(y), np.max(y)))
            if ax.get_autoscalex_on() and len(x):
                ax.set_xlim(0, _nice_up(max(float(x.max()), 1e-6)))
            cursor = 100 * cursor if cursor is not None else None
        if cursor is not None:
            self._cursor.set_xdata([cursor, cursor])

    # -- compose
    def compose(self, scene_img, *, title=None, force_max=None, curve=None, cursor=None) -> np.ndarray:
        """The composed frame, ``(height, width, 3)`` uint8, of ``size = (width, height)``.

        scene_img: the rendered scene, of ``scene_size``; force_max: the largest normal
        force drawn (N; the force key's range); curve: for a ``'preparation'`` panel
        ``{'x': cycles, 'series': {name: values}, 'targets': {name: target}}``, for a
        ``'test'`` panel ``{'x': axial strain, 'q': Pa, 'ev': volumetric strain}``;
        cursor: the current x (cycles, or axial strain).
        """
        img = np.asarray(scene_img)
        if img.shape[:2] != self.scene_size[::-1]:
            raise ValueError(f"scene image is {img.shape[1]}x{img.shape[0]}, the layout expects "
                             f"{self.scene_size[0]}x{self.scene_size[1]}")
        self._title.set_text(title or "")
        self._set_force_max(force_max)
        if self.panel and curve is not None:
            self._update_panel(curve, cursor)
        self._draw()
        out = np.array(np.asarray(self.canvas.buffer_rgba())[..., :3])
        for r0, c0, pixels in self._pasted:
            out[r0:r0 + pixels.shape[0], c0:c0 + pixels.shape[1]] = pixels
        c0, r0 = self.scene_offset      # the scene's pixels untouched (no resampling)
        out[r0:r0 + img.shape[0], c0:c0 + img.shape[1]] = img[..., :3]
        return out


    def _limits(self):
        axes = [a for a in self.fig.axes]
        return tuple((tuple(a.get_xlim()), tuple(a.get_ylim()), len(a.lines), len(a.texts))
                     for a in axes)

    def _draw(self):
        """Blitting: the axes, ticks and keys are drawn again only when a limit changed;
        otherwise the saved background is restored and only the curves, cursor, title and
        force bar (the animated artists) are drawn on it."""
        limits = self._limits()
        if self._background is None or limits != self._drawn_limits:
            self.canvas.draw()                     # everything but the animated artists
            self._background = self.canvas.copy_from_bbox(self.fig.bbox)
            self._drawn_limits = limits
        else:
            self.canvas.restore_region(self._background)
        for a in self.fig.get_children() + [c for ax in self.fig.axes for c in ax.get_children()]:
            if getattr(a, "get_animated", lambda: False)() and a.get_visible():
                self.fig.draw_artist(a)


def save_snapshot(path, scene_img, *, title=None, force_max=None, orientation_key=True,
                  force_key=True):
    """A scene image with its title in a margin and its colour keys, written as a PNG."""
    from ._atomic import save_png
    layout = FrameLayout(np.asarray(scene_img).shape[1::-1], orientation_key=orientation_key,
                         force_key=force_key and force_max is not None)
    return save_png(path, layout.compose(scene_img, title=title, force_max=force_max))
