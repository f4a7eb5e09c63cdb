"""Engine variants raced in one process, in alternating rounds, on one benchmark scene.

    python -m benchmarks.interleave SCENE [--rounds 40] [--steps N] [--threads 2]
        DIR[=LABEL[:CAPACITY]] ...

SCENE: a disk count of a benchmark packing (2000, 20000, 64000), ``clumps`` (the dense
2000 x 20 clump sample), ``lattice`` (700 clumps of a2 = 3, 22,400 member disks,
`lattice_clumps.py`; with ``--update-every 1 --servo 1e5`` every reduction of a
protocol cycle runs) or ``sample:DIR``, the equilibrium of an exact-ellipse biaxial
sample (DIR/grains.csv and DIR/states/equilibrium_state.npz of `taichi-dem biaxial`). Each DIR holds a ``taichi_dem/`` package, e.g. a checkout of
another commit (``git worktree add /tmp/base <commit>``); it is copied and imported
under its own name, so all variants share one Taichi runtime and one machine state.
Rounds alternate between the variants, so the drift of a shared machine hits all of
them alike; the table gives the best and the median round (M disk-steps/s). CAPACITY
sets the engine's initial pair capacity (default 12).
"""
from __future__ import annotations

import argparse
import importlib
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

from benchmarks.bench_engine import default_phi
from benchmarks.engine_peer import build_assembly, material
from benchmarks.rounds import interleaved_rounds


def load_variant(src, name, workdir):
    """Import the taichi_dem package under `src` as `name`; returns (engine, scene, runtime)."""
    shutil.copytree(Path(src) / "taichi_dem", Path(workdir) / name)
    if workdir not in sys.path:
        sys.path.insert(0, workdir)
    return tuple(importlib.import_module(f"{name}.{m}") for m in ("engine", "scene", "runtime"))


def ellipse_sample(folder):
    """The Assembly of exact ellipses and the box of a biaxial sample's equilibrium."""
    import numpy as np
    from taichi_dem import Assembly
    grains = np.genfromtxt(Path(folder) / "grains.csv", delimiter=",", names=True)
    state = np.load(Path(folder) / "states" / "equilibrium_state.npz")
    assembly = Assembly.ellipses(state["x"], state["angle"], grains["semi_major"],
                                 grains["semi_minor"])
    return assembly, tuple(float(b) for b in state["wall_pos"])


def parse_variant(text):
    src, _, rest = text.partition("=")
    label, _, cap = rest.partition(":")
    return src, label or Path(src).name, int(cap) if cap else 12


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", help="disk count of a benchmark packing, 'clumps', 'lattice' or "
                                  "'sample:DIR'")
    ap.add_argument("variants", nargs="+", help="DIR[=LABEL[:CAPACITY]]")
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--steps", type=int, default=None, help="steps per round (default 3e6 / disks)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--update-every", type=int, default=0,
                    help="Eq. 1 stiffness update interval (clumps; 0: off)")
    ap.add_argument("--precision", default="float64", choices=("float64", "float32"))
    ap.add_argument("--servo", type=float, default=0.0,
                    help="servo the four walls to this stress, Pa (0: fixed walls)")
    a = ap.parse_args(argv)
    if a.scene.startswith("sample:"):
        assembly, box = ellipse_sample(a.scene[len("sample:"):])
        dt, skin = None, 0.3
    elif a.scene == "lattice":
        from benchmarks.lattice_clumps import lattice_clumps
        assembly, box = lattice_clumps()
        dt, skin = None, 0.3
    else:
        if a.scene == "clumps":
            spec = dict(scene="clumps", n=2000, dense=True)
        else:
            n = int(a.scene)
            spec = dict(scene="disks", n=n, phi=default_phi(n))
        assembly, box, dt, skin = build_assembly(spec)
    engines, key = [], None
    with tempfile.TemporaryDirectory() as work:
        for k, text in enumerate(a.variants):
            src, label, cap = parse_variant(text)
            engine, scene, runtime = load_variant(src, f"variant{k}", work)
            if key is None:
                runtime.init("cpu", a.precision, a.threads)
                key = runtime._current
            else:   # one Taichi runtime for all: do not let a variant re-initialise it
                runtime._current = key
            numerics = scene.Numerics(dt=dt, damping=0.0, precision=a.precision,
                                      threads=a.threads, skin=skin, update_every=a.update_every)
            e = engine.Engine(assembly, box, material(), numerics, pair_capacity=cap)
            for wall in range(4) if a.servo > 0 else ():
                e.set_wall_servo(wall, a.servo)
            e.step(100)   # compiles
            engines.append((label, e))
        steps = a.steps or max(20, 3_000_000 // assembly.n_disks)
        per_engine = interleaved_rounds([e for _, e in engines], a.rounds, steps, warm=2)
    nd = assembly.n_disks
    print(f"\n{a.scene} ({nd:,} disks), {a.threads} threads, {a.precision}, update_every "
          f"{a.update_every}, servo {a.servo:g} Pa, {a.rounds} rounds of {steps} steps")
    print("| variant | best M disk-steps/s | median | median / first variant's | median of "
          "per-round ratios |")
    print("|---|---|---|---|---|")
    first, base = None, None
    for (label, _), ts in zip(engines, per_engine):
        med = nd / statistics.median(ts) / 1e6
        first = first or med
        base = base or ts
        ratio = statistics.median(b / t for b, t in zip(base, ts))   # speed / first's, per round
        print(f"| {label} | {nd / min(ts) / 1e6:.2f} | {med:.2f} | {med / first:.3f} | {ratio:.3f} |")


if __name__ == "__main__":
    main()
