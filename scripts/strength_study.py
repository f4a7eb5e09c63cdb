"""Shear strength and fabric under shear (issue 29): full biaxial tests over a2 and cases.

    python scripts/strength_study.py run --out out/strength --shape ellipse \\
        --a2 1.0 1.56 3.0 --cases 1 2 3 --seeds 0 --grains 500 --strain-limit 0.12
    python scripts/strength_study.py report --out out/strength --docs docs/strength_runs
    python scripts/strength_study.py figures --docs docs/strength_runs

`run`: every sample in its own process (`python -m taichi_dem biaxial --scene
SAMPLE/scene.toml --out SAMPLE`, scripts/study), one at a time; a sample whose
summary.json exists (written last, atomically) is skipped after checking its scene; a
killed one resumes from its checkpoint. The 1 % modulus tests run to `--small-strain`
only (default 0.1 %), the strength needs the full test. `report`: per sample,
OUT/<name>/strength.json (the measures below) and, into --docs, results.csv with one row
per sample and the small files of each sample (summary.json, strength.json,
shear/record.csv, stress_strain.csv). `figures`: PNGs from the --docs files.

Measures (q/p = (s1 - s3)/(s1 + s3) from the walls, sin of the mobilised friction angle;
strains from the box: eps_a, eps_l the engineering strains of the curve, the volume
change 1 - V/V0 = 1 - (1 - eps_a)(1 - eps_l), contraction positive, exact at any strain,
where the curve's volumetric_strain eps_a + eps_l holds only for small strains):
- peak: the largest q/p of the record smoothed by a running mean over SMOOTH records
  (phi_peak, deg; phi_peak_raw unsmoothed), and its axial strain;
- dilatancy angle at the peak: sin psi = -d eps_v / d gamma with the logarithmic strains
  eps_v = -ln(V/V0), gamma = ln((1 - eps_l)/(1 - eps_a)), from a straight-line fit over
  +-DILATANCY_WINDOW axial strain about the peak (psi > 0: dilating);
- steady state: over the last STEADY_WINDOW of axial strain, the fitted slopes of q/p and
  of the volume change against eps_a; steady when the change of q/p across the window is
  below STEADY_QP and the volume change below STEADY_EV (phi_ss from the window's mean
  q/p either way, `steady` says whether it qualified);
- anisotropies (homogenize.fabric) of the contact tables at the peak and at the end, with
  each term's contribution to the strength;
- lateral_stress_error: the largest relative departure of the servo-held lateral stress
  from its start (the test's confinement is held within it).
"""
from __future__ import annotations

import argparse
import csv
import json
import shutil
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(1, str(HERE.parent))

import study  # noqa: E402
from homogenize import fabric, read_contacts  # noqa: E402
from taichi_dem import Scene, SceneError  # noqa: E402
from taichi_dem.outputs import write_json  # noqa: E402

SMOOTH = 5                 # records in the running mean of q/p for the peak
DILATANCY_WINDOW = 0.005   # +- axial strain about the peak for the dilatancy fit
STEADY_WINDOW = 0.10       # axial strain at the end of the test for the steady state
STEADY_QP = 0.05           # largest change of q/p across that window (fitted line)
STEADY_EV = 0.005          # largest change of 1 - V/V0 across that window (fitted line)
TERMS = fabric.TERMS
ROSE_BINS = 18             # bins of the contact normal roses on [0, pi)


def read_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def running_mean(x, n):
    if len(x) < n:
        return x.copy()
    kernel = np.ones(n) / n
    core = np.convolve(x, kernel, mode="valid")
    pad = (len(x) - len(core)) // 2
    return np.concatenate([np.full(pad, np.nan), core, np.full(len(x) - len(core) - pad, np.nan)])


def slope(x, y):
    """Least-squares slope of y against x (nan with fewer than 2 points)."""
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


def strength_measures(curve):
    """Peak, dilatancy and steady-state measures of a stress_strain.csv curve (module doc)."""
    ea, el = curve["axial_strain"], curve["lateral_strain"]
    sa, sl = curve["sigma_axial"], curve["sigma_lateral"]
    qp = (sa - sl) / (sa + sl)
    ratio = (1 - ea) * (1 - el)          # V / V0
    ev = 1 - ratio
    smooth = running_mean(qp, SMOOTH)
    i = int(np.nanargmax(smooth))
    near = np.abs(ea - ea[i]) <= DILATANCY_WINDOW
    sin_psi = -slope(np.log((1 - el[near]) / (1 - ea[near])), -np.log(ratio[near]))
    end = ea >= ea[-1] - STEADY_WINDOW
    qp_change = slope(ea[end], qp[end]) * STEADY_WINDOW
    ev_change = slope(ea[end], ev[end]) * STEADY_WINDOW
    deg = lambda s: float(np.degrees(np.arcsin(np.clip(s, -1, 1))))
    return dict(phi_peak=deg(smooth[i]), phi_peak_raw=deg(np.max(qp)), strain_peak=float(ea[i]),
                q_over_p_peak=float(smooth[i]), psi_peak=deg(sin_psi),
                phi_ss=deg(np.mean(qp[end])), q_over_p_ss=float(np.mean(qp[end])),
                steady=bool(abs(qp_change) < STEADY_QP and abs(ev_change) < STEADY_EV),
                lateral_stress_error=float(np.max(np.abs(sl / sl[0] - 1))),
                qp_change_end=qp_change, ev_change_end=ev_change,
                strain_end=float(ea[-1]), ev_end=float(ev[-1]), ev_peak=float(ev[i]))


def table_measures(path):
    """Anisotropies and contributions of one kept contact table (homogenize.fabric), and
    `rose`: contact normal counts in ROSE_BINS bins of theta modulo pi from 0."""
    table = read_contacts(path)
    out = fabric.from_table(table)
    keep = [f"a_{k}" for k in TERMS] + [f"theta_{k}" for k in TERMS] + \
        [f"contribution_{k}" for k in TERMS] + ["q_over_p_table", "q_over_p_linear", "q_over_p_model"]
    rose = np.histogram(table["theta"] % np.pi, bins=ROSE_BINS, range=(0, np.pi))[0]
    return {k: out[k] for k in keep} | {"truncation_bound": out["truncation"]["bound"],
                                        "rose": rose.tolist()}


def analyse(folder):
    """strength.json of one finished sample folder (also returned)."""
    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text())
    result = dict(a2=summary["a2"], case=summary["case"], shape=summary["shape"],
                  seed=summary["seed"], n_grains=summary["n_grains"],
                  porosity=summary["porosity"], coordination=summary["coordination"],
                  wall_time_s=summary["wall_time_s"])
    result.update(strength_measures(read_columns(folder / "stress_strain.csv")))
    record = read_columns(folder / "shear" / "record.csv")
    for key in ("coordination", "sliding", "order"):
        for where, j in (("start", 0), ("end", -1)):
            result[f"{key}_{where}"] = float(record[key][j])
        result[f"{key}_peak"] = float(np.interp(result["strain_peak"], record["axial_strain"], record[key]))
    for where in ("peak", "end"):
        for k, v in table_measures(folder / "shear" / f"contacts_{where}.csv").items():
            result[f"{k}_{where}"] = v
    write_json(folder / "strength.json", result)
    return result


def specs_of(args):
    specs = study.plan(args.a2, cases=args.cases, seeds=args.seeds, shape=args.shape)
    if args.shape == "clump":   # a2 = 1.0: the round clumps; the disks are the ellipses' run
        specs = [s for s in specs if s.shape == "clump"]
    order = {float(a): i for i, a in enumerate(args.a2)}   # the order asked for
    return sorted(specs, key=lambda s: (order[s.a2], s.case, s.seed))


def base_scene(args):
    return Scene().with_changes(grains={"n": args.grains},
                                protocol={"full_strain": args.strain_limit,
                                          "small_strain": args.small_strain,
                                          "full_inertial_number": args.full_inertial_number},
                                numerics={"threads": args.threads})


def run(args):
    out = Path(args.out)
    base = base_scene(args)
    scenes = [(spec, study.scene_for(spec, base).to_dict()) for spec in specs_of(args)]  # all valid
    for spec, scene in scenes:
        folder = out / spec.name
        if study.finished(folder):
            study.check_finished(folder, scene)
            print(f"{spec.name}: finished, skipped", flush=True)
            continue
        resume = study.checkpoint_action(folder, scene) == "resume"
        result = study.run_sample(folder, study.to_toml(scene), resume=resume)
        print(f"{spec.name}: {'ok' if result['ok'] else 'FAILED'} in {result['wall_s']:.0f} s", flush=True)
        if result["ok"]:
            analyse(folder)


SMALL_FILES = ("scene.toml", "summary.json", "strength.json", "stress_strain.csv", "shear/record.csv",
               "shear/record.json")


def report(args):
    out, docs = Path(args.out), Path(args.docs)
    rows = []
    for folder in sorted(p.parent for p in out.glob("*/summary.json")):
        if not (folder / "shear" / "record.csv").exists():
            continue
        rows.append(dict(name=folder.name, **analyse(folder)))
        for name in SMALL_FILES:
            target = docs / folder.name / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(folder / name, target)
    if not rows:
        raise SystemExit(f"error: no finished sample with a shear record under {out}")
    cell = lambda v: f"{v:.6g}" if isinstance(v, float) else str(v)   # noqa: E731
    keys = [k for k, v in rows[0].items() if not isinstance(v, list)]
    # samples reported before and absent from OUT (another machine's) keep their rows
    kept = {}
    if (docs / "results.csv").exists():
        with open(docs / "results.csv", newline="") as f:
            kept = {r["name"]: r for r in csv.DictReader(f)}
    for r in rows:
        kept[r["name"]] = {k: cell(r[k]) for k in keys}
    lines = [",".join(keys)] + [",".join(kept[n].get(k, "") for k in keys) for n in sorted(kept)]
    study.write_text(docs / "results.csv", "\n".join(lines) + "\n")
    merged = read_results(docs / "results.csv")
    print(markdown(merged))
    print(f"{len(rows)} samples analysed, {len(merged)} in {docs / 'results.csv'}")


TABLE = (("a2", "{:g}"), ("case", "{}"), ("shape", "{}"), ("seed", "{}"), ("porosity", "{:.3f}"),
         ("phi_peak", "{:.1f}"), ("strain_peak", "{:.3f}"), ("psi_peak", "{:.1f}"),
         ("phi_ss", "{:.1f}"), ("steady", "{}"), ("ev_change_end", "{:.4f}"),
         ("a_c_peak", "{:.2f}"), ("a_n_peak", "{:.2f}"), ("a_t_peak", "{:.2f}"),
         ("a_l_peak", "{:.2f}"), ("a_lt_peak", "{:.2f}"), ("a_c_end", "{:.2f}"),
         ("a_n_end", "{:.2f}"), ("a_t_end", "{:.2f}"), ("a_l_end", "{:.2f}"),
         ("order_start", "{:.2f}"), ("order_end", "{:.2f}"), ("lateral_stress_error", "{:.3f}"),
         ("wall_time_s", "{:.0f}"))


def _ordered(rows):
    """Rows by seed, a2, case, shape: the order of both tables."""
    return sorted(rows, key=lambda r: (r["seed"], r["a2"], r["case"], r["shape"]))


def measures_table(rows):
    """Markdown lines: the main measures (friction and dilatancy angles in deg)."""
    lines = ["| " + " | ".join(k for k, _ in TABLE) + " |", "|" + "---|" * len(TABLE)]
    for r in _ordered(rows):
        lines.append("| " + " | ".join(f.format(r[k]) for k, f in TABLE) + " |")
    return lines


def contributions_table(rows):
    """Markdown lines: each anisotropy's contribution to q/p at the peak, their sum and
    the table's own q/p."""
    lines = ["| sample | c | n | t | l | lt | sum | table |", "|---|---|---|---|---|---|---|---|"]
    for r in _ordered(rows):
        cells = [f"{r[f'contribution_{k}_peak']:.3f}" for k in TERMS]
        cells += [f"{r['q_over_p_linear_peak']:.3f}", f"{r['q_over_p_table_peak']:.3f}"]
        lines.append(f"| {_label(r)} | " + " | ".join(cells) + " |")
    return lines


def sizes_table(small, large, sizes=("500", "2,000")):
    """Markdown lines: the samples run at both sizes (same a2, case, shape, seed), their
    porosity and friction angles (deg) at each size, and the largest difference of each."""
    key = lambda r: (r["a2"], r["case"], r["shape"], r["seed"])   # noqa: E731
    by_key = {key(r): r for r in small}
    pairs = [(by_key[key(r)], r) for r in _ordered(large) if key(r) in by_key]
    cols = (("porosity", "{:.3f}"), ("phi_peak", "{:.1f}"), ("phi_ss", "{:.1f}"))
    head = [f"{c}, {n}" for c, _ in cols for n in sizes]
    lines = ["| sample | seed | " + " | ".join(head) + " |", "|" + "---|" * (2 + len(head))]
    for a, b in pairs:
        cells = [f.format(r[c]) for c, f in cols for r in (a, b)]
        shape = "" if b["shape"] == "clump" else f", {b['shape']}"   # clumps: in the label
        lines.append(f"| {_label(b)}{shape} | {b['seed']} | " + " | ".join(cells) + " |")
    if pairs:
        most = [f.format(max(abs(b[c] - a[c]) for a, b in pairs)) for c, f in cols]
        lines.append("| largest difference | | " + " | ".join(f" | {m}" for m in most) + " |")
    return lines


def shapes_table(rows):
    """Markdown lines: each clump sample beside the exact ellipses (disks at a2 = 1) of its
    scene (same a2 and case, every seed): porosity, starting order S, friction angles (deg), wall time
    (s), the ellipses' as their range over the seeds."""
    cols = (("porosity", "{:.3f}"), ("order_start", "{:.2f}"), ("phi_peak", "{:.1f}"),
            ("phi_ss", "{:.1f}"), ("wall_time_s", "{:.0f}"))
    head = [f"{c}, {n}" for c, _ in cols for n in ("clumps", "ellipses")]
    lines = ["| sample | " + " | ".join(head) + " |", "|" + "---|" * (1 + len(head))]
    for c in _ordered([r for r in rows if r["shape"] == "clump"]):
        ell = [r for r in rows
               if r["shape"] in ("ellipse", "disk") and (r["a2"], r["case"]) == (c["a2"], c["case"])]
        if not ell:
            continue
        cells = []
        for col, f in cols:
            lo, hi = (f.format(v) for v in (min(r[col] for r in ell), max(r[col] for r in ell)))
            cells += [f.format(c[col]), lo if lo == hi else f"{lo}-{hi}"]
        lines.append(f"| {_label(c)} | " + " | ".join(cells) + " |")
    return lines


def markdown(rows):
    """Both tables (`measures_table`, `contributions_table`) as one Markdown text."""
    return "\n".join(measures_table(rows) + [""] + contributions_table(rows))


def read_results(path):
    """The rows of a study's results.csv (numbers as int or float)."""
    def value(v):
        for kind in (int, float):
            try:
                return kind(v)
            except ValueError:
                pass
        return v
    with open(path, newline="") as f:
        return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _label(r):
    return (f"a2 = {r['a2']:g}" + ("" if r["shape"] == "disk" else f", case {r['case']}")
            + (", clumps" if r["shape"] == "clump" else "")
            + (f", seed {r['seed']}" if r["seed"] else ""))


def figures(args):
    """The study's PNGs from the committed files (scripts/strength_figures.py)."""
    import strength_figures
    strength_figures.draw(args.docs)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the samples not yet finished (one process each)")
    r.add_argument("--out", default="out/strength")
    r.add_argument("--shape", choices=study.GRAIN_SHAPES, default="ellipse")
    r.add_argument("--a2", type=float, nargs="+", default=[1.0, 1.56, 3.0])
    r.add_argument("--cases", type=int, nargs="+", default=[1, 2, 3], choices=[1, 2, 3])
    r.add_argument("--seeds", type=int, nargs="+", default=[0])
    r.add_argument("--grains", type=int, default=500)
    r.add_argument("--strain-limit", type=float, default=0.12, help="axial strain of the full test")
    r.add_argument("--small-strain", type=float, default=0.001, help="strain of the modulus tests")
    r.add_argument("--full-inertial-number", type=float, default=1e-3,
                   help="inertial number of the full test (lower it for wide boxes: the lateral "
                        "walls' servo needs a speed proportional to it and to the box width)")
    r.add_argument("--threads", type=int, default=1)
    p = sub.add_parser("report", help="strength.json per sample, results.csv and the small files")
    p.add_argument("--out", default="out/strength")
    p.add_argument("--docs", default="docs/strength_runs")
    f = sub.add_parser("figures", help="PNGs from the committed files")
    f.add_argument("--docs", default="docs/strength_runs")
    args = ap.parse_args(argv)
    if args.command == "run":
        try:
            run(args)
        except (SceneError, study.StudyError) as exc:
            ap.error(str(exc))
    elif args.command == "report":
        report(args)
    else:
        figures(args)


if __name__ == "__main__":
    main()
