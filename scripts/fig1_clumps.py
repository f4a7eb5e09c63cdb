"""Paper Fig. 1: the clump of disks for each Table 1 shape factor, over its ideal ellipse.

    python scripts/fig1_clumps.py [--out out/fig1_clumps.png] [--table]

One panel per a2 in {1.0, 1.21, 1.56, 2.25, 3.0} with its Table 1 number of disks:
member disks filled, the ideal ellipse (semi-axes a*R, R/a) outlined on top, the disk of
radius a*R that the clump replaces dashed; roughness / R and the union's area error in the
panel title.  The PNG is written atomically (temporary name in the same folder, then
os.replace).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Ellipse  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from taichi_dem.clump_shape import TABLE1_DISKS, make_clump  # noqa: E402


def _fmt(a2: float) -> str:
    text = f"{a2:.2f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


#: Extra (a2, N) rows of the docs table besides Table 1 (paper Fig. 4 compares 8 and 12
#: disks for circular grains).
EXTRA_ROWS = [(1.0, 8), (1.0, 24), (1.0, 48), (2.25, 16), (2.25, 56), (3.0, 16), (3.0, 64)]


def table() -> str:
    """Markdown table of the Table 1 clumps and of a few other N."""
    lines = [
        "| a2 | N | roughness / R | area error | J error | largest member radius / R | reach |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    rows = [(a2, n, "Table 1") for a2, n in sorted(TABLE1_DISKS.items())]
    rows += [(a2, n, "") for a2, n in EXTRA_ROWS]
    for a2, n, note in rows:
        s = make_clump(a2, n)
        lines.append(
            f"| {_fmt(a2)} | {n}{' (Table 1)' if note else ''} | {s.roughness:.4f} | "
            f"{100 * s.area_error:+.2f} % | {100 * s.inertia_error:+.2f} % | "
            f"{s.max_member_radius / s.radius:.3f} | {s.reach:.3f} |"
        )
    return "\n".join(lines)


def draw(out: Path) -> None:
    cases = sorted(TABLE1_DISKS.items())
    fig, axes = plt.subplots(1, len(cases), figsize=(3.0 * len(cases), 3.4), constrained_layout=True)
    lim = math.sqrt(max(a2 for a2, _ in cases)) * 1.05
    for ax, (a2, n) in zip(axes, cases):
        s = make_clump(a2, n)
        A, B = s.semi_axes
        ax.add_patch(Circle((0, 0), math.sqrt(a2) * s.radius, fill=False, ls="--", lw=0.8, ec="0.6"))
        for (x, y), r in zip(s.offsets, s.radii):
            ax.add_patch(Circle((x, y), r, fc="#9ecae1", ec="#3182bd", lw=0.6, alpha=0.55))
        ax.add_patch(Ellipse((0, 0), 2 * A, 2 * B, fill=False, ec="#d62728", lw=1.3))
        ax.plot(s.offsets[:, 0], s.offsets[:, 1], ".", ms=2.5, color="#08306b")
        ax.set_title(
            f"$a^2$ = {_fmt(a2)}, N = {n}\nroughness {s.roughness:.4f} R\n"
            f"area {100 * s.area_error:+.2f} %, J {100 * s.inertia_error:+.2f} %",
            fontsize=9,
        )
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle("Clumps of disks for elliptical grains (paper Fig. 1, Table 1); red: ideal ellipse", fontsize=10)

    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.stem}.", suffix=".tmp.png")
    os.close(fd)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the usual file mode
        fig.savefig(tmp, dpi=150, format="png")
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    finally:
        plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/fig1_clumps.png"), help="PNG path")
    parser.add_argument("--table", action="store_true", help="also print the docs/clumps.md table")
    args = parser.parse_args(argv)
    if args.table:
        print(table())
    draw(args.out)
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
