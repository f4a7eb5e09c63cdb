"""Cost of the sample preparation (phases 1-4) against its relaxation and the affine
pre-compaction speed.

    python -m benchmarks.bench_preparation [--grains 500] [--a2 3.0] [--case 1]
        [--shape clump] [--relaxations damped fire] [--speeds 0] [--skins 0.3]
        [--seed 0] [--threads 2] [--json]

For each `protocol.relaxation`, `protocol.affine_speed` (0: servo walls only; the damped
protocol's: FIRE's loose stage is `fire_affine_speed`, the scene's default) and
`numerics.skin` (the Verlet skin, fraction of the smallest member radius) it runs
`prepare_sample` on the same scene in a subprocess of its own and prints one table row:
cycles and wall time of each phase (compaction of the disks, closing across the grains
in cases 2 and 3, confinement), the time per cycle, the grains' pair-list rebuilds
(closing and confinement), and the equilibrated sample's porosity, coordination number
and orientation order S. See docs/protocol_speed.md.
"""
import argparse
import json
import subprocess
import sys

_WORKER = """
import json, sys, time
from taichi_dem import measure
from taichi_dem.fabric import orientation_order
from taichi_dem.scene import Scene
from taichi_dem.biaxial import prepare_sample
scene = Scene.from_dict(json.loads(sys.argv[1]))
t0 = time.perf_counter()
s = prepare_sample(scene)
e = s.engine
order = orientation_order(e.angle.to_numpy(), scene.grains.case)[0] if e.nb else 0.0
print("RESULT " + json.dumps(dict(cycles=s.cycles, timings=s.timings,
      porosity=measure.porosity(e), coordination=2 * len(measure.grain_pairs(e)) / e.nb,
      order=order, rebuilds=e.rebuilds, wall_s=time.perf_counter() - t0)))
"""
PHASES = ("compaction", "closing", "confinement")


def run(scene):
    out = subprocess.run([sys.executable, "-c", _WORKER, json.dumps(scene)], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(next(l for l in out.splitlines() if l.startswith("RESULT "))[7:])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grains", type=int, default=500)
    ap.add_argument("--a2", type=float, default=3.0)
    ap.add_argument("--case", type=int, default=1)
    ap.add_argument("--shape", default="clump")
    ap.add_argument("--relaxations", nargs="+", default=["damped", "fire"])
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.0])
    ap.add_argument("--skins", type=float, nargs="+", default=[0.3])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    rows = []
    for relaxation in a.relaxations:
        for speed in a.speeds:
            for skin in a.skins:
                scene = {"grains": {"n": a.grains, "a2": a.a2, "case": a.case, "shape": a.shape},
                         "numerics": {"threads": a.threads, "skin": skin},
                         "protocol": {"seed": a.seed, "affine_speed": speed,
                                      "relaxation": relaxation}}
                rows.append(dict(relaxation=relaxation, affine_speed=speed, skin=skin,
                                 **run(scene)))
    if a.json:
        print(json.dumps(rows, indent=1))
        return
    print(f"{a.grains} {a.shape}s, a2 = {a.a2}, case {a.case}, seed {a.seed}, "
          f"{a.threads} threads; per phase: cycles / s\n")
    print("| relaxation | affine_speed (m/s) | skin | compaction | closing | confinement | total cycles "
          "| total s | ms per cycle | rebuilds | porosity | Z | S |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        c, t = r["cycles"], r["timings"]
        cells = [f"{c[p]:,} / {t[p + '_s']:.1f}" if p in c else "-" for p in PHASES]
        total = sum(c.values())
        seconds = sum(t.get(p + "_s", 0.0) for p in PHASES)
        print(f"| {r['relaxation']} | {r['affine_speed']:g} | {r['skin']:g} | " + " | ".join(cells) +
              f" | {total:,} | {seconds:.1f} | {1e3 * seconds / total:.3f} | {r['rebuilds']:,} "
              f"| {r['porosity']:.4f} "
              f"| {r['coordination']:.2f} | {r['order']:.3f} |")


if __name__ == "__main__":
    main()
