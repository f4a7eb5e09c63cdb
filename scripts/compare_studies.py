"""Two studies sample by sample: a Markdown table, each cell first / second.

For every sample finished in both study folders (``samples/*/summary.json``, as
`reproduce_paper.py` writes them) it prints porosity, coordination, contact density N/V,
E1, E2, their ratio, the peak friction angle, the fitted Eq. 3 phi of P(theta_a), the
kinematic and static predictions from the sample's own table and the wall time.

Clumps against exact ellipses (issue 14; the difference is the clump model's own
effect), samples matched by (a2, case, seed):

    python scripts/compare_studies.py docs/paper_results runs/ellipses_2000 --shapes clump ellipse

The box of walls against the periodic cell (issue 15), samples matched by (a2, case,
shape, seed):

    python scripts/compare_studies.py runs/walls_500 runs/periodic_500
"""
import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(1, str(HERE.parent))

import study  # noqa: E402

COLUMNS = (("porosity", "porosity", "{:.3f}", 1.0), ("Z", "coordination", "{:.2f}", 1.0),
           ("N/V (1/mm^2)", "density", "{:.3f}", 1e-6),
           ("E1 (MPa)", "E1", "{:.1f}", 1e-6), ("E2 (MPa)", "E2", "{:.1f}", 1e-6),
           ("peak phi (deg)", "peak_friction_angle_deg", "{:.1f}", 1.0),
           ("phi fit (Eq. 3)", "phi_fit", "{:.2f}", 1.0),
           ("E1, E2 kinematic, table (MPa)", ("E1_kinematic_table", "E2_kinematic_table"),
            "{:.1f}", 1e-6),
           ("E1, E2 static, table (MPa)", ("E1_static_table", "E2_static_table"), "{:.1f}", 1e-6),
           ("wall time (s)", "wall_time_s", "{:.0f}", 1.0))


def finished(folder, shape=None):
    """{(a2, case, shape, seed): row} of the finished samples in a study folder, or
    {(a2, case, seed): row} of those of `shape`."""
    rows = {}
    for path in sorted((Path(folder) / "samples").glob("*_seed_*/summary.json")):
        parts = path.parent.name.split("_")        # a2_3.0_case_1_clump_seed_0
        spec = study.SampleSpec(float(parts[1]), int(parts[3]), parts[4], int(parts[-1]))
        if shape is None:
            rows[(spec.a2, spec.case, spec.shape, spec.seed)] = study.sample_row(spec, path.parent)
        elif spec.shape == shape:
            rows[(spec.a2, spec.case, spec.seed)] = study.sample_row(spec, path.parent)
    return rows


def cell(row, keys, fmt, scale):
    values = [row.get(k) for k in ((keys,) if isinstance(keys, str) else keys)]
    return ", ".join("-" if v is None or v == "" else fmt.format(float(v) * scale) for v in values)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("first", type=Path)
    ap.add_argument("second", type=Path)
    ap.add_argument("--shapes", nargs=2, metavar=("FIRST", "SECOND"),
                    help="compare the samples of one grain shape in the first folder with "
                         "those of another in the second (e.g. clump ellipse)")
    args = ap.parse_args(argv)
    shapes = args.shapes or (None, None)
    first, second = finished(args.first, shapes[0]), finished(args.second, shapes[1])
    both = sorted(set(first) & set(second))
    if not both:
        raise SystemExit("no sample finished in both folders")
    head = "| a2 | case | seed |" if args.shapes else "| a2 | case | shape | seed |"
    print(head + " " + " | ".join(c[0] for c in COLUMNS) + " | E1/E2 |")
    print("|---" * (len(COLUMNS) + head.count("|")) + "|")
    for key in both:
        a, b = first[key], second[key]
        cells = [f"{cell(a, k, f, s)} / {cell(b, k, f, s)}" for _, k, f, s in COLUMNS]
        ratio = f"{a['E1'] / a['E2']:.2f} / {b['E1'] / b['E2']:.2f}"
        print("| " + " | ".join(str(k) for k in key) + " | " + " | ".join(cells) + f" | {ratio} |")


if __name__ == "__main__":
    main()
