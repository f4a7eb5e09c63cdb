"""Shared set-ups for the tests: small compacted packings, rasters of unions of disks."""
import math

import numpy as np

from taichi_dem import Assembly, Engine, Material, Numerics, generate, measure, protocol


def contact_set(e):
    """Set of (i, j) member-disk pairs the engine has in contact."""
    pc = measure.pair_contacts(e)
    return set(zip(pc["i"].tolist(), pc["j"].tolist()))


def brute_force_pairs(pos, radius, body=None, reach=0.0):
    """Set of (i, j), i < j, of disks closer than r_i + r_j + reach (all pairs, NumPy)."""
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    close = d < radius[:, None] + radius[None, :] + reach
    if body is not None:
        close &= body[:, None] != body[None, :]
    i, j = np.nonzero(np.triu(close, 1))
    return set(zip(i.tolist(), j.tolist()))


def loose_disks(n=150, seed=1):
    """An engine holding `n` frictionless disks of a random cloud (solid fraction 0.35),
    walls fixed."""
    rng = np.random.default_rng(seed)
    r = generate.size_mix(n, 1e-3, rng)
    x, box = generate.random_cloud(r, 2.0, 0.35, rng)
    return Engine(Assembly.disks(x, r), box, Material(mu=0.0), Numerics())


def compacted_disks(n=300, seed=1, stress=1e5, material=None, numerics=None, **confine):
    """An engine holding `n` frictionless disks servo-compacted to `stress` (Pa)."""
    rng = np.random.default_rng(seed)
    r = generate.size_mix(n, 1e-3, rng)
    x, box = generate.random_cloud(r, 2.0, 0.35, rng)
    e = Engine(Assembly.disks(x, r), box, material or Material(mu=0.0), numerics or Numerics())
    protocol.confine(e, stress, max_speed=0.5, **confine)
    return e


def raster(centres, radii, n_pix=1400, pad=0.02):
    """Pixel-centre rasterisation of a union of disks: mask, pixel size, pixel centres."""
    centres = np.asarray(centres, float)
    radii = np.asarray(radii, float)
    lo = (centres - radii[:, None]).min(axis=0) - pad
    hi = (centres + radii[:, None]).max(axis=0) + pad
    h = float(max(hi - lo)) / n_pix
    xs = lo[0] + h * (np.arange(int(math.ceil((hi[0] - lo[0]) / h))) + 0.5)
    ys = lo[1] + h * (np.arange(int(math.ceil((hi[1] - lo[1]) / h))) + 0.5)
    X, Y = np.meshgrid(xs, ys, indexing="xy")
    mask = np.zeros(X.shape, bool)
    for (cx, cy), r in zip(centres, radii):
        mask |= (X - cx) ** 2 + (Y - cy) ** 2 <= r * r
    return mask, h, X, Y


def raster_measures(centres, radii, n_pix=1400):
    """Area, centroid and polar moment of a union of disks by rasterisation.

    The error is of the order of (perimeter * pixel size) / area, about 1e-4 relative at
    1400 pixels across a clump, far below the 0.5 % tolerance used below.
    """
    mask, h, X, Y = raster(centres, radii, n_pix)
    w = h * h
    area = mask.sum() * w
    cx = (X[mask].sum() * w) / area
    cy = (Y[mask].sum() * w) / area
    J = (((X[mask] - cx) ** 2 + (Y[mask] - cy) ** 2).sum() + mask.sum() * h * h / 6.0) * w
    return area, np.array([cx, cy]), J
