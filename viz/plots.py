"""Matplotlib figures of the paper, from plain arrays (no files read).

Each function returns a :class:`matplotlib.figure.Figure` (built without pyplot: no global
state, nothing to close, safe in worker threads) and, given ``path``, also writes it as a
PNG of exactly ``size = (width, height)`` pixels, atomically.

=========================  ======================================================  ========
function                   what                                                    paper
=========================  ======================================================  ========
:func:`plot_rose`          polar histogram of contact-normal angles, P(theta)      Fig. 8b
:func:`plot_angle_histogram`  P(theta_a) or P(theta_b), with analytic densities    Figs. 6, 7a, 9
:func:`plot_branch_length` normalised branch-length histogram, with models         Fig. 7b
:func:`plot_stress_strain` deviatoric stress q and volumetric strain vs axial      Fig. 10
:func:`plot_vs_a2`         any quantity against a2, one marked series per case     Figs. 11-14
=========================  ======================================================  ========

Models (analytic curves) are given as a callable ``f(x) -> density`` evaluated on a fine
grid, or as a pair of arrays ``(x, y)``; several as a dict ``{label: model}``.  Angles are in
radians everywhere in the arguments.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ._atomic import atomic_path

__all__ = [
    "plot_rose",
    "plot_angle_histogram",
    "plot_branch_length",
    "plot_stress_strain",
    "plot_vs_a2",
    "plot_porosity_vs_a2",
    "plot_moduli_vs_a2",
    "save_figure",
]

MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
DPI = 100


def _figure(size, polar=False):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    w, h = int(size[0]), int(size[1])
    fig = Figure(figsize=(w / DPI, h / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="polar" if polar else None)
    return fig, ax


def save_figure(fig, path) -> Path:
    """Write ``fig`` as a PNG of its exact pixel size, atomically."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=fig.dpi)
    return Path(path)


def _finish(fig, path, title=None):
    if title:
        fig.axes[0].set_title(title)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def _models(model):
    """None | callable | (x, y) | {label: callable or (x, y)} -> {label: model}."""
    if model is None:
        return {}
    if isinstance(model, Mapping):
        return dict(model)
    return {"model": model}


def _curve(model, x):
    if callable(model):
        return x, np.asarray(model(x), dtype=float) * np.ones_like(x)
    mx, my = model
    return np.asarray(mx, dtype=float), np.asarray(my, dtype=float)


def _datasets(data, label):
    if isinstance(data, Mapping):
        return {k: np.asarray(v, dtype=float).reshape(-1) for k, v in data.items()}
    return {label: np.asarray(data, dtype=float).reshape(-1)}


# --------------------------------------------------------------------------- rose
def plot_rose(theta, weights=None, bins=36, model=None, *, symmetric=True, label="DEM",
              color="tab:blue", path=None, size=(600, 600), title=None):
    """Rose diagram of contact-normal angles: the density P(theta) on [0, 2 pi).

    theta: contact-normal angles (radians).  weights: optional per-contact weights (e.g.
    ``fn`` for a force rose).  symmetric: count each normal also as ``theta + pi`` (a contact
    has no direction), so P is pi-periodic and integrates to 1 over the circle.
    model: ``P(theta)`` callable, ``(theta, P)`` arrays, or a dict of them, drawn as lines
    (e.g. paper Eq. 3, ``lambda t: (1 - phi*np.cos(2*t)) / (2*np.pi)``).
    """
    theta = np.mod(np.asarray(theta, dtype=float).reshape(-1), 2 * np.pi)
    w = np.ones_like(theta) if weights is None else np.asarray(weights, dtype=float).reshape(-1)
    if len(w) != len(theta):
        raise ValueError(f"weights has {len(w)} rows, theta {len(theta)}")
    if symmetric:
        theta = np.concatenate([theta, np.mod(theta + np.pi, 2 * np.pi)])
        w = np.concatenate([w, w])
    edges = np.linspace(0.0, 2 * np.pi, int(bins) + 1)
    hist, _ = np.histogram(theta, bins=edges, weights=w)
    width = edges[1] - edges[0]
    total = hist.sum()
    dens = hist / (total * width) if total > 0 else hist.astype(float)

    fig, ax = _figure(size, polar=True)
    ax.bar(0.5 * (edges[:-1] + edges[1:]), dens, width=width, bottom=0.0, color=color,
           alpha=0.6, edgecolor="k", linewidth=0.4, label=label)
    t = np.linspace(0.0, 2 * np.pi, 721)
    for i, (name, m) in enumerate(_models(model).items()):
        x, y = _curve(m, t)
        ax.plot(x, y, color=f"C{(i + 1) % 10}", lw=2, label=name)
    ax.set_rlabel_position(112.5)
    if model is not None or title:
        ax.legend(loc="upper right", bbox_to_anchor=(1.12, 1.12), fontsize="small")
    return _finish(fig, path, title)


# --------------------------------------------------------------------------- histograms
def _histogram_plot(data, *, bins, models, rng, xscale, xlabel, ylabel, label, path, size, title):
    lo, hi = float(rng[0]), float(rng[1])
    sets = _datasets(data, label)
    fig, ax = _figure(size)
    edges = np.linspace(lo, hi, int(bins) + 1)
    for i, (name, x) in enumerate(sets.items()):
        x = x[np.isfinite(x)]
        dens, _ = np.histogram(x, bins=edges, density=True) if len(x) else (np.zeros(len(edges) - 1), None)
        kw = dict(color=f"C{i % 10}", label=name)
        if i == 0:
            ax.stairs(dens, edges * xscale, fill=True, alpha=0.45, **kw)
        else:
            ax.stairs(dens, edges * xscale, lw=1.5, **kw)
    grid = np.linspace(lo, hi, 721)
    n0 = len(sets)
    for j, (name, m) in enumerate(_models(models).items()):
        xm, ym = _curve(m, grid)
        ax.plot(xm * xscale, ym, color=f"C{(n0 + j) % 10}", lw=2, ls=("-", "--", "-.", ":")[j % 4],
                label=name)
    ax.set_xlim(lo * xscale, hi * xscale)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize="small")
    return _finish(fig, path, title)


def plot_angle_histogram(theta_a, bins=36, models=None, *, range=(-np.pi / 2, np.pi / 2),
                         degrees=True, xlabel=r"$\theta_a$", label="DEM", path=None,
                         size=(640, 480), title=None):
    """Histogram (density per radian) of the grain-to-contact-plane angle theta_a or theta_b.

    theta_a: angles in radians (wrapped into ``range``, default [-pi/2, pi/2)), or a dict
    ``{label: angles}`` to compare samples (paper Fig. 6: one per a2).
    models: ``{label: P(theta) callable or (theta, P) arrays}``, e.g. ``{'Eq. 2': pdf,
    'isotropic': lambda t: np.full_like(t, 1/np.pi)}``, theta in radians.
    degrees: label the x axis in degrees (the density stays per radian).
    """
    lo, hi = float(range[0]), float(range[1])
    sets = _datasets(theta_a, label)
    sets = {k: np.mod(v - lo, hi - lo) + lo for k, v in sets.items()}
    unit = " (deg)" if degrees else " (rad)"
    return _histogram_plot(sets, bins=bins, models=models, rng=(lo, hi),
                           xscale=180 / np.pi if degrees else 1.0, xlabel=xlabel + unit,
                           ylabel="probability density (1/rad)", label=label, path=path,
                           size=size, title=title)


def plot_branch_length(l_norm, bins=30, models=None, *, range=(0.0, 1.0),
                       xlabel=r"normalised branch length $(l - l_{min})/(l_{max} - l_{min})$",
                       label="DEM", path=None, size=(640, 480), title=None):
    """Histogram (density) of normalised branch lengths, with optional model densities.

    l_norm: values in ``range`` (default [0, 1]), or a dict ``{label: values}``.
    models: ``{label: density callable or (x, density) arrays}`` (paper Fig. 7b: the Eq. 2
    prediction against the isotropic one).
    """
    return _histogram_plot(l_norm, bins=bins, models=models, rng=range, xscale=1.0,
                           xlabel=xlabel, ylabel="probability density", label=label,
                           path=path, size=size, title=title)


# --------------------------------------------------------------------------- curves
def plot_stress_strain(axial_strain, q=None, volumetric_strain=None, *, label=None,
                       percent=True, stress_scale=1e-3, stress_unit="kPa", path=None,
                       size=(800, 500), title=None):
    """Deviatoric stress q (left axis) and volumetric strain (right axis, dashed) vs axial strain.

    Either arrays ``axial_strain, q, volumetric_strain`` (strains as fractions, q in Pa), or
    ``axial_strain`` a dict ``{label: (axial_strain, q, volumetric_strain or None)}`` for
    several curves (paper Fig. 10: one per a2).  ``percent`` shows strains in %;
    ``stress_scale``/``stress_unit`` convert q (default to kPa).  Signs are drawn as given.
    The figure's axes are ``[q_axis, volumetric_axis]`` (the second only if any
    volumetric strain is given).
    """
    if isinstance(axial_strain, Mapping):
        curves = {k: tuple(v) + (None,) * (3 - len(v)) for k, v in axial_strain.items()}
    else:
        if q is None:
            raise ValueError("q is required unless axial_strain is a dict of curves")
        curves = {label: (axial_strain, q, volumetric_strain)}
    fig, ax = _figure(size)
    axv = None
    ks = 100.0 if percent else 1.0
    handles = []
    for i, (name, (ea, qq, ev)) in enumerate(curves.items()):
        ea = np.asarray(ea, dtype=float) * ks
        (h,) = ax.plot(ea, np.asarray(qq, dtype=float) * stress_scale, color=f"C{i % 10}", lw=1.8,
                       label=name if name is not None else "q")
        handles.append(h)
        if ev is not None:
            if axv is None:
                axv = ax.twinx()
            (hv,) = axv.plot(ea, np.asarray(ev, dtype=float) * ks, color=f"C{i % 10}", lw=1.4, ls="--",
                             label=(f"{name}: " if name is not None else "") + "volumetric")
            if name is None:
                handles.append(hv)
    pct = " (%)" if percent else ""
    ax.set_xlabel("axial strain" + pct)
    ax.set_ylabel(f"deviatoric stress q ({stress_unit})")
    if axv is not None:
        axv.set_ylabel("volumetric strain" + pct + " (dashed)")
    ax.set_xlim(left=0.0)
    ax.grid(alpha=0.3)
    if len(handles) > 1 or any(k is not None for k in curves):
        ax.legend(handles=handles, fontsize="small", loc="lower right")
    return _finish(fig, path, title)


def _series(v):
    if isinstance(v, Mapping):
        return (np.asarray(v["a2"], dtype=float), np.asarray(v["y"], dtype=float),
                None if v.get("yerr") is None else np.asarray(v["yerr"], dtype=float))
    v = tuple(v)
    yerr = np.asarray(v[2], dtype=float) if len(v) > 2 and v[2] is not None else None
    return np.asarray(v[0], dtype=float), np.asarray(v[1], dtype=float), yerr


def plot_vs_a2(table, ylabel, *, path=None, size=(640, 480), xlabel=r"shape factor $a^2$",
               styles=None, scale=1.0, title=None, legend_loc="best"):
    """One marked series per entry of ``table`` against a2 (paper Figs. 11-14).

    table: ``{label: (a2, y)}``, ``(a2, y, yerr)`` or ``{'a2':..., 'y':..., 'yerr':...}``,
    e.g. ``{'case 1': (a2s, phi1), 'case 2': (a2s, phi2)}`` or
    ``{'E1 DEM': ..., 'E1 kinematic': ..., 'E1 static': ...}``.  Points are joined in order
    of a2.  styles: ``{label: matplotlib kwargs}`` to override the default (marker per
    series, solid line).  scale multiplies y (and yerr), e.g. 1e-6 for MPa.
    """
    fig, ax = _figure(size)
    styles = styles or {}
    for i, (name, v) in enumerate(table.items()):
        a2, y, yerr = _series(v)
        order = np.argsort(a2, kind="stable")
        kw = dict(marker=MARKERS[i % len(MARKERS)], color=f"C{i % 10}", lw=1.5, ms=6, label=name,
                  capsize=3)
        kw.update(styles.get(name, {}))
        ax.errorbar(a2[order], y[order] * scale,
                    yerr=None if yerr is None else yerr[order] * scale, **kw)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc=legend_loc)
    return _finish(fig, path, title)


def plot_porosity_vs_a2(table, *, path=None, **kw):
    """Porosity against a2, one series per case (paper Fig. 11); see :func:`plot_vs_a2`."""
    return plot_vs_a2(table, "porosity", path=path, **kw)


def plot_moduli_vs_a2(table, *, unit="MPa", path=None, **kw):
    """Elastic moduli (given in Pa) against a2 (paper Figs. 12-14); see :func:`plot_vs_a2`.

    E.g. ``{'E1 case 2': ..., 'E2 case 2': ..., 'E1 static': ...}``.
    """
    scale = {"Pa": 1.0, "kPa": 1e-3, "MPa": 1e-6, "GPa": 1e-9}[unit]
    return plot_vs_a2(table, f"elastic modulus ({unit})", path=path, scale=scale, **kw)
