"""A dense, contacting clump packing for the rigid-clump race (cheap, cached).

``lammps_peer.clump_packing`` gives the paper's step-3 state: clumps inscribed in the
disks of a jammed packing, shrunk so that nothing touches, at a solid fraction of about
phi/a2. It has no contacts, so a race on it measures integration, walls and the member
neighbour list only. Here that state is re-confined with our engine (protocol step 4,
simplified): the four walls are servoed to ``stress`` (default 50 kPa) with local damping
0.7, no friction and a wall speed cap of 0.5 m/s, until every wall stress is within 5 %
of the target and the unbalanced force ratio is below 1e-2 (or ``max_cycles``). The
grains carry LAMMPS's masses and inertias (``engine_peer.clump_masses_lammps``) so the
LAMMPS race runs the same bodies. The result gets the disk scene's initial velocities
(speed 1e-3 m/s in random directions, no spin) and is returned in
``clump_packing``'s format (member pos, radius, mol, vel; box = final wall positions;
grain_pos, grain_radius, grain_angle, grain_vel, ...).

Cached as ``benchmarks/cache/dense_clumps_n{n}_s{seed}_a{a2}_p{stress}.npz``.

    python -m benchmarks.dense_clumps [--grains 2000] [--seed 0] [--stress 5e4]

This is a benchmark sample, not the paper's preparation (no friction during
compaction, loose equilibrium criterion).
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from benchmarks.packing import CACHE_DIR


def _cache_path(n, seed, a2, stress):
    return Path(CACHE_DIR) / f"dense_clumps_n{n}_s{seed}_a{a2:g}_p{stress:g}.npz"


def dense_clump_packing(n_grains=2000, seed=0, stress=5e4, a2=1.56, max_cycles=60000,
                        threads=None, verbose=False):
    path = _cache_path(n_grains, seed, a2, stress)
    if path.exists():
        z = np.load(path, allow_pickle=False)
        d = {k: z[k] for k in z.files}
        for k in ("n_grains", "n_members"):
            d[k] = int(d[k])
        d["box"] = tuple(float(b) for b in d["box"])
        d["a2"] = float(d["a2"])
        return d
    from benchmarks import lammps_peer as lp
    from benchmarks.engine_peer import (DENSITY, KN, THICKNESS, clump_masses_lammps,
                                        lammps_clump_template, material)
    from taichi_dem.assembly import Assembly
    from taichi_dem.engine import Engine
    from taichi_dem.scene import Numerics
    from taichi_dem import measure, protocol

    off1, rad1 = lammps_clump_template(a2, 20)
    pk = lp.clump_packing(n_grains, seed, a2, template=(off1, rad1))
    mg, inertia, com = clump_masses_lammps(pk)
    m = int(pk["n_members"])
    rg = np.asarray(pk["grain_radius"], float)
    ang = np.asarray(pk["grain_angle"], float)
    offsets = (off1[None] * rg[:, None, None]).reshape(-1, 2)
    radii = (rad1[None] * rg[:, None]).reshape(-1)
    asm = Assembly(x=com, angle=ang, mass=mg, inertia=inertia, area=math.pi * rg ** 2,
                   disk_body=np.repeat(np.arange(n_grains), m), disk_offset=offsets,
                   disk_radius=radii)
    dt = 0.1 * math.sqrt(mg.min() / KN)
    num = Numerics(dt=dt, damping=0.7, skin=1.0, update_every=0, threads=threads)
    e = Engine(asm, pk["box"], material(), num)
    e.set_friction(mu=0.0, wall_mu=0.0)
    t0 = time.time()

    def progress(c, err, still):
        if verbose:
            print(f"  cycle {c}: wall stress error {err:.3f}, force ratio {still:.3g} "
                  f"({time.time() - t0:.0f} s)", flush=True)

    try:
        cycles = protocol.confine(e, stress, max_speed=0.5, tolerance=0.05, force_ratio=1e-2,
                                  max_cycles=max_cycles, chunk=2000, progress=progress)
        converged = True
    except protocol.ConvergenceError:
        cycles, converged = e.cycle, False
    box = measure.box(e)
    x = e.x.to_numpy().astype(float)
    angle = e.angle.to_numpy().astype(float)
    rng = np.random.default_rng(seed + 104729)
    th = rng.uniform(0, 2 * np.pi, n_grains)
    gv = 1e-3 * np.column_stack([np.cos(th), np.sin(th)])
    c, s = np.cos(angle), np.sin(angle)
    ox = (c[:, None] * off1[None, :, 0] - s[:, None] * off1[None, :, 1]) * rg[:, None]
    oy = (s[:, None] * off1[None, :, 0] + c[:, None] * off1[None, :, 1]) * rg[:, None]
    pos = np.stack([x[:, 0, None] + ox, x[:, 1, None] + oy], -1).reshape(-1, 2)
    area = (box[1] - box[0]) * (box[3] - box[2])
    d = dict(pos=pos, radius=radii, vel=np.repeat(gv, m, axis=0),
             mol=np.repeat(np.arange(1, n_grains + 1), m), box=np.array(box),
             grain_pos=x, grain_radius=rg, grain_angle=angle, grain_vel=gv,
             grain_omega=np.zeros(n_grains), shrink=float(pk["shrink"]), n_grains=n_grains,
             n_members=m, a2=a2, stress=stress, cycles=cycles, converged=converged,
             solid_fraction=float(np.sum(math.pi * rg ** 2) / area),
             grain_coordination=float(measure.coordination(e)),
             wall_stress=np.array([measure.wall_stress(e)[k] for k in ("xx", "yy")]),
             seconds=time.time() - t0)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, **d)
    d["box"] = tuple(box)
    del DENSITY, THICKNESS
    return d


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grains", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--stress", type=float, default=5e4)
    ap.add_argument("--max-cycles", type=int, default=60000)
    a = ap.parse_args()
    d = dense_clump_packing(a.grains, a.seed, a.stress, max_cycles=a.max_cycles, verbose=True)
    print({k: v for k, v in d.items() if np.ndim(v) == 0 or k in ("box", "wall_stress")})
