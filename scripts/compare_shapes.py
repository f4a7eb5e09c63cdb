"""Clumps against exact ellipses, sample by sample (issue 14): a Markdown table.

For every (a2, case, seed) finished in both study folders (``samples/*/summary.json``,
as `reproduce_paper.py` writes them, clumps in the first, ellipses in the second) it
prints porosity, coordination, E1, E2, their ratio, the peak friction angle, the fitted
Eq. 3 phi of P(theta_a), the kinematic prediction from the sample's own table and the
wall time, each as clump / ellipse: the difference is the clump model's own effect.

    python scripts/compare_shapes.py docs/paper_results runs/ellipses_2000
"""
import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(1, str(HERE.parent))

import study  # noqa: E402

COLUMNS = (("porosity", "porosity", "{:.3f}", 1.0), ("Z", "coordination", "{:.2f}", 1.0),
           ("E1 (MPa)", "E1", "{:.1f}", 1e-6), ("E2 (MPa)", "E2", "{:.1f}", 1e-6),
           ("peak phi (deg)", "peak_friction_angle_deg", "{:.1f}", 1.0),
           ("phi fit (Eq. 3)", "phi_fit", "{:.2f}", 1.0),
           ("E1 kinematic, table (MPa)", "E1_kinematic_table", "{:.1f}", 1e-6),
           ("wall time (s)", "wall_time_s", "{:.0f}", 1.0))


def finished(folder, shape):
    """{(a2, case, seed): row} of the finished samples of `shape` in a study folder."""
    rows = {}
    for path in sorted((Path(folder) / "samples").glob(f"*_{shape}_seed_*/summary.json")):
        name = path.parent.name        # a2_3.0_case_1_clump_seed_0
        parts = name.split("_")
        spec = study.SampleSpec(float(parts[1]), int(parts[3]), shape, int(parts[-1]))
        rows[(spec.a2, spec.case, spec.seed)] = study.sample_row(spec, path.parent)
    return rows


def cell(row, key, fmt, scale):
    value = row.get(key)
    return "-" if value is None or value == "" else fmt.format(float(value) * scale)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("clumps", type=Path)
    ap.add_argument("ellipses", type=Path)
    args = ap.parse_args(argv)
    clumps, ellipses = finished(args.clumps, "clump"), finished(args.ellipses, "ellipse")
    both = sorted(set(clumps) & set(ellipses))
    if not both:
        raise SystemExit("no (a2, case, seed) finished in both folders")
    print("| a2 | case | seed | " + " | ".join(c[0] for c in COLUMNS) + " | E1/E2 |")
    print("|---" * (len(COLUMNS) + 4) + "|")
    for key in both:
        c, e = clumps[key], ellipses[key]
        cells = [f"{cell(c, k, f, s)} / {cell(e, k, f, s)}" for _, k, f, s in COLUMNS]
        ratio = f"{c['E1'] / c['E2']:.2f} / {e['E1'] / e['E2']:.2f}"
        print(f"| {key[0]} | {key[1]} | {key[2]} | " + " | ".join(cells) + f" | {ratio} |")


if __name__ == "__main__":
    main()
