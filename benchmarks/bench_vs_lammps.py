"""Our engine against LAMMPS on the same packing, same steps, same time step.

    python -m benchmarks.bench_vs_lammps [--sizes 2000 20000 64000] [--no-clumps]
        [--dense-clumps] [--precision float64 float32] [--threads 2] [--steps N]
        [--repeat 3] [--binaries /work/venv/bin/lmp [/usr/bin/lmp]] [--no-omp]
        [--check-steps 2000] [--check-sizes ...] [--no-check] [--json]

Scenes: the disk packings of ``benchmarks.packing.make_packing`` (phi = 0.84 at 2,000
disks, 0.85 at 20,000 and 64,000; ``--phi`` overrides) and the rigid clumps (2,000 grains
x 20 member disks, a2 = 1.56, the project's template ``make_clump(1.56, 20, R)``) of
``lammps_peer.clump_packing``: by default the loose, contact-free step-3 state; with
``--dense-clumps`` the re-confined contacting sample of ``benchmarks.dense_clumps``.

Both codes run the same number of steps from the same state with the same time step
(dt = 0.1 sqrt(m_min/kN), no damping): an untimed warm-up of 100 steps (LAMMPS ``run
100``; ours: Engine construction, which compiles, + 100 steps) then ``steps`` timed steps
(LAMMPS "Loop time"; ours ``Engine.step(steps)``). LAMMPS runs serial, on 2 MPI ranks and,
where the build has OPENMP, 1 rank x 2 OpenMP threads; the best of these is the reference.
Ours runs at ``--threads`` (default 2) in float64 and float32, each configuration in its
own process. All configurations are interleaved within each of ``--repeat`` rounds and
the best round of each is kept (the 2 cores are shared with other jobs).

Physics check (``--check-steps``, default 2000 steps in all, 100 of them warm-up; dense
clumps at most ``CLUMP_CHECK_STEPS``, see below): from
the same state, serial LAMMPS and our engine (float64 and float32, 2 threads, leapfrog
started at v(-dt/2) = v(0) - dt/2 F(0)/m so that it follows LAMMPS's velocity-Verlet
trajectory) must agree on the mean disk-disk contact stress (clumps: the mean normal wall
stress) and the kinetic energy within the relative tolerances ``TOL`` below (clumps: the
stress only; a dense clump sample is not at rest and its KE measures chaos). Clump physics
is judged on a deterministic sequence, a clump hitting a wall at three tilts, against
LAMMPS and the rigid-body closed form (``clump_impact_check``).
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from benchmarks import lammps_peer as lp
from benchmarks.bench_engine import default_phi, default_steps
from benchmarks.engine_peer import clump_scene, disk_scene, run_worker

# tolerances of the physics check (relative), per scene, for float64, chosen from the
# measured differences (benchmarks/README.md: disks 2e-6 in stress and 3e-3 in KE after
# 2000 steps; dense clumps 1e-3-1e-2). float32 is held to the same numbers and passes
# since its positions are float64 (KE within 2.6e-3 of LAMMPS, 8e-4 of our float64;
# float32 positions in box coordinates would miss it by 14-90x; see the README).
TOL = {"disks": dict(stress=1e-3, ke=1e-2), "clumps": dict(stress=2e-2, ke=2e-2)}
# The dense clump sample is not at rest (KE 0.03 J sloshing between the grains and the
# springs), and two codes' trajectories of it part chaotically, seeded by the contact
# lever arm (LAMMPS r, ours r - overlap / 2): KE within 1.8e-3 after 600 steps in one
# run, 56 % below in another. Its KE is reported, not judged; its mean wall stress is
# judged (0.6 % in both). The clump physics is judged on a deterministic sequence instead:
# one clump hitting a wall at IMPACT_ANGLES (its rebound velocity and spin set by its mass,
# inertia and lever arm), against LAMMPS and the rigid-body closed form (measured: both
# codes 2.5e-4 v0 and 1e-4 of the spin from the closed form, the clump turning while in
# contact; ours equal to LAMMPS's printed 6 digits).
CLUMP_CHECK_STEPS = 600
IMPACT_ANGLES = (0.0, 0.7, 1.2)
IMPACT_TOL = dict(velocity=1e-3, omega=1e-3, duration_steps=2, peer=1e-5)   # peer: ours - LAMMPS
TARGETS = {"disks_small": 0.5, "disks": 1.0, "clumps": 1.0}


def lammps_configs(binaries, omp=True):
    for b in binaries:
        info = lp.lammps_info(b)
        tag = "PyPI" if info["argv"][0] != info["binary"] else "Debian"
        yield dict(binary=b, ranks=1, omp_threads=1, label=f"{tag} {info['version'].split(' - ')[0]}, serial")
        if info["mpirun"]:
            yield dict(binary=b, ranks=2, omp_threads=1, label=f"{tag}, 2 MPI ranks")
        if omp and info["openmp"]:
            yield dict(binary=b, ranks=1, omp_threads=2, label=f"{tag}, 2 OpenMP threads")


def default_binaries():
    """The PyPI build next to this Python (MPI and OpenMP), else whatever find_lammps finds."""
    cand = os.path.join(os.path.dirname(sys.executable), "lmp")
    if os.path.exists(cand):
        return [cand]
    found = lp.find_lammps()
    return [found] if found else []


def _run_lammps(case, cfg, steps, warmup=100):
    kw = dict(ranks=cfg["ranks"], omp_threads=cfg["omp_threads"], binary=cfg["binary"],
              warmup=warmup)
    if case["scene"] == "disks":
        pk, dt, _ = disk_scene(case["n"], case["seed"], case["phi"])
        return lp.run_lammps(pk, steps, dt=dt, **kw)
    pk, dt, _ = clump_scene(case["n"], case["seed"], case.get("dense", False))
    return lp.run_lammps_clumps(steps, dt=dt, packing=pk, **kw)


def _ours_spec(case, threads, precision, steps, warmup=100, **extra):
    return dict(scene=case["scene"], n=case["n"], phi=case.get("phi"), seed=case["seed"],
                dense=case.get("dense", False), threads=threads, precision=precision,
                steps=steps, warmup=warmup, **extra)


def race(case, lcfgs, threads, precisions, steps, repeat, log):
    """Interleaved rounds; returns (lammps results per config, ours per config)."""
    lam = {c["label"]: [] for c in lcfgs}
    ours = {(t, p): [] for t in threads for p in precisions}
    for rep in range(repeat):
        for c in lcfgs:
            try:
                r = _run_lammps(case, c, steps)
            except Exception as exc:  # keep racing with the other configurations
                log(f"# LAMMPS {c['label']} failed: {exc}")
                continue
            lam[c["label"]].append(r)
            log(f"# {case['name']} round {rep + 1}: LAMMPS {c['label']}: "
                f"{r['disk_steps_per_s'] / 1e6:.2f} M disk-steps/s")
        for t, p in ours:
            r = run_worker(_ours_spec(case, t, p, steps))
            ours[(t, p)].append(r)
            log(f"# {case['name']} round {rep + 1}: ours {t} threads {p}: "
                f"{r['disk_steps_per_s'] / 1e6:.2f} M disk-steps/s")
    return lam, ours


def physics_check(case, total_steps, threads, binary, log):
    """Same state, same total steps: LAMMPS serial vs ours (float64, float32)."""
    warm = 100
    if case["scene"] == "clumps":
        total_steps = min(total_steps, CLUMP_CHECK_STEPS)
    steps = max(total_steps - warm, 1)
    if case["scene"] == "disks":
        pk, dt, _ = disk_scene(case["n"], case["seed"], case["phi"])
        ref = lp.run_lammps(pk, steps, dt=dt, binary=binary, warmup=warm)
        ref_stress = ref["mean_stress"]
    else:
        pk, dt, _ = clump_scene(case["n"], case["seed"], case.get("dense", False))
        ref = lp.run_lammps_clumps(steps, dt=dt, packing=pk, binary=binary, warmup=warm)
        # LAMMPS's rigid-body virial mixes the wall forces' moments into the pair virial,
        # so for clumps compare the mean normal wall stress from the final wall overlaps
        ref_stress = float(np.mean(ref["wall_stress"]))
    out = dict(case=case["name"], steps=total_steps, lammps_mean_stress=ref_stress,
               stress_kind="disk-disk contact stress" if case["scene"] == "disks"
               else "mean normal wall stress",
               lammps_kinetic_energy=ref["kinetic_energy"],
               lammps_wall_stress=list(map(float, ref["wall_stress"])), ours={})
    for p in ("float64", "float32"):
        r = run_worker(_ours_spec(case, threads, p, steps, warm, measure=True, matched_start=True))
        ours_stress = r["mean_stress"] if case["scene"] == "disks" else float(np.mean(r["wall_stress"]))
        r["mean_stress"] = ours_stress
        ds = (ours_stress - ref_stress) / ref_stress if ref_stress else ours_stress
        dk = (r["kinetic_energy"] - ref["kinetic_energy"]) / ref["kinetic_energy"]
        tol = TOL[case["scene"]]
        ok = (abs(ds) <= tol["stress"] or (not ref_stress and abs(ours_stress) < 1e-6)) \
            and (abs(dk) <= tol["ke"] or case["scene"] == "clumps")   # clumps: see IMPACT_ANGLES
        out["tolerance"] = tol
        out["ours"][p] = dict(mean_stress=r["mean_stress"], kinetic_energy=r["kinetic_energy"],
                              wall_stress=r["wall_stress"], coordination=r["coordination"],
                              rel_stress=ds, rel_ke=dk, ok=bool(ok))
        log(f"# check {case['name']} {p}: stress {r['mean_stress']:.6g} vs {ref_stress:.6g} "
            f"({ds:+.2e}), KE {r['kinetic_energy']:.6g} vs {ref['kinetic_energy']:.6g} "
            f"({dk:+.2e}) -> {'ok' if ok else 'FAIL'}")
    return out


def ours_clump_wall_impact(offsets, radii, angle, ref, precision="float64"):
    """Our engine on `lammps_peer.clump_wall_impact`'s sequence, with LAMMPS's body mass
    and inertia (`ref`): final vx, vy, omega and the contact duration (s)."""
    from taichi_dem import Assembly, Engine, Material, Numerics, measure
    m_k = lp.DENSITY * np.pi * np.asarray(radii) ** 2 * lp.THICKNESS
    body = np.asarray(offsets) - (m_k[:, None] * np.asarray(offsets)).sum(axis=0) / m_k.sum()
    a = Assembly(x=[[ref["x0"], 0.0]], angle=[angle], mass=[ref["mass"]],
                 inertia=[ref["inertia"]], area=[np.pi * float(np.sum(np.asarray(radii) ** 2))],
                 disk_body=np.zeros(len(radii), int), disk_offset=body, disk_radius=radii,
                 v=[[-0.01, 0.0]])
    e = Engine(a, (-0.01, 0.01, -0.01, 0.01),
               Material(kn=lp.KN, kt=lp.KT, mu=0.0, wall_kn=lp.KN, wall_kt=lp.KT, wall_mu=0.0,
                        density=lp.DENSITY, thickness=lp.THICKNESS),
               Numerics(dt=ref["dt"], damping=0.0, precision=precision))
    touching = 0
    for _ in range(ref["steps"]):
        e.step()
        touching += e.wall_force.to_numpy()[0] > 0
    v, w = measure.synchronous_velocities(e)
    return dict(vx=float(v[0, 0]), vy=float(v[0, 1]), omega=float(w[0]),
                duration=touching * ref["dt"])


def clump_impact_check(binary, log, a2=1.56, n_members=20, v0=0.01):
    """One clump (the project's template) hitting a wall at each of IMPACT_ANGLES: LAMMPS
    and ours (same mass and inertia) against the closed form of a rigid body's elastic
    impact: impulse J = 2 m_eff v0, m_eff = 1 / (1/m + d^2/I) (d: the lever arm of the
    touching member), vx = -v0 + J/m, omega = -J d / I, duration pi sqrt(m_eff / kN)."""
    from taichi_dem.clump_shape import make_clump
    shape = make_clump(a2, n_members, 1e-3)
    rows, ok = [], True
    for angle in IMPACT_ANGLES:
        ref = lp.clump_wall_impact(shape.offsets, shape.radii, angle, v0, binary=binary)
        impulse = 2 * ref["m_eff"] * v0
        closed = dict(vx=-v0 + impulse / ref["mass"], vy=0.0,
                      omega=-impulse * ref["lever"] / ref["inertia"],
                      duration=np.pi * np.sqrt(ref["m_eff"] / lp.KN))
        ours = ours_clump_wall_impact(shape.offsets, shape.radii, angle, ref)
        w_scale = max(abs(closed["omega"]), v0 / float(shape.radii.max()) * 1e-3)
        row = dict(angle=angle, closed=closed, lammps={k: ref[k] for k in closed}, ours=ours)
        for name, got in (("lammps", ref), ("ours", ours)):
            good = (abs(got["vx"] - closed["vx"]) <= IMPACT_TOL["velocity"] * v0
                    and abs(got["vy"]) <= IMPACT_TOL["velocity"] * v0
                    and abs(got["omega"] - closed["omega"]) <= IMPACT_TOL["omega"] * w_scale
                    and abs(got["duration"] - closed["duration"])
                    <= IMPACT_TOL["duration_steps"] * ref["dt"])
            if name == "ours":    # the same sequence as LAMMPS's, to its printed digits
                good = good and abs(got["vx"] - ref["vx"]) <= IMPACT_TOL["peer"] * v0 \
                    and abs(got["omega"] - ref["omega"]) <= IMPACT_TOL["peer"] * w_scale
            row[f"{name}_ok"] = bool(good)
            ok &= good
        rows.append(row)
        log(f"# impact a2={a2} angle {angle}: vx closed {closed['vx']:.6g} LAMMPS "
            f"{ref['vx']:.6g} ours {ours['vx']:.6g}; omega {closed['omega']:.6g} / "
            f"{ref['omega']:.6g} / {ours['omega']:.6g}; duration {closed['duration']:.6g} / "
            f"{ref['duration']:.6g} / {ours['duration']:.6g} -> "
            f"{'ok' if row['lammps_ok'] and row['ours_ok'] else 'FAIL'}")
    return dict(case=f"clump a2={a2} x{n_members} wall impact", rows=rows, ok=bool(ok),
                tolerance=IMPACT_TOL)


def print_tables(result):
    """The Markdown tables of a result (``--json`` output can be re-printed with
    ``python -m benchmarks.bench_vs_lammps --tables FILE``)."""
    rows, lammps_rows, checks = result["rows"], result["lammps"], result["checks"]
    print("\n| case | disks | threads | precision | steps | ours steps/s | ours M disk-steps/s "
          "| LAMMPS best (config) | LAMMPS steps/s | LAMMPS M disk-steps/s | ratio | target |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        note = f" ({r['note']})" if r["note"] else ""
        print(f"| {r['case']}{note} | {r['n_disks']:,} | {r['threads']} | {r['precision']} "
              f"| {r['steps']} | {r['steps_per_s']:.0f} | {r['disk_steps_per_s'] / 1e6:.2f} "
              f"| {r['lammps_config']} | {r['lammps_steps_per_s']:.0f} "
              f"| {r['lammps_disk_steps_per_s'] / 1e6:.2f} | {r['ratio']:.2f} "
              f"| >= {r['target']:.1f} {'met' if r['ratio'] >= r['target'] else 'NOT met'} |")
    print("\nLAMMPS configurations (best of the rounds, M disk-steps/s; all rounds):")
    print("| case | LAMMPS | steps | M disk-steps/s | rounds |")
    print("|---|---|---|---|---|")
    for r in lammps_rows:
        allr = " / ".join(f"{x / 1e6:.2f}" for x in r["all"])
        print(f"| {r['case']} | {r['config']} | {r['steps']} | {r['disk_steps_per_s'] / 1e6:.2f} | {allr} |")
    if checks:
        print(f"\nPhysics check (from the same state; relative tolerances {TOL}):")
        print("| case | steps | precision | stress | ours / LAMMPS (Pa) | rel. diff "
              "| KE ours / LAMMPS (J) | rel. diff | ok |")
        print("|---|---|---|---|---|---|---|---|---|")
        for c in checks:
            for p, o in c["ours"].items():
                print(f"| {c['case']} | {c['steps']} | {p} | {c.get('stress_kind', 'contact' if c['case'].startswith('disks') else 'wall')} | {o['mean_stress']:.6g} / {c['lammps_mean_stress']:.6g} "
                      f"| {o['rel_stress']:+.1e} | {o['kinetic_energy']:.6g} / "
                      f"{c['lammps_kinetic_energy']:.6g} | {o['rel_ke']:+.1e} | "
                      f"{'yes' if o['ok'] else 'NO'} |")
        print("\n(clumps: KE reported, not judged; the clump physics is judged by the impact check)")
    impact = result.get("impact")
    if impact:
        print(f"\nClump-wall impact ({impact['case']}; tolerances {impact['tolerance']}, "
              "velocities of v0, spin of its closed form, duration in steps):")
        print("| angle | vx closed / LAMMPS / ours (m/s) | omega closed / LAMMPS / ours (rad/s) "
              "| duration closed / LAMMPS / ours (s) | LAMMPS ok | ours ok |")
        print("|---|---|---|---|---|---|")
        for r in impact["rows"]:
            c, l, o = r["closed"], r["lammps"], r["ours"]
            print(f"| {r['angle']} | {c['vx']:.6g} / {l['vx']:.6g} / {o['vx']:.6g} "
                  f"| {c['omega']:.6g} / {l['omega']:.6g} / {o['omega']:.6g} "
                  f"| {c['duration']:.6g} / {l['duration']:.6g} / {o['duration']:.6g} "
                  f"| {'yes' if r['lammps_ok'] else 'NO'} | {'yes' if r['ours_ok'] else 'NO'} |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[2000, 20000, 64000],
                    help="disk packings (none: clumps only)")
    ap.add_argument("--no-clumps", action="store_true")
    ap.add_argument("--dense-clumps", action="store_true",
                    help="clumps from the re-confined contacting sample (benchmarks.dense_clumps)")
    ap.add_argument("--grains", type=int, default=2000)
    ap.add_argument("--threads", type=int, nargs="+", default=[2])
    ap.add_argument("--precision", nargs="+", default=["float64", "float32"],
                    choices=["float64", "float32"])
    ap.add_argument("--steps", type=int, default=None, help="timed steps (default 1.5e7 / disks)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--binaries", nargs="+", default=None,
                    help="LAMMPS executables (default: the PyPI build next to this Python)")
    ap.add_argument("--no-omp", action="store_true")
    ap.add_argument("--phi", type=float, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--check-steps", type=int, default=2000)
    ap.add_argument("--check-sizes", type=int, nargs="*", default=None,
                    help="disk sizes for the physics check (default: all; clumps always)")
    ap.add_argument("--no-check", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--tables", metavar="FILE", default=None,
                    help="print the tables of a saved --json result and exit")
    a = ap.parse_args(argv)
    if a.tables:
        with open(a.tables) as fh:
            print_tables(json.load(fh))
        return None

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    binaries = a.binaries or default_binaries()
    lcfgs = list(lammps_configs(binaries, omp=not a.no_omp))
    cases = [dict(scene="disks", n=n, phi=a.phi or default_phi(n), seed=a.seed, n_disks=n,
                  name=f"disks {n}") for n in a.sizes]
    if not a.no_clumps:
        cases.append(dict(scene="clumps", n=a.grains, seed=a.seed, dense=a.dense_clumps,
                          n_disks=a.grains * 20,
                          name=f"clumps {a.grains}x20" + (" dense" if a.dense_clumps else "")))
    rows, lammps_rows, checks = [], [], []
    for case in cases:
        steps = a.steps or default_steps(case["n_disks"])
        lam, ours = race(case, lcfgs, a.threads, a.precision, steps, a.repeat, log)
        best_l = {k: max(v, key=lambda r: r["disk_steps_per_s"]) for k, v in lam.items() if v}
        for k, r in best_l.items():
            lammps_rows.append(dict(case=case["name"], config=k, steps=steps,
                                    steps_per_s=r["steps_per_s"],
                                    disk_steps_per_s=r["disk_steps_per_s"],
                                    all=[x["disk_steps_per_s"] for x in lam[k]],
                                    breakdown_pct=r.get("breakdown_pct"),
                                    command=r.get("command")))
        ref_label = max(best_l, key=lambda k: best_l[k]["disk_steps_per_s"])
        ref = best_l[ref_label]
        contact = ""
        if case["scene"] == "clumps":
            target = TARGETS["clumps"]
            contact = "dense, contacting" if case.get("dense") else "loose, no contacts"
        else:
            target = TARGETS["disks_small"] if case["n"] <= 2000 else TARGETS["disks"]
        for (t, p), rs in ours.items():
            b = max(rs, key=lambda r: r["disk_steps_per_s"])
            rows.append(dict(case=case["name"], scene=case["scene"], n=case["n"],
                             n_disks=case["n_disks"], threads=t, precision=p, steps=steps,
                             steps_per_s=b["steps_per_s"], disk_steps_per_s=b["disk_steps_per_s"],
                             all=[r["disk_steps_per_s"] for r in rs],
                             lammps_config=ref_label, lammps_steps_per_s=ref["steps_per_s"],
                             lammps_disk_steps_per_s=ref["disk_steps_per_s"],
                             ratio=b["disk_steps_per_s"] / ref["disk_steps_per_s"],
                             target=target, note=contact,
                             compile_s=min(r["compile_s"] for r in rs)))
        if not a.no_check and (case["scene"] == "clumps" or a.check_sizes is None
                               or case["n"] in a.check_sizes):
            checks.append(physics_check(case, a.check_steps, a.threads[-1], binaries[0], log))
    impact = None
    if not a.no_check and not a.no_clumps:
        impact = clump_impact_check(binaries[0], log)
    result = dict(rows=rows, lammps=lammps_rows, checks=checks, repeat=a.repeat,
                  check_steps=a.check_steps, tolerances=TOL, impact=impact)
    if a.json:
        print(json.dumps(result, indent=1, default=float))
    else:
        print_tables(result)
    return rows


if __name__ == "__main__":
    main()
