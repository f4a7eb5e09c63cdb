"""A dense clump scene built in no time: 700 clumps of a2 = 3.0 (22,400 member disks,
case 2) on a rectangular lattice whose neighbours overlap by 3 % of the clump extent,
walls overlapping the outer rows, small random velocities and spins. Every loop of
the engine runs in parallel on it (more than 20,000 member disks) and it has grain
contacts (about 3,000 member contacts, Eq. 1 groups of several) and wall contacts
from the first cycle: the scene of `tests/test_threads.py` and `interleave.py lattice`.
"""
import numpy as np


def lattice_clumps(cols=20, rows=35, a2=3.0, disks=32, radius=1e-3, seed=4):
    """(Assembly, box) of cols x rows clumps."""
    from taichi_dem import Assembly
    from taichi_dem.clump_shape import make_clump
    shape = make_clump(a2, disks, radius)
    ext = np.max(np.abs(shape.offsets) + shape.radii[:, None], axis=0)   # half extents, m
    rng = np.random.default_rng(seed)
    step = 0.97 * 2 * ext
    ix, iy = np.meshgrid(np.arange(cols), np.arange(rows), indexing="ij")
    x = np.stack([ix.ravel() * step[0], iy.ravel() * step[1]], axis=1)
    x += rng.normal(0, 0.01 * ext.min(), x.shape)
    n = len(x)
    a = Assembly.clumps(x, rng.normal(0, 0.01, n), [shape], np.zeros(n, int))
    a.v[:] = rng.normal(0, 0.01, (n, 2))
    a.w[:] = rng.normal(0, 5.0, n)
    lo, hi = x.min(axis=0) - 0.98 * ext, x.max(axis=0) + 0.98 * ext
    return a, (lo[0], hi[0], lo[1], hi[1])
