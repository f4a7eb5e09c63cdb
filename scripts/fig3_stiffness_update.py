"""Paper Fig. 3: two circular 12-disk clumps pressed together, normal force against
overlap, without the grain stiffness update, with it every 500 cycles and every cycle.

    python scripts/fig3_stiffness_update.py [--out out/fig3_stiffness_update.png]

Prints, for each setting, the largest relative error of the force against kN * overlap.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from taichi_dem.validation import press_clumps  # noqa: E402
from taichi_dem.outputs import atomic_path  # noqa: E402

KN = 1.5e7


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/fig3_stiffness_update.png")
    parser.add_argument("--cycles", type=int, default=30000, help="cycles of the press")
    args = parser.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    for every, label, style in ((0, "no update", "C3-"), (500, "update every 500 cycles", "C1-"),
                                (1, "update every cycle", "C0-")):
        r = press_clumps(update_every=every, cycles=args.cycles, max_overlap=0.2,
                         sample_every=10)
        touch = r["overlap"] > 0
        ov, f = r["overlap"][touch], r["force"][touch]
        error = np.abs(f / (KN * ov) - 1).max()
        print(f"{label:26s} largest |F / (kN u) - 1| = {error:.4f}, member contacts "
              f"{sorted(set(r['n_sub'][touch].tolist()))}")
        ax.plot(ov * 1e6, f, style, label=label, lw=1.5)
    ax.plot(ov * 1e6, KN * ov, "k--", lw=1, label="kN x overlap")
    ax.set_xlabel("normal interpenetration of the clumps (um)")
    ax.set_ylabel("normal contact force (N)")
    ax.set_title("Two 12-disk circular clumps pressed together (paper Fig. 3)")
    ax.legend()
    fig.tight_layout()
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, format="png")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
