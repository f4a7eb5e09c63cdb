"""`numerics.serial_loops` on one CPU thread: every loop serial against the default (serial
below 4,000 / 20,000 members only), on the 700-clump lattice (22,400 member disks, every
loop of the default parallel), Eq. 1 every cycle, servo walls; interleaved rounds.

    python -m benchmarks.serial_loops [--rounds 10] [--threads 1]

Prints M member-steps/s (best and median round) of each and the median of the per-round
ratios. Run it with the machine's other cores busy and idle: a parallel loop on one
thread hands its work to the pool's worker and waits, which costs more when the worker
wakes on another, idle core.
"""
import argparse
import statistics

from benchmarks.rounds import interleaved_rounds


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args(argv)
    from benchmarks.lattice_clumps import lattice_clumps
    from taichi_dem import Engine, Material, Numerics
    assembly, box = lattice_clumps()
    engines = {}
    for serial in (False, True):
        e = Engine(assembly, box, Material(),
                   Numerics(threads=a.threads, update_every=1, serial_loops=serial))
        for wall in range(4):
            e.set_wall_servo(wall, 1e5, max_speed=0.2, approach_factor=5.0)
        e.step(500)   # compiles
        engines[serial] = e
    steps = 300
    times = dict(zip(engines, interleaved_rounds(list(engines.values()), a.rounds, steps)))
    nd = assembly.n_disks
    ratio = statistics.median(p / s for p, s in zip(times[False], times[True]))
    print(f"{a.threads} thread(s), {nd:,} member disks, {a.rounds} interleaved rounds of {steps} cycles")
    print("| loops | best / median (M member-steps/s) |")
    print("|---|---|")
    for serial, label in ((False, "default"), (True, "serial_loops")):
        t = times[serial]
        print(f"| {label} | {nd / min(t) / 1e6:.2f} / {nd / statistics.median(t) / 1e6:.2f} |")
    print(f"serial_loops / default: {ratio:.2f}x (median of per-round ratios)")


if __name__ == "__main__":
    main()
