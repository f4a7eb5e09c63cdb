"""Shared set-ups for the engine tests: small compacted packings."""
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


def compacted_disks(n=300, seed=1, stress=1e5, material=None, numerics=None, **confine):
    """An engine holding `n` frictionless disks servo-compacted to `stress` (Pa)."""
    rng = np.random.default_rng(seed)
    r = generate.size_mix(n, 1e-3, rng)
    x, box = generate.random_cloud(r, 2.0, 0.35, rng)
    e = Engine(Assembly.disks(x, r), box, material or Material(mu=0.0), numerics or Numerics())
    protocol.confine(e, stress, max_speed=0.5, **confine)
    return e
