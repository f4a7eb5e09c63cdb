"""Where the time of one engine step goes, on the benchmark packings.

    python -m benchmarks.profile_engine [--sizes 2000 64000] [--threads 2]
        [--precision float64] [--steps N] [--repeat 2] [--json]

Two processes per configuration (Taichi's runtime is per process):

1. Python timers (``engine_peer._profile``): ``Engine.step`` per cycle at the engine's own
   cycles per launch; one-cycle launches, each synchronised; the contact-force pass
   launched alone; their difference, the body update with the gather. The launch cost of
   an empty kernel is measured in the same process. Best (lowest step) of ``--repeat``.
2. Taichi's kernel profiler (``ti.init(kernel_profiler=True)``, done before the Engine is
   built, with ``taichi_dem.runtime._current`` set so the Engine keeps that runtime):
   time per offloaded task of each kernel (``_cycles_..._range_for`` tasks are, per
   unrolled cycle, the body update and the contact loop; ``serial`` tasks are the wall
   loop and flags). The profiler adds its own overhead per task, so read its numbers as
   shares, the Python timers as totals.
"""
from __future__ import annotations

import argparse
import json
import re

from benchmarks.bench_engine import default_phi, default_steps
from benchmarks.engine_peer import run_worker

_TASK = re.compile(r"^_?(\w+?)_c\d+_\d+_kernel_(\d+)_(\w+)$")


def short(name):
    m = _TASK.match(name)
    return f"{m.group(1)}[{m.group(2)}:{m.group(3)}]" if m else name


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[2000, 64000])
    ap.add_argument("--threads", type=int, nargs="+", default=[2])
    ap.add_argument("--precision", nargs="+", default=["float64"])
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    out = []
    for n in a.sizes:
        for t in a.threads:
            for p in a.precision:
                steps = a.steps or max(200, default_steps(n) // 3)
                spec = dict(scene="disks", n=n, phi=default_phi(n), threads=t, precision=p,
                            steps=steps, warmup=100, profile=True, profile_steps=steps)
                best = min((run_worker(spec) for _ in range(a.repeat)),
                           key=lambda r: r["profile_s_per_step"]["step"])
                kp = run_worker(dict(spec, profile=False, kernel_profiler=True))
                out.append(dict(n=n, threads=t, precision=p, steps=steps,
                                timed_disk_steps_per_s=best["disk_steps_per_s"],
                                phases_us={k: v * 1e6 for k, v in best["profile_s_per_step"].items()},
                                empty_kernel_us=best["empty_kernel_s"] * 1e6,
                                kernel_tasks_us={short(k): v * 1e6 for k, v in
                                                 kp["kernel_profiler_s_per_step"].items()}))
    if a.json:
        print(json.dumps(out, indent=1))
        return out
    for o in out:
        ph = o["phases_us"]
        tot = ph["one_cycle"]
        print(f"\n## {o['n']:,} disks, {o['threads']} threads, {o['precision']} "
              f"({o['steps']} steps; timed window {o['timed_disk_steps_per_s'] / 1e6:.2f} M disk-steps/s)")
        print("| phase | us/step | share of one_cycle | ns per disk |")
        print("|---|---|---|---|")
        for k in ("step", "one_cycle", "body_update", "forces"):
            print(f"| {k} | {ph[k]:.1f} | {100 * ph[k] / tot:.0f} % | {1e3 * ph[k] / o['n']:.2f} |")
        print(f"\nempty kernel launch: {o['empty_kernel_us']:.1f} us")
        print("\n| kernel task (kernel profiler) | us/step |")
        print("|---|---|")
        for k, v in sorted(o["kernel_tasks_us"].items(), key=lambda kv: -kv[1]):
            if v >= 0.05:
                print(f"| {k} | {v:.1f} |")
    return out


if __name__ == "__main__":
    main()
