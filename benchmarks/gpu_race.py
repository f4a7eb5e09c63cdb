"""For a GPU machine: engine speed and float32 / float64 agreement on one arch, disks
from 64,000 to about 1,000,000.

    python -m benchmarks.gpu_race [--arch cuda] [--sizes 64000 256000 1024000]
        [--precision float64 float32] [--steps 400] [--check-steps 2000] [--json FILE]

Scenes: the 64,000-disk benchmark packing (`benchmarks.packing`, phi = 0.85, cached)
tiled k x k (256,000: 2 x 2; 1,024,000: 4 x 4; the seams where the walls were are
slightly looser), the benchmark's time step (0.1 sqrt(m_min / kN)), friction 0.45, no
damping, fixed walls. Per size and precision: Engine construction (compiles) + 100
untimed steps, then `--steps` timed steps (M disk-steps/s, `ti.sync()` around), then the
physics check: mean contact stress and kinetic energy after `--check-steps` steps
from the same state, float32 against float64 (the race's tolerances: stress 1e-3, KE
1e-2). Everything in one process, the precisions one after another (one `ti.init`
each).
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np


def tiled_packing(n, base=64000, seed=0):
    """(pos, radius, vel, box, dt, skin) with about n disks: the `base` packing tiled."""
    from benchmarks.bench_engine import default_phi
    from benchmarks.engine_peer import disk_scene
    pk, dt, skin = disk_scene(base, seed, default_phi(base))
    pos, rad, vel = (np.asarray(pk[k], float) for k in ("pos", "radius", "vel"))
    x0, x1, y0, y1 = pk["box"]
    k = max(1, int(round(math.sqrt(n / len(rad)))))
    w, h = x1 - x0, y1 - y0
    shifts = [(i * w, j * h) for i in range(k) for j in range(k)]
    pos = np.concatenate([pos + s for s in shifts])
    rad, vel = np.tile(rad, k * k), np.tile(vel, (k * k, 1))
    return pos, rad, vel, (x0, x0 + k * w, y0, y0 + k * h), dt, skin


def run(arch, precision, data, steps):
    from taichi_dem import Assembly, Engine, Numerics
    from benchmarks.engine_peer import DENSITY, THICKNESS, material
    from benchmarks.engine_peer import spatial_order
    import taichi as ti
    pos, rad, vel, box, dt, skin = data
    order = spatial_order(pos, 2 * rad.max() + skin, box)
    a = Assembly.disks(pos[order], rad[order], DENSITY, THICKNESS, v=vel[order])
    t0 = time.perf_counter()
    e = Engine(a, box, material(), Numerics(dt=dt, damping=0.0, precision=precision, arch=arch,
                                            skin=skin / rad.min(), update_every=0))
    e.step(100)
    ti.sync()
    warm = time.perf_counter() - t0
    t0 = time.perf_counter()
    e.step(steps)
    ti.sync()
    rate = len(rad) * steps / (time.perf_counter() - t0) / 1e6
    return e, dict(arch=e.arch, precision=precision, disks=len(rad), warmup_s=warm,
                   M_disk_steps_per_s=rate, rebuilds=e.rebuilds)


def check(arch, precision, data, check_steps):
    """Mean contact stress and kinetic energy after check_steps from the packing."""
    from taichi_dem import Assembly, Engine, Numerics, measure
    from benchmarks.engine_peer import DENSITY, THICKNESS, material
    pos, rad, vel, box, dt, skin = data
    a = Assembly.disks(pos, rad, DENSITY, THICKNESS, v=vel)
    e = Engine(a, box, material(), Numerics(dt=dt, damping=0.0, precision=precision, arch=arch,
                                            skin=skin / rad.min(), update_every=0))
    e.step(check_steps)
    s = measure.contact_stress(e, include_walls=False)
    v = e.v.to_numpy().astype(float)
    w = e.w.to_numpy().astype(float)
    ke = 0.5 * float(np.sum(e.mass.to_numpy() * (v ** 2).sum(1)) +
                     np.sum(e.inertia.to_numpy() * w ** 2))
    return dict(stress=0.5 * float(np.trace(s)), ke=ke)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--arch", default="cuda")
    ap.add_argument("--sizes", type=int, nargs="+", default=[64000, 256000, 1024000])
    ap.add_argument("--precision", nargs="+", default=["float64", "float32"])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--check-steps", type=int, default=2000)
    ap.add_argument("--check-sizes", type=int, nargs="*", default=[64000])
    ap.add_argument("--base", type=int, default=64000, help="packing that is tiled")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    rows, checks = [], {}
    for n in a.sizes:
        data = tiled_packing(n, a.base)
        for p in a.precision:
            _, row = run(a.arch, p, data, a.steps)
            rows.append(row)
            print(json.dumps(row), flush=True)
            if n in a.check_sizes:
                checks[(n, p)] = check(a.arch, p, data, a.check_steps)
                print(json.dumps(dict(disks=n, precision=p, **checks[(n, p)])), flush=True)
    verdicts = []
    for n in a.check_sizes:
        if (n, "float64") in checks and (n, "float32") in checks:
            f64, f32 = checks[(n, "float64")], checks[(n, "float32")]
            rel = {k: abs(f32[k] - f64[k]) / abs(f64[k]) for k in ("stress", "ke")}
            verdicts.append(dict(disks=n, rel=rel, passes=rel["stress"] < 1e-3 and rel["ke"] < 1e-2))
            print(json.dumps(verdicts[-1]), flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(dict(rows=rows, checks=[dict(disks=n, precision=p, **v)
                                              for (n, p), v in checks.items()],
                           verdicts=verdicts), fh, indent=1)


if __name__ == "__main__":
    main()
