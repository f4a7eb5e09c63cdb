"""Relaxed moduli against the DEM (issue 27): the chain kinematic -> affine -> relaxed ->
DEM at 1e-5 (imposed, relaxed to equilibrium) -> DEM 0.1 % -> DEM 1 % secant, per sample.

    python scripts/relaxed_study.py --shape ellipse --a2 3.0 --case 2 --boundary walls \
        --grains 500 --out docs/relaxed_runs          # one sample, in this process
    python scripts/relaxed_study.py --plan --grains 500 --out docs/relaxed_runs
    python scripts/relaxed_study.py --table docs/relaxed_runs
    python scripts/relaxed_study.py --figure docs/relaxed_runs docs/relaxed_chain.png

A sample: `prepare_sample`, then every face or wall servo-held at the confinement until
the unbalanced force ratio falls below 1e-9 (the state every estimate starts from); its
tables (`export.write_contact_table`) in OUT/NAME/; `homogenize relaxed` on them (timed),
and on the tables of the protocol's own equilibrium (`relaxed_at_protocol`);
the kinematic scheme of the same table; the engine's own linear response: the loaded
pair of faces moved in by 1e-5 over 500 cycles, the lateral pair servo-held, then
relaxed until the axial stress changes by less than 1e-4 of its change over 2,000
cycles; the 1 % strain tests (secants at 0.1 % and 1 %). Writes OUT/NAME.json last
(atomically): a finished sample. `--plan` runs each sample of the plan (a2 in {1.0,
3.0}, case 2, ellipses, walls and periodic) in its own process, skipping finished ones.
"""
import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

PLAN = [dict(shape="ellipse", a2=a2, case=2, boundary=b) for a2 in (3.0, 1.0)
        for b in ("walls", "periodic")]
SMALL_STRAIN, RAMP, CHUNK, MAX_RELAX = 1e-5, 500, 2000, 400_000


def name_of(shape, a2, case, boundary, grains, seed, relaxation="damped"):
    fire = "_fire" if relaxation == "fire" else ""
    return f"{shape}_a{a2:g}_case{case}_{boundary}_n{grains}_s{seed}{fire}"


def deepen(e, stress, target=1e-9, max_cycles=400_000):
    """Servo every face or wall to `stress` until the unbalanced force ratio < target;
    returns the cycles run."""
    from taichi_dem import measure
    for wall in range(4):
        e.set_wall_servo(wall, stress)
    done = 0
    while measure.unbalanced_force_ratio(e) > target and done < max_cycles:
        e.step(5000)
        done += 5000
    return done


def linear_test(e, state, axis, stress):
    """The engine's response to a compressive axial strain SMALL_STRAIN (axis 0: x, 1: y)
    imposed on the loaded faces in RAMP cycles, the lateral faces servo-held at `stress`,
    relaxed to equilibrium: (modulus Pa, lateral strain ratio, cycles)."""
    from taichi_dem import measure
    from taichi_dem.engine import LEFT, RIGHT, BOTTOM, TOP
    e.set_state(state)
    loaded = (LEFT, RIGHT) if axis == 0 else (BOTTOM, TOP)
    for wall in range(4):
        e.set_wall_servo(wall, stress)
    box = measure.box(e)
    length, width = box[2 * axis + 1] - box[2 * axis], box[3 - 2 * axis] - box[2 - 2 * axis]
    key = "xx" if axis == 0 else "yy"
    s0 = measure.wall_stress(e)[key]
    speed = SMALL_STRAIN * length / (RAMP * e.dt)
    e.set_wall_velocity(loaded[0], 0.5 * speed)
    e.set_wall_velocity(loaded[1], -0.5 * speed)
    e.step(RAMP)
    for wall in loaded:
        e.set_wall_velocity(wall, 0.0)
    cycles, last = RAMP, None
    while cycles < MAX_RELAX:
        e.step(CHUNK)
        cycles += CHUNK
        ds = measure.wall_stress(e)[key] - s0
        if last is not None and abs(ds - last) < 1e-4 * abs(ds):
            break
        last = ds
    box = measure.box(e)
    dw = (box[3 - 2 * axis] - box[2 - 2 * axis]) - width
    return ds / SMALL_STRAIN, (dw / width) / SMALL_STRAIN, cycles


def run_one(args):
    from taichi_dem import Scene, export, measure
    from taichi_dem.biaxial import INITIAL_STRAIN, prepare_sample, strain_test
    from taichi_dem.outputs import write_json
    from homogenize import schemes
    from homogenize.relaxed import from_files

    name = name_of(args.shape, args.a2, args.case, args.boundary, args.grains, args.seed,
                   args.relaxation)
    out = Path(args.out)
    scene = Scene().with_changes(grains=dict(a2=args.a2, case=args.case, n=args.grains, shape=args.shape),
                                 protocol=dict(seed=args.seed, full_strain=0.0, boundary=args.boundary,
                                               relaxation=args.relaxation),
                                 numerics=dict(threads=args.threads))
    stress = scene.protocol.confinement
    t = {}
    t0 = time.perf_counter()
    sample = prepare_sample(scene)
    t["prepare_s"] = time.perf_counter() - t0
    e = sample.engine
    sample_ratio = measure.unbalanced_force_ratio(e)
    with tempfile.TemporaryDirectory() as tmp:   # the protocol's own equilibrium state
        export.write_contact_table(Path(tmp) / "contacts.csv", e, scene)
        at_protocol = from_files(Path(tmp) / "contacts.csv", Path(tmp) / "grains.csv")
    t0 = time.perf_counter()
    deepened = deepen(e, stress)
    t["deepen_s"] = time.perf_counter() - t0
    state = e.get_state()
    sample.equilibrium = state
    table, described = export.write_contact_table(out / name / "contacts.csv", e, scene)
    t0 = time.perf_counter()
    relaxed = from_files(out / name / "contacts.csv", out / name / "grains.csv")
    t["relaxed_s"] = time.perf_counter() - t0
    n = np.stack([table["nx"], table["ny"]], axis=1)
    l = np.stack([table["lx"], table["ly"]], axis=1)
    kin = schemes.from_contacts(n, l, e.material.kn, e.material.kt, described["volume"], "kinematic", groups=0)
    dem = {}
    for axis, key in ((0, "E1"), (1, "E2")):
        t0 = time.perf_counter()
        modulus, lateral, cycles = linear_test(e, state, axis, stress)
        dem[key] = dict(small=modulus, lateral_ratio=lateral, cycles=cycles,
                        wall_s=time.perf_counter() - t0)
    for axis, key in (("x", "E1"), ("y", "E2")):
        test = strain_test(sample, axis, 0.01)
        dem[key].update(initial=test.secant(INITIAL_STRAIN), secant=test.modulus,
                        test_s=test.wall_time_s)
    result = dict(name=name, shape=args.shape, a2=args.a2, case=args.case, boundary=args.boundary,
                  n_grains=args.grains, seed=args.seed, relaxation=args.relaxation,
                  porosity=described["porosity"],
                  coordination=described["coordination"], n_contacts=described["n_contacts"],
                  deepen_cycles=deepened, kinematic=dict(E1=kin.E1, E2=kin.E2),
                  affine=dict(E1=relaxed["affine"]["E1"], E2=relaxed["affine"]["E2"]),
                  relaxed={k: relaxed[k] for k in ("E1", "E2", "nu12", "nu21", "residual", "n_rattlers",
                                                   "n_sliding", "zero_modes", "solve_time_s")},
                  relaxed_at_protocol=dict(E1=at_protocol["E1"], E2=at_protocol["E2"],
                                           force_ratio=sample_ratio),
                  dem=dem, timings=t, threads=args.threads)
    write_json(out / f"{name}.json", result)
    return result


def plan(args):
    for p in PLAN:
        name = name_of(p["shape"], p["a2"], p["case"], p["boundary"], args.grains, args.seed)
        if (Path(args.out) / f"{name}.json").exists():
            print(f"{name}: done", flush=True)
            continue
        cmd = [sys.executable, __file__, "--shape", p["shape"], "--a2", str(p["a2"]), "--case",
               str(p["case"]), "--boundary", p["boundary"], "--grains", str(args.grains),
               "--seed", str(args.seed), "--threads", str(args.threads), "--out", args.out]
        print(" ".join(cmd), flush=True)
        subprocess.run(cmd, check=False)


def table(folder):
    """Markdown table of the finished samples in `folder` (moduli in MPa)."""
    rows = ["| sample | | kinematic | affine | relaxed | DEM 1e-5 | relaxed / DEM 1e-5 - 1 | DEM 0.1 % | "
            "DEM 1 % | relaxation's share of kinematic - DEM 1 % | relaxed s | two 1 % tests s |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for path in sorted(Path(folder).glob("*.json")):
        r = json.loads(path.read_text())
        tests = r["dem"]["E1"]["test_s"] + r["dem"]["E2"]["test_s"]
        for k in ("E1", "E2"):
            d = r["dem"][k]
            rows.append(f"| {r['name']} | {k} | {r['kinematic'][k] / 1e6:.2f} | {r['affine'][k] / 1e6:.2f} | "
                        f"{r['relaxed'][k] / 1e6:.3f} | {d['small'] / 1e6:.3f} | {r['relaxed'][k] / d['small'] - 1:+.1e} | "
                        f"{d['initial'] / 1e6:.2f} | {d['secant'] / 1e6:.2f} | "
                        f"{(r['kinematic'][k] - r['relaxed'][k]) / (r['kinematic'][k] - d['secant']):.0%} | "
                        f"{r['timings']['relaxed_s']:.2f} | "
                        f"{tests:.1f} |")
    print("\n".join(rows))


def figure(folder, path):
    """A bar per sample and modulus: the chain kinematic -> relaxed -> 1 % secant as
    segments (relative to the kinematic value), markers at affine, DEM 1e-5 and 0.1 %."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from viz.plots import save_figure
    rows = []
    for p in sorted(Path(folder).glob("*.json")):
        r = json.loads(p.read_text())
        for k in ("E1", "E2"):
            rows.append((f"{re.sub(r'_s[0-9]+', '', r['name'])} {k}", r, k))
    fig = Figure(figsize=(9, 0.32 * len(rows) + 1.2), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for y, (label, r, k) in enumerate(rows):
        kin, rel, d = r["kinematic"][k], r["relaxed"][k], r["dem"][k]
        ax.plot([1.0, rel / kin], [y, y], lw=7, color="tab:blue", solid_capstyle="butt",
                label="relaxation" if y == 0 else None)
        ax.plot([rel / kin, d["secant"] / kin], [y, y], lw=7, color="tab:orange",
                solid_capstyle="butt", label="relaxed -> 1 % secant" if y == 0 else None)
        ax.plot(r["affine"][k] / kin, y, "k|", ms=12, label="affine" if y == 0 else None)
        ax.plot(d["small"] / kin, y, "wx", ms=6, label="DEM 1e-5" if y == 0 else None)
        ax.plot(d["initial"] / kin, y, "kv", ms=5, label="DEM 0.1 %" if y == 0 else None)
    ax.set_yticks(range(len(rows)), [row[0] for row in rows], fontsize=7)
    ax.set_xlabel("modulus / kinematic scheme's")
    ax.invert_yaxis()
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    save_figure(fig, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", default="ellipse", choices=("disk", "clump", "ellipse"))
    ap.add_argument("--a2", type=float, default=3.0)
    ap.add_argument("--case", type=int, default=2, choices=(1, 2, 3))
    ap.add_argument("--boundary", default="walls", choices=("walls", "periodic"))
    ap.add_argument("--grains", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--relaxation", default="damped", choices=("damped", "fire"),
                    help="the preparation's relaxation (the chain starts from its equilibrium)")
    ap.add_argument("--out", default="docs/relaxed_runs")
    ap.add_argument("--plan", action="store_true", help="every sample of the plan, one process each")
    ap.add_argument("--table", metavar="DIR", help="print the markdown table of DIR/*.json")
    ap.add_argument("--figure", nargs=2, metavar=("DIR", "PNG"), help="the chain of DIR/*.json as a figure")
    args = ap.parse_args()
    if args.table:
        table(args.table)
    elif args.figure:
        figure(*args.figure)
    elif args.plan:
        plan(args)
    else:
        run_one(args)


if __name__ == "__main__":
    main()
