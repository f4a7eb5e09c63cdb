"""Time an offscreen snapshot of a 2000-grain, 64,000-disk scene at 1600x800.

Run: ``python -m viz.bench_render [--grains 2000] [--disks 32] [--size 1600 800] [--repeat 5]``

The scene is synthetic (no engine needed): elliptical clumps of ``--disks`` member disks on a
jittered lattice in a 2:1 box, coloured by orientation, with ellipse outlines and a force
chain per neighbouring pair.  Prints the first-frame time (includes creating the offscreen
context) and the median of the following frames, with and without outlines and chains.
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def synthetic_clumps(n_grains=2000, n_disks=32, a2=3.0, R=1.0e-3, seed=0):
    """A synthetic scene of clumps on a jittered lattice in a 2:1 box.

    Returns a dict with ``disk_xy, disk_r, disk_grain, box, ellipses, contacts, angle``.
    Member disks sit along the major axis, radii following the ellipse's half-thickness.
    """
    rng = np.random.default_rng(seed)
    a = np.sqrt(a2)
    A, B = a * R, R / a
    ny = int(np.ceil(np.sqrt(n_grains / 2)))
    nx = int(np.ceil(n_grains / ny))
    pitch = 2.2 * R
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    centre = (np.column_stack([ix.ravel(), iy.ravel()])[:n_grains] + 0.5) * pitch
    centre += rng.normal(scale=0.05 * R, size=centre.shape)
    angle = rng.uniform(0, np.pi, n_grains)
    # members: positions along the major axis, radius = half-thickness of the ellipse there
    u = np.linspace(-1, 1, n_disks + 2)[1:-1] * (A - 0.6 * B)
    rm = np.maximum(B * np.sqrt(np.clip(1 - (u / A) ** 2, 0, 1)), 0.3 * B)
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    disk_xy = np.stack([centre[:, 0, None] + c * u, centre[:, 1, None] + s * u], axis=-1).reshape(-1, 2)
    disk_r = np.tile(rm, n_grains)
    disk_grain = np.repeat(np.arange(n_grains), n_disks)
    box = (0.0, nx * pitch, 0.0, ny * pitch)
    # contacts: right and upper lattice neighbours
    idx = -np.ones((ny, nx), dtype=int)
    idx.ravel()[:n_grains] = np.arange(n_grains)
    pairs = [np.column_stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()]),
             np.column_stack([idx[:-1, :].ravel(), idx[1:, :].ravel()])]
    pairs = np.vstack(pairs)
    pairs = pairs[(pairs >= 0).all(axis=1)]
    fn = rng.exponential(1.0, len(pairs))
    contacts = {"centre_a": centre[pairs[:, 0]], "centre_b": centre[pairs[:, 1]], "fn": fn}
    ellipses = {"centre": centre, "A": np.full(n_grains, A), "B": np.full(n_grains, B), "angle": angle}
    return dict(disk_xy=disk_xy, disk_r=disk_r, disk_grain=disk_grain, box=box,
                ellipses=ellipses, contacts=contacts, angle=angle)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grains", type=int, default=2000)
    ap.add_argument("--disks", type=int, default=32)
    ap.add_argument("--size", type=int, nargs=2, default=(1600, 800))
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    from viz.render import SnapshotRenderer

    t_import = time.perf_counter() - t0
    sc = synthetic_clumps(args.grains, args.disks)
    base = dict(disk_xy=sc["disk_xy"], disk_r=sc["disk_r"], disk_grain=sc["disk_grain"],
                box=sc["box"], orientation=sc["angle"])
    full = dict(base, ellipses=sc["ellipses"], contacts=sc["contacts"])
    print(f"scene: {args.grains} grains, {len(sc['disk_r'])} disks, {len(sc['contacts']['fn'])} chains, "
          f"{args.size[0]}x{args.size[1]} px; import pyvista {t_import:.2f} s")

    with SnapshotRenderer(size=tuple(args.size)) as r:
        t = time.perf_counter()
        r.frame(**base)
        print(f"first frame (creates the offscreen context): {time.perf_counter() - t:.3f} s")
        for name, scene in (("disks by orientation", base), ("+ outlines + chains", full)):
            times = []
            for _ in range(args.repeat):
                t = time.perf_counter()
                r.frame(**scene)
                times.append(time.perf_counter() - t)
            print(f"{name}: median {statistics.median(times):.3f} s per frame (to NumPy)")
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            r.save(Path(d) / "snap.png", **full)
            print(f"+ PNG write: {time.perf_counter() - t:.3f} s")


if __name__ == "__main__":
    main()
