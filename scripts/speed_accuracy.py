"""Speed against accuracy of the numerical knobs (issue 7).

For every knob value the script builds the scene, runs the fixed task -- `prepare_sample`
then the 1 % E2 test (`strain_test(axis='y')`) -- and, unless `--full-strain 0`, a short
full vertical test for the peak friction angle. It records the cost (wall time of the
preparation and of the E2 test, separately) and the accuracy against the knob's reference
(most accurate) value: relative change of E2, change of porosity, change of the peak
friction angle and the L1 distance between the normalised theta_a histograms of the grain
contact tables.

Every configuration runs in its own subprocess (Taichi's precision and thread count are
per process): the script re-invokes itself with `--one JSON` and reads back one
`RESULT {...}` line. Configurations run one at a time, or `--jobs` at once (then each
cost is measured beside another run: compare costs within one run only). Results are written after
every configuration (atomically) to OUT/speed_accuracy.json; with `--resume` the ones
already there are not run again. At the end it writes the table into OUT/speed_accuracy.md
(between the `<!-- table:begin -->` / `<!-- table:end -->` markers, creating the file if
needed) and the frontier plot OUT/speed_accuracy.png.

    python scripts/speed_accuracy.py --grains 500 --out docs          # the issue's task
    python scripts/speed_accuracy.py --grains 60 --knobs clump_disks,fig4 --resume

Knobs (`--knobs`, comma separated, default all): clump_disks, update_every, safety,
precision, damping, relaxation, inertial_number, seed, fig4, shape, compile_friction, compile_clump.
"""
import argparse
import copy
import json
import math
import os
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BINS = 18   # theta_a histogram bins over [-pi/2, pi/2)


# ----------------------------------------------------------------------------- knobs
def base_scene(args):
    """The fixed task's scene: `--grains` clumps of a2 = `--a2`, random orientations."""
    return {"grains": {"n": args.grains, "a2": args.a2, "case": 1},
            "numerics": {"threads": args.threads, "precision": "float64"},
            "protocol": {"seed": args.seed, "max_cycles": args.max_cycles}}


def _with(scene, section, **values):
    s = copy.deepcopy(scene)
    s.setdefault(section, {}).update(values)
    return s


def knob_table(args):
    """knob -> (description, reference label, [(label, spec), ...]); spec = dict(scene=...,
    test_update_every=None, patch=None)."""
    base = base_scene(args)
    spec = lambda scene, **kw: dict(scene=scene, **kw)   # noqa: E731
    knobs = {}
    knobs["clump_disks"] = ("disks per clump N", "48", [
        (str(n), spec(_with(base, "grains", clump_disks=n))) for n in (8, 16, 28, 48)])
    # An interval > 1 cannot reach the force-ratio equilibrium (docs/engine.md), so the
    # sample is prepared with the update every cycle and the interval applies to the test;
    # 'off' is a whole scene without Eq. 1 (update_every = 0).
    knobs["update_every"] = ("stiffness update interval (test phase)", "1", [
        ("1", spec(base)),
        ("500", spec(base, test_update_every=500)),
        ("5000", spec(base, test_update_every=5000)),
        ("off", spec(_with(base, "numerics", update_every=0)))])
    knobs["safety"] = ("time step safety factor", "0.05", [
        (str(s), spec(_with(base, "numerics", safety=s))) for s in (0.05, 0.2, 0.5)])
    knobs["precision"] = ("float precision", "float64", [
        (p, spec(_with(base, "numerics", precision=p))) for p in ("float64", "float32")]
        + [("float32 test", spec(base, test_precision="float32"))])
    knobs["damping"] = ("local damping coefficient", "0.7", [
        (str(d), spec(_with(base, "numerics", damping=d))) for d in (0.3, 0.7, 0.9)])
    knobs["relaxation"] = ("relaxation of the preparation", "damped", [
        (r, spec(_with(base, "protocol", relaxation=r))) for r in ("damped", "fire")])
    knobs["inertial_number"] = ("loading rate (inertial number of the E2 test)", "1e-05", [
        (f"{i:g}", spec(_with(base, "protocol", inertial_number=i))) for i in (1e-5, 1e-4, 1e-3)])
    knobs["seed"] = (f"sample size {args.grains}: scatter across seeds", "0", [
        (str(s), spec(_with(base, "protocol", seed=s))) for s in range(args.seeds)])
    disk = _with(_with(base, "grains", a2=1.0, shape="disk"), "numerics", update_every=0)
    circ = _with(base, "grains", a2=1.0)
    knobs["fig4"] = ("circular grains (paper Fig. 4)", "disk", [
        ("disk", spec(disk)),
        ("8-disk clump", spec(_with(circ, "grains", clump_disks=8))),
        ("12-disk clump", spec(_with(circ, "grains", clump_disks=12)))])
    knobs["shape"] = (f"grain model at a2 = {args.a2}: member-disk clumps against exact ellipses",
                      "ellipse", [("ellipse", spec(_with(base, "grains", shape="ellipse"))),
                                  ("clump", spec(base))])
    frictionless = _with(base, "material", mu=0.0, wall_mu=0.0)
    knobs["compile_friction"] = ("mu = 0: shear history compiled out / in", "out", [
        ("out", spec(frictionless)), ("in", spec(frictionless, patch="friction"))])
    knobs["compile_clump"] = ("disks-only scene: clump code compiled out / in", "out", [
        ("out", spec(disk)), ("in", spec(disk, patch="clump"))])
    return knobs


# ----------------------------------------------------------------------------- worker
def run_one(spec, full_strain):
    """One configuration in this process: a dict of costs and measured values."""
    t_import = time.perf_counter()
    from taichi_dem import Scene, export
    from taichi_dem.assembly import Assembly
    from taichi_dem.engine import Engine
    from taichi_dem.biaxial import prepare_sample, strain_test, loading_rate
    import numpy as np

    if spec.get("patch") == "friction":      # shear update compiled in although mu = 0
        Engine.frictional = property(lambda self: True)
    elif spec.get("patch") == "clump":       # clump code compiled in for single disks
        import taichi_dem.engine as engine_module
        forced = {"on": True}
        Assembly.clumped = property(lambda self: forced["on"] or self.n_disks > self.n_bodies)
        disk_dt = engine_module.critical_time_step

        def same_dt(assembly, material):     # keep the disks' time step (no rotational limit)
            forced["on"] = False
            try:
                return disk_dt(assembly, material)
            finally:
                forced["on"] = True
        engine_module.critical_time_step = same_dt
    scene = Scene.from_dict(spec["scene"])
    out = dict(import_s=time.perf_counter() - t_import)
    t0 = time.perf_counter()
    sample = prepare_sample(scene)
    out["prepare_s"] = time.perf_counter() - t0
    out["timings"], out["cycles"] = sample.timings, sample.cycles
    out["porosity"] = float(sample.porosity)
    e = sample.engine
    out["dt"] = float(e.dt)
    out["n_bodies"], out["n_disks"] = int(e.nb), int(e.nd)
    out["compiled"] = dict(clumped=bool(e.clumped), frictional=bool(e.frictional),
                           with_scale=bool(e.with_scale))
    table = export.grain_contacts(e)
    hist, _ = np.histogram(table["theta_a"], BINS, (-math.pi / 2, math.pi / 2))
    out["theta_a_hist"] = hist.tolist()
    out["n_contacts"] = int(len(table["a"]))
    if spec.get("test_precision"):
        # the float64 equilibrium state, loaded into an engine of another precision
        from dataclasses import replace
        from taichi_dem.biaxial import Sample
        state, assembly, box = e.get_state(), e.assembly, list(e.wall_pos.to_numpy())
        material = e.material
        numerics = replace(e.numerics, precision=spec["test_precision"])
        scene = scene.with_changes(numerics={"precision": spec["test_precision"]})
        del sample, e
        e = Engine(assembly, box, material, numerics)
        e.set_state(state)
        sample = Sample(scene=scene, engine=e, equilibrium=e.get_state())
        out["compiled"]["precision"] = spec["test_precision"]
    if spec.get("test_update_every"):
        from dataclasses import replace
        e.numerics = replace(e.numerics, update_every=int(spec["test_update_every"]))
    # warm-up: compiles the kernels of the loading phase (frictional forces) untimed
    t0 = time.perf_counter()
    strain_test(sample, axis="y", strain=1e-6)
    out["warmup_s"] = time.perf_counter() - t0
    test = strain_test(sample, axis="y")
    out["test_s"] = test.wall_time_s
    out["test_cycles"] = int(test.curve["cycle"][-1] - test.curve["cycle"][0])
    out["E2"] = test.modulus
    out["inertial_number"] = test.inertial_number
    if full_strain > 0:
        full = strain_test(sample, axis="y", strain=full_strain,
                           rate=loading_rate(scene, scene.protocol.full_inertial_number))
        out["full_s"] = full.wall_time_s
        out["peak_friction_angle"] = full.peak_friction_angle
    return out


# ----------------------------------------------------------------------------- driver
def _write_atomic(path, text):
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def _key(spec, full_strain):
    return json.dumps(dict(spec, full_strain=full_strain), sort_keys=True)


def run_subprocess(spec, full_strain, timeout):
    cmd = [sys.executable, str(Path(__file__).resolve()), "--one", json.dumps(spec),
           "--full-strain", str(full_strain)]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return dict(error=f"timed out after {timeout} s", process_s=time.perf_counter() - t0)
    lines = [l for l in p.stdout.splitlines() if l.startswith("RESULT ")]
    if p.returncode != 0 or not lines:
        tail = (p.stderr or p.stdout).strip().splitlines()[-1:] or ["no output"]
        return dict(error=tail[0][:300], process_s=time.perf_counter() - t0)
    out = json.loads(lines[-1][len("RESULT "):])
    out["process_s"] = time.perf_counter() - t0
    return out


def l1_hist(h, ref):
    import numpy as np
    h, ref = np.asarray(h, float), np.asarray(ref, float)
    if h.sum() == 0 or ref.sum() == 0:
        return float("nan")
    return float(np.abs(h / h.sum() - ref / ref.sum()).sum())


def compare(knobs, results):
    """Rows: one per knob value, costs and errors against the knob's reference."""
    import numpy as np
    rows = []
    for knob, (desc, ref_label, values) in knobs.items():
        got = {label: results.get(key) for label, key in values}
        ref = got.get(ref_label)
        ok = ref is not None and "error" not in ref
        if knob == "seed":
            e = [r["E2"] for r in got.values() if r and "error" not in r]
            scatter = float(np.std(e, ddof=1) / np.mean(e)) if len(e) > 1 else float("nan")
        for label, _ in values:
            r = got.get(label)
            row = dict(knob=knob, desc=desc, value=label, reference=label == ref_label)
            if r is None:
                row["error"] = "not run"
            elif "error" in r:
                row["error"] = r["error"]
            else:
                row.update(prepare_s=r["prepare_s"], test_s=r["test_s"], E2=r["E2"],
                           porosity=r["porosity"], phi=r.get("peak_friction_angle"),
                           dt=r["dt"], test_cycles=r["test_cycles"],
                           cycles=r["cycles"], n_disks=r["n_disks"])
                if ok:
                    cost = r["prepare_s"] + r["test_s"]
                    row["rel_cost"] = cost / (ref["prepare_s"] + ref["test_s"])
                    row["rel_test_cost"] = r["test_s"] / ref["test_s"]
                    row["dE"] = r["E2"] / ref["E2"] - 1
                    row["dporosity"] = r["porosity"] - ref["porosity"]
                    if r.get("peak_friction_angle") is not None and ref.get("peak_friction_angle"):
                        row["dphi"] = r["peak_friction_angle"] / ref["peak_friction_angle"] - 1
                    row["theta_l1"] = l1_hist(r["theta_a_hist"], ref["theta_a_hist"])
                if knob == "seed":
                    row["scatter_E"] = scatter
            rows.append(row)
    return rows


def _fmt(v, f):
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, f)


def pct(row, name):
    if row["reference"]:
        return "ref"
    v = row.get(name)
    return "" if v is None else f"{100 * v:+.1f} %"


def markdown_table(rows):
    head = ("| knob | value | prepare s | E2 test s | rel. cost | E2 (MPa) | dE2 | porosity "
            "| d porosity | peak phi (deg) | d phi | theta_a L1 |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        value = f"**{r['value']}**" if r["reference"] else r["value"]
        if "error" in r:
            lines.append(f"| {r['knob']} | {value} | failed: {r['error'][:140]} |||||||||| ")
            continue
        lines.append("| " + " | ".join([
            r["knob"], value, _fmt(r["prepare_s"], ".1f"), _fmt(r["test_s"], ".1f"),
            _fmt(r.get("rel_cost"), ".2f"), _fmt(r["E2"] / 1e6, ".2f"),
            pct(r, "dE"), _fmt(r["porosity"], ".4f"),
            "ref" if r["reference"] else _fmt(r.get("dporosity"), "+.4f"),
            _fmt(r.get("phi"), ".1f"), pct(r, "dphi"),
            "ref" if r["reference"] else _fmt(r.get("theta_l1"), ".3f")]) + " |")
    scatter = [r for r in rows if r["knob"] == "seed" and r.get("scatter_E") is not None]
    text = head + "\n".join(lines) + "\n"
    if scatter:
        text += f"\nScatter of E2 across seeds (std / mean): {100 * scatter[0]['scatter_E']:.1f} %\n"
    return text


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9.5, 5))
    knobs = []
    for r in rows:
        if r["knob"] not in knobs and r["knob"] != "seed":
            knobs.append(r["knob"])
    markers = "osD^v<>ph*"
    for k, m in zip(knobs, markers):
        pts = [(r["rel_cost"], max(abs(r["dE"]), 1e-4), r["value"]) for r in rows
               if r["knob"] == k and "rel_cost" in r and not r["reference"]]
        if not pts:
            continue
        ax.plot([p[0] for p in pts], [p[1] for p in pts], m + "-", label=k)
        for x, y, label in pts:
            ax.annotate(label, (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
    scatter = [r.get("scatter_E") for r in rows if r["knob"] == "seed" and r.get("scatter_E")]
    if scatter:
        ax.axhline(scatter[0], color="grey", ls="--", lw=1, label="E2 scatter across seeds")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("cost / cost of the reference value (prepare + 1 % E2 test)")
    ax.set_ylabel("|E2 / E2(reference) - 1|   (floor 1e-4)")
    ax.set_title("speed against accuracy per knob (reference value at cost 1, error 0: not shown)", fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fd, tmp = tempfile.mkstemp(dir=Path(path).parent, prefix=Path(path).name + ".", suffix=".png")
    os.close(fd)
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def write_markdown(path, table, command):
    block = (f"<!-- table:begin -->\nMade by `{command}`\n\n{table}"
             f"\n![frontier](speed_accuracy.png)\n<!-- table:end -->")
    path = Path(path)
    text = path.read_text() if path.exists() else "# Speed against accuracy\n\n<!-- table:begin -->\n<!-- table:end -->\n"
    a, b = text.find("<!-- table:begin -->"), text.find("<!-- table:end -->")
    if a < 0 or b < 0:
        text = text.rstrip() + "\n\n" + block + "\n"
    else:
        text = text[:a] + block + text[b + len("<!-- table:end -->"):]
    _write_atomic(path, text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grains", type=int, default=500)
    ap.add_argument("--a2", type=float, default=2.25)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", type=int, default=3, help="seeds of the sample-size knob")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--max-cycles", type=int, default=400_000, help="cycle limit of each phase")
    ap.add_argument("--full-strain", type=float, default=0.05,
                    help="strain of the full test for the peak friction angle (0: skip)")
    ap.add_argument("--knobs", default="all", help="comma separated, run in this order")
    ap.add_argument("--jobs", type=int, default=1,
                    help="configurations run at once (each in its own process, --threads each)")
    ap.add_argument("--timeout", type=float, default=1800, help="seconds per configuration")
    ap.add_argument("--out", default="docs")
    ap.add_argument("--resume", action="store_true", help="keep results already in the JSON")
    ap.add_argument("--retry-errors", action="store_true", help="with --resume: rerun failed ones")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.one:
        print("RESULT " + json.dumps(run_one(json.loads(args.one), args.full_strain)), flush=True)
        return

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    knobs = knob_table(args)
    wanted = list(knobs) if args.knobs == "all" else args.knobs.split(",")
    unknown = set(wanted) - set(knobs)
    if unknown:
        ap.error(f"unknown knobs {sorted(unknown)}; choose from {sorted(knobs)}")
    store_path = out / "speed_accuracy.json"
    store = json.loads(store_path.read_text()) if args.resume and store_path.exists() else {}
    results = dict(store.get("results", {}))
    command = "python scripts/speed_accuracy.py " + " ".join(sys.argv[1:] if argv is None else argv)
    named, todo = {}, []
    for knob, (desc, ref, values) in knobs.items():
        named[knob] = (desc, ref, [(label, _key(spec, args.full_strain)) for label, spec in values])
    for knob in wanted:                       # in the order asked for, each key once
        for label, spec in knobs[knob][2]:
            key = _key(spec, args.full_strain)
            done = key in results and ("error" not in results[key] or not args.retry_errors)
            if not done and key not in [k for k, _, _, _ in todo]:
                todo.append((key, knob, label, spec))
    lock = threading.Lock()

    def run(task):
        key, knob, label, spec = task
        print(f"[{time.strftime('%H:%M:%S')}] {knob} = {label} ...", file=sys.stderr, flush=True)
        r = run_subprocess(spec, args.full_strain, args.timeout)
        print(f"    {knob} = {label}: " + ("error: " + r["error"] if "error" in r else
              "E2 %.4g Pa, porosity %.4f, %.1f s" % (r["E2"], r["porosity"], r["process_s"])),
              file=sys.stderr, flush=True)
        with lock:
            results[key] = r
            _write_atomic(store_path, json.dumps(dict(command=command, results=results), indent=1))

    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        list(pool.map(run, todo))
    named = {k: named[k] for k in wanted}
    rows = compare(named, results)
    _write_atomic(store_path, json.dumps(dict(command=command, results=results, rows=rows), indent=1))
    table = markdown_table(rows)
    print(table)
    write_markdown(out / "speed_accuracy.md", table, command)
    plot(rows, out / "speed_accuracy.png")


if __name__ == "__main__":
    main()
