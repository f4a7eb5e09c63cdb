"""What a pair-list rebuild costs against a cycle, and where its time goes.

    python -m benchmarks.rebuild_cost [--threads 1] [--repeat 30]

On the 700-clump lattice (`lattice_clumps`: 22,400 member disks of a2 = 3.0, contacts
and Eq. 1 groups from the first cycle), after 200 cycles: the mean wall time (ms) of
one cycle (`Engine.step(1)`), of a whole `Engine.rebuild()` and of its parts (the
grid's frame, the binning and pair search with the history carried, Eq. 1's groups,
the commit with the reverse lists, the boundary's after-rebuild), each synchronised,
and the rebuild in cycles. A preparation that rebuilds every k cycles spends about
rebuild / (rebuild + k x cycle) of its time rebuilding (`bench_preparation`'s
rebuilds column gives k).
"""
import argparse
import time


def mean_ms(ti, f, n):
    ti.sync()
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    ti.sync()
    return 1e3 * (time.perf_counter() - t0) / n


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=30)
    a = ap.parse_args(argv)
    import taichi as ti
    from taichi_dem import Material, Numerics, runtime
    from taichi_dem.engine import Engine
    from benchmarks.lattice_clumps import lattice_clumps
    runtime.init("cpu", "float64", threads=a.threads)
    assembly, box = lattice_clumps()
    e = Engine(assembly, box, Material(mu=0.45), Numerics(threads=a.threads))
    e.step(200)
    origin, cell, used = e.domain.grid_frame(e)
    pl, body = e.pairs, e.body
    n = a.repeat
    rows = [("cycle", mean_ms(ti, lambda: e.step(1), n)),
            ("rebuild, whole", mean_ms(ti, e.rebuild, n)),
            ("  grid frame", mean_ms(ti, lambda: e.domain.grid_frame(e), n)),
            ("  binning, pair search, history", mean_ms(
                ti, lambda: pl.build(e.bodies.disk_pos, e.radius, body, origin, e.skin, cell,
                                     used, e.shape), n)),
            ("  Eq. 1 groups", mean_ms(ti, lambda: pl.build_groups(e.body, e.body_start,
                                                                   e.body_count), n)),
            ("  commit, reverse lists", mean_ms(ti, lambda: pl.commit(e.bodies.disk_pos), n)),
            ("  boundary after rebuild", mean_ms(ti, lambda: e.domain.after_rebuild(e, pl), n))]
    cycle = rows[0][1]
    print(f"700 clumps of a2 = 3.0 (22,400 member disks), {a.threads} thread(s), "
          f"mean of {n}\n")
    print("| step | ms | cycles |")
    print("|---|---|---|")
    for name, ms in rows:
        print(f"| {name} | {ms:.3f} | {ms / cycle:.2f} |")


if __name__ == "__main__":
    main()
