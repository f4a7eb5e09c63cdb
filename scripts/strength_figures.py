"""The strength study's figures (PNG) from the committed files of one size (issue 29).

One panel column per case, a colour per a2, the exact ellipses (disks at a2 = 1) as thin
lines and the clumps of the same scene as thick dashed ones, one seed per scene (the
lowest; the tables have the others):

- q_p_volume.png: q/p (walls, running mean) and the volume change 1 - V/V0 (%) against
  the axial strain (%);
- anisotropies.png: each anisotropy projected on the loading axis, a_k cos 2(theta_k -
  pi/2) (positive along the vertical load), against the axial strain;
- friction_angles.png: the peak and large-strain friction angles (deg) against a2, every
  seed (lines through the lowest), clumps as diamonds;
- roses.png: contact normal roses (share of the contacts per direction) at the peak and
  at the end, a row per case and moment, a column per a2; the clumps' as a black outline.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from strength_study import (ROSE_BINS, SMOOTH, STEADY_WINDOW, TERMS, read_columns,
                            running_mean)

CASES = (1, 2, 3)


def _load(docs):
    samples = sorted(p.parent for p in Path(docs).glob("*/strength.json"))
    if not samples:
        raise SystemExit(f"error: no samples under {docs}")
    info = [json.loads((s / "strength.json").read_text()) for s in samples]
    for r, s in zip(info, samples):
        r["_folder"] = s
    return info


def _first_seeds(info):
    """One sample per (a2, case, shape): the lowest seed."""
    best = {}
    for r in info:
        key = (r["a2"], r["case"], r["shape"])
        if key not in best or r["seed"] < best[key]["seed"]:
            best[key] = r
    return sorted(best.values(), key=lambda r: (r["a2"], r["case"], r["shape"]))


def _in_case(r, case):
    """Disks (one case: orientation means nothing) are drawn in every case's column."""
    return r["case"] == case or r["shape"] == "disk"


def _styles(plt, info):
    a2s = sorted({r["a2"] for r in info})
    colour = {a: plt.cm.viridis(0.9 * i / max(len(a2s) - 1, 1)) for i, a in enumerate(a2s)}

    def kw(r):
        clump = r["shape"] == "clump"
        return dict(color=colour[r["a2"]], ls="--" if clump else "-", lw=2.4 if clump else 1.2)
    return a2s, colour, kw


def _legend(ax, a2s, colour, with_clumps):
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color=colour[a], label=f"a2 = {a:g}") for a in a2s]
    if with_clumps:
        handles.append(Line2D([], [], color="k", ls="--", lw=2.4, label="clumps"))
    ax.legend(handles=handles, fontsize=7)


def _save(plt, fig, path, dpi):
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def curves(plt, info, figdir):
    drawn = _first_seeds(info)
    a2s, colour, kw = _styles(plt, info)
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), sharex=True, sharey="row")
    for j, case in enumerate(CASES):
        for r in (r for r in drawn if _in_case(r, case)):
            rec = read_columns(r["_folder"] / "shear" / "record.csv")
            c = read_columns(r["_folder"] / "stress_strain.csv")
            axes[0, j].plot(100 * rec["axial_strain"], running_mean(rec["q_over_p"], SMOOTH), **kw(r))
            volume = 1 - (1 - c["axial_strain"]) * (1 - c["lateral_strain"])
            axes[1, j].plot(100 * c["axial_strain"], 100 * volume, **kw(r))
        axes[0, j].set_title(f"case {case}")
        axes[1, j].set_xlabel("axial strain (%)")
    axes[0, 0].set_ylabel(f"q/p (walls, running mean of {SMOOTH})")
    axes[1, 0].set_ylabel("1 - V/V0 (%), contraction > 0")
    _legend(axes[0, 0], a2s, colour, any(r["shape"] == "clump" for r in drawn))
    _save(plt, fig, figdir / "q_p_volume.png", 110)


def anisotropies(plt, info, figdir):
    drawn = _first_seeds(info)
    a2s, colour, kw = _styles(plt, info)
    fig, axes = plt.subplots(3, len(TERMS), figsize=(16, 9), sharex=True, sharey=True)
    for i, case in enumerate(CASES):
        for r in (r for r in drawn if _in_case(r, case)):
            rec = read_columns(r["_folder"] / "shear" / "record.csv")
            for ax, k in zip(axes[i], TERMS):   # signed: + along the (vertical) loading axis
                along = rec[f"a_{k}"] * np.cos(2 * (rec[f"theta_{k}"] - np.pi / 2))
                ax.plot(100 * rec["axial_strain"], along, **kw(r))
        for ax, k in zip(axes[i], TERMS):
            ax.axhline(0, color="0.6", lw=0.5)
            ax.set_title(f"case {case}: a_{k} cos 2(theta_{k} - pi/2)", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("axial strain (%)")
    _legend(axes[0, 0], a2s, colour, any(r["shape"] == "clump" for r in drawn))
    _save(plt, fig, figdir / "anisotropies.png", 100)


def friction_angles(plt, info, figdir):
    style = {1: "-", 2: "--", 3: ":"}
    fig, ax = plt.subplots(figsize=(6, 4))
    for case in CASES:   # lines through the first seed, bare markers for the others
        of_case = [r for r in info if (r["case"] == case and r["shape"] == "ellipse")
                   or r["shape"] == "disk"]
        first = min(r["seed"] for r in of_case)
        for line, rows in ((True, [r for r in of_case if r["seed"] == first]),
                           (False, [r for r in of_case if r["seed"] != first])):
            rows = sorted(rows, key=lambda r: r["a2"])
            x, ls = [r["a2"] for r in rows], style[case] if line else "none"
            ax.plot(x, [r["phi_peak"] for r in rows], marker="o", ls=ls, color=f"C{case}",
                    label=f"peak, case {case}" if line else None)
            ax.plot(x, [r["phi_ss"] for r in rows], marker="s", ls=ls, color=f"C{case}", mfc="none",
                    label=f"end ({STEADY_WINDOW:.0%} window), case {case}" if line else None)
        clumps = sorted((r for r in info if r["case"] == case and r["shape"] == "clump"),
                        key=lambda r: r["a2"])
        if clumps:   # clumps: diamonds beside the ellipses' lines
            ax.plot([r["a2"] for r in clumps], [r["phi_peak"] for r in clumps], "D", ms=7,
                    color=f"C{case}", mec="k", label=f"peak, case {case}, clumps")
            ax.plot([r["a2"] for r in clumps], [r["phi_ss"] for r in clumps], "D", ms=7,
                    mfc="none", mec=f"C{case}")
    ax.set_xlabel("a2")
    ax.set_ylabel("friction angle (deg)")
    ax.legend(fontsize=7)
    _save(plt, fig, figdir / "friction_angles.png", 120)


def roses(plt, info, figdir):
    drawn = _first_seeds(info)
    a2s, colour, _ = _styles(plt, info)
    rows = [(case, where) for case in CASES for where in ("peak", "end")]
    fig, axes = plt.subplots(len(rows), len(a2s), figsize=(1.55 * len(a2s), 1.6 * len(rows)),
                             subplot_kw=dict(projection="polar"), squeeze=False)
    edges = np.linspace(0, np.pi, ROSE_BINS + 1)
    width = np.pi / ROSE_BINS
    for i, (case, where) in enumerate(rows):
        for j, a2 in enumerate(a2s):
            ax = axes[i, j]
            here = [r for r in drawn if r["a2"] == a2 and r["case"] == case]
            if not here:
                ax.axis("off")
                continue
            shares = [np.array(r[f"rose_{where}"], float) for r in here]
            shares = [x / x.sum() for x in shares]
            ax.set_ylim(0, 1.05 * max(x.max() for x in shares))
            for r, share in zip(here, shares):
                for shift in (0.0, np.pi):      # normals are axial: draw both halves
                    if r["shape"] == "clump":
                        ax.step(np.append(edges[:-1], np.pi) + shift, np.append(share, share[-1]),
                                where="post", color="k", lw=1.0)
                    else:
                        ax.bar(edges[:-1] + shift, share, width=width, align="edge",
                               color=colour[a2])
            ax.set_xticklabels([])
            ax.set_yticklabels([])
            ax.set_title(f"a2 = {a2:g}, case {case}, {where}", fontsize=6)
    fig.suptitle("contact normal roses (share per direction; black outline: clumps)", fontsize=9)
    _save(plt, fig, figdir / "roses.png", 90)


def draw(docs):
    """Write the four PNGs into DOCS/figures from the samples' committed files."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    info = _load(docs)
    figdir = Path(docs) / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    for figure in (curves, anisotropies, friction_angles, roses):
        figure(plt, info, figdir)
    print(f"figures -> {figdir}")
