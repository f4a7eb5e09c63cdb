"""Time LAMMPS on the benchmark scenes and print a Markdown table (and JSON lines).

    python -m benchmarks.bench_lammps [--n 2000 20000 64000] [--seconds 2.5] [--repeat 2]
        [--binaries /usr/bin/lmp /work/venv/bin/lmp] [--no-clumps]

Each configuration: an untimed ``run 100`` then a timed ``run STEPS`` (LAMMPS's "Loop
time"); STEPS is chosen for about ``--seconds`` of loop time; the best of ``--repeat``
runs is reported. On a shared machine the numbers are noisy: rerun before quoting.
"""
from __future__ import annotations

import argparse
import json

from benchmarks import lammps_peer as lp
from benchmarks.packing import make_packing


def configs(info):
    yield dict(ranks=1, omp_threads=1)
    if info["mpirun"]:
        yield dict(ranks=2, omp_threads=1)
    if info["openmp"]:
        yield dict(ranks=1, omp_threads=2)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[2000, 20000, 64000])
    ap.add_argument("--seconds", type=float, default=2.5)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--binaries", nargs="+", default=None)
    ap.add_argument("--no-clumps", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--phi", type=float, default=0.84)
    a = ap.parse_args(argv)
    bins = a.binaries or [b for b in {lp.find_lammps()} if b]
    rows = []
    guess = 8e6  # disk-steps/s, refined after the first run
    for b in bins:
        info = lp.lammps_info(b)
        for n in a.n:
            pk = make_packing(n, a.seed, a.phi)
            for cfg in configs(info):
                steps = max(200, int(a.seconds * guess / n))
                best = None
                for _ in range(a.repeat):
                    r = lp.run_lammps(pk, steps, binary=b, **cfg)
                    if best is None or r["wall_s"] < best["wall_s"]:
                        best = r
                guess = best["disk_steps_per_s"]
                row = dict(binary=b, version=info["version"], scene=f"disks N={n}", n=n,
                           steps=steps, **cfg, wall_s=best["wall_s"],
                           Mdisk_steps_per_s=best["disk_steps_per_s"] / 1e6,
                           mean_stress_Pa=best["mean_stress"],
                           coordination=best["coordination"],
                           neigh_builds=best["neigh_builds"], breakdown=best["breakdown_pct"],
                           command=best["command"])
                rows.append(row)
                print(json.dumps(row), flush=True)
        if not a.no_clumps:
            cp = lp.clump_packing(2000, a.seed)
            for cfg in configs(info):
                steps = max(200, int(a.seconds * guess / 40000))
                best = None
                for _ in range(a.repeat):
                    r = lp.run_lammps_clumps(steps, binary=b, packing=cp, **cfg)
                    if best is None or r["wall_s"] < best["wall_s"]:
                        best = r
                row = dict(binary=b, version=info["version"], scene="clumps 2000x20", n=40000,
                           steps=steps, **cfg, wall_s=best["wall_s"],
                           Mdisk_steps_per_s=best["disk_steps_per_s"] / 1e6,
                           Mbody_steps_per_s=best["body_steps_per_s"] / 1e6,
                           neigh_builds=best["neigh_builds"], breakdown=best["breakdown_pct"],
                           command=best["command"])
                rows.append(row)
                print(json.dumps(row), flush=True)
    print("\n| LAMMPS | scene | ranks x threads | steps | loop s | M disk-steps/s | M body-steps/s |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['version']} | {r['scene']} | {r['ranks']} x {r['omp_threads']} | "
              f"{r['steps']} | {r['wall_s']:.2f} | {r['Mdisk_steps_per_s']:.1f} | "
              f"{r.get('Mbody_steps_per_s', float('nan')):.2f} |")


if __name__ == "__main__":
    main()
