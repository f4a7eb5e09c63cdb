"""Cost of the sample preparation (phases 1-4) against the affine pre-compaction speed.

    python -m benchmarks.bench_preparation [--grains 500] [--a2 3.0] [--speeds 0 0.05 0.2]
        [--seed 0] [--threads 2] [--json]

For each `protocol.affine_speed` (0: servo walls only) it runs `prepare_sample` on the
same scene in a subprocess of its own and prints one table row: cycles and wall time of
the disk compaction and of the clump confinement, porosity and coordination number of
the equilibrated sample. See docs/protocol_speed.md.
"""
import argparse
import json
import subprocess
import sys

_WORKER = """
import json, sys, time
from taichi_dem import measure
from taichi_dem.scene import Scene
from taichi_dem.biaxial import prepare_sample
scene = Scene.from_dict(json.loads(sys.argv[1]))
t0 = time.perf_counter()
s = prepare_sample(scene)
e = s.engine
print("RESULT " + json.dumps(dict(cycles=s.cycles, timings=s.timings,
      porosity=measure.porosity(e), coordination=2 * len(measure.grain_pairs(e)) / e.nb,
      wall_s=time.perf_counter() - t0)))
"""


def run(scene):
    out = subprocess.run([sys.executable, "-c", _WORKER, json.dumps(scene)], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(next(l for l in out.splitlines() if l.startswith("RESULT "))[7:])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grains", type=int, default=500)
    ap.add_argument("--a2", type=float, default=3.0)
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.0, 0.05, 0.2])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    rows = []
    for speed in a.speeds:
        scene = {"grains": {"n": a.grains, "a2": a.a2, "case": 1},
                 "numerics": {"threads": a.threads},
                 "protocol": {"seed": a.seed, "affine_speed": speed}}
        rows.append(dict(affine_speed=speed, **run(scene)))
    if a.json:
        print(json.dumps(rows, indent=1))
        return
    print(f"{a.grains} grains, a2 = {a.a2}, case 1, seed {a.seed}, {a.threads} threads\n")
    print("| affine_speed (m/s) | compaction cycles | compaction s | confinement cycles "
          "| confinement s | porosity | Z |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        c, t = r["cycles"], r["timings"]
        print(f"| {r['affine_speed']:g} | {c['compaction']} | {t['compaction_s']:.1f} "
              f"| {c['confinement']} | {t['confinement_s']:.1f} | {r['porosity']:.4f} "
              f"| {r['coordination']:.2f} |")


if __name__ == "__main__":
    main()
