"""Disk-steps per second of our engine on the dense frictional packings.

    python -m benchmarks.bench_engine [--sizes 2000 20000 64000] [--threads 1 2]
        [--precision float64 float32] [--steps N] [--repeat 3] [--phi PHI] [--json]

Scene: ``benchmarks.packing.make_packing(n, seed=0, phi)``, phi = 0.84 for 2,000 disks and
0.85 for 20,000 and 64,000 (firmly jammed; see benchmarks/README.md), the LAMMPS
benchmark's contact law, walls (frictional, mu = 0.45) and time step
(dt = 0.1 sqrt(m_min/kN), no damping). Every (size, threads, precision) runs in its own
Python process (Taichi fixes threads and precision per process). In each process: Engine
construction + first step = compile time (reported separately), 99 more warm-up steps,
then ``steps`` timed steps. The configurations are interleaved and repeated ``--repeat``
times; the table gives the best repeat (the machine is shared) and the spread. The first
repeat of each configuration compiles with an empty Taichi kernel cache ("cold"), the
later ones with the warm cache.
"""
from __future__ import annotations

import argparse
import json
import sys

from benchmarks.engine_peer import run_worker


def default_phi(n):
    return 0.84 if n <= 2000 else 0.85


def default_steps(n, budget=1.5e7):
    """Timed steps for about 1.5e7 disk-steps (1-4 s here)."""
    return max(200, int(round(budget / n, -1)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[2000, 20000, 64000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--precision", nargs="+", default=["float64", "float32"],
                    choices=["float64", "float32"])
    ap.add_argument("--steps", type=int, default=None, help="timed steps (default: 1.5e7/n)")
    ap.add_argument("--warmup", type=int, default=100, help="untimed steps, first one included")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--phi", type=float, default=None,
                    help="packing fraction for every size (default 0.84 at n <= 2000, else 0.85)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="print one JSON document instead of the table")
    a = ap.parse_args(argv)

    configs = [dict(scene="disks", n=n, phi=a.phi or default_phi(n), seed=a.seed,
                    threads=t, precision=p, steps=a.steps or default_steps(n), warmup=a.warmup)
               for n in a.sizes for t in a.threads for p in a.precision]
    runs = {i: [] for i in range(len(configs))}
    for rep in range(a.repeat):
        for i, c in enumerate(configs):
            r = run_worker(c, cold_cache=(rep == 0))
            runs[i].append(r)
            if not a.json:
                print(f"# repeat {rep + 1}: n={c['n']} threads={c['threads']} {c['precision']}: "
                      f"{r['disk_steps_per_s'] / 1e6:.2f} M disk-steps/s, compile "
                      f"{r['compile_s']:.2f} s", file=sys.stderr, flush=True)
    rows = []
    for i, c in enumerate(configs):
        rs = runs[i]
        best = max(rs, key=lambda r: r["disk_steps_per_s"])
        speeds = [r["disk_steps_per_s"] for r in rs]
        rows.append(dict(n=c["n"], phi=c["phi"], threads=c["threads"], precision=c["precision"],
                         steps=c["steps"], steps_per_s=best["steps_per_s"],
                         disk_steps_per_s=best["disk_steps_per_s"],
                         disk_steps_per_s_all=speeds,
                         compile_cold_s=rs[0]["compile_s"],
                         compile_warm_s=min((r["compile_s"] for r in rs[1:]), default=None),
                         construct_cold_s=rs[0]["construct_s"],
                         first_step_cold_s=rs[0]["first_step_s"],
                         rebuilds_in_timed=best["rebuilds_in_timed"]))
    if a.json:
        print(json.dumps(dict(rows=rows, repeat=a.repeat, warmup=a.warmup), indent=1))
        return rows
    print("\n| disks | phi | threads | precision | steps | steps/s | M disk-steps/s (best) "
          "| all repeats | compile cold s | compile warm s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        warm = f"{r['compile_warm_s']:.2f}" if r["compile_warm_s"] is not None else "-"
        allr = " / ".join(f"{s / 1e6:.2f}" for s in r["disk_steps_per_s_all"])
        print(f"| {r['n']:,} | {r['phi']:.2f} | {r['threads']} | {r['precision']} | {r['steps']} "
              f"| {r['steps_per_s']:.0f} | {r['disk_steps_per_s'] / 1e6:.2f} | {allr} "
              f"| {r['compile_cold_s']:.2f} | {warm} |")
    print("\ncompile = Engine construction (pair-list build and force kernels, first "
          "rebuild) + first step (the cycle kernels); cold: empty Taichi kernel cache.")
    return rows


if __name__ == "__main__":
    main()
