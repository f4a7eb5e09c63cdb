"""The paper study (issue 6): a sweep of biaxial samples over a2 and cases, the contact
statistics and moduli of every sample, the figures, snapshots and a video, and a report
that sets the numbers beside the paper's reported trends (REFERENCE section 4).

Used by ``scripts/reproduce_paper.py`` (the command line); importable on its own:

    import study
    specs = study.plan([1.0, 2.25], cases=[1], seeds=[0])
    ...

Every sample runs as its own process, ``python -m taichi_dem biaxial --scene
SAMPLE/scene.toml --out SAMPLE``, so each has a fresh Taichi runtime and can be rerun by
hand with the same command. The processes are started from a thread pool here (``--workers``)
or from tasks of a Dask cluster (``--scheduler``). A sample is finished when its
``summary.json`` exists (``run_biaxial`` writes it last, atomically); finished samples are
skipped on a rerun, after checking that they were run with the same scene.
"""
from __future__ import annotations

import csv
import html
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

PAPER_A2 = (1.0, 1.21, 1.56, 2.25, 3.0)
CASES = (1, 2, 3)
SCHEMES = ("kinematic", "static")
#: Scene keys a finished sample may differ in and still be reused (how it ran, not what).
RUNTIME_KEYS = {("numerics", "threads"), ("numerics", "arch")}


class StudyError(RuntimeError):
    """A sweep cannot start or a finished sample does not match the requested scene."""


# --------------------------------------------------------------------------- files
from taichi_dem.outputs import atomic_path  # noqa: E402  (one atomic writer for the project)


def write_text(path, text):
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def to_toml(data):
    """A scene dict ``{section: {key: value}}`` as TOML (``None`` values left out)."""
    lines = []
    for section, values in data.items():
        lines.append(f"[{section}]")
        for key, v in values.items():
            if v is None:
                continue
            if isinstance(v, bool):
                text = "true" if v else "false"
            elif isinstance(v, int):
                text = str(v)
            elif isinstance(v, float):
                text = repr(v)
            elif isinstance(v, str):
                text = json.dumps(v)
            else:
                raise StudyError(f"scene value {section}.{key}={v!r} cannot be written as TOML")
            lines.append(f"{key} = {text}")
        lines.append("")
    return "\n".join(lines)


def read_csv_columns(path):
    """A CSV with a header as ``{column: float array}``."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    names, body = rows[0], rows[1:]
    return {n: np.array([float(r[i]) for r in body]) for i, n in enumerate(names)}


# --------------------------------------------------------------------------- plan
GRAIN_SHAPES = ("clump", "ellipse")   # grains with an orientation (disks are the reference)


def fmt_a2(a2):
    return str(float(a2))


@dataclass(frozen=True)
class SampleSpec:
    """One sample of the sweep: shape factor, case, grain shape, seed."""
    a2: float
    case: int
    shape: str
    seed: int

    @property
    def name(self):
        return f"a2_{fmt_a2(self.a2)}_case_{self.case}_{self.shape}_seed_{self.seed}"

    @property
    def label(self):
        return "disks" if self.shape == "disk" else f"case {self.case}"

    @property
    def model_case(self):
        """Case of the analytic distributions: 1 for disks (uniform theta; Eq. 2 is uniform
        at a2 = 1, so this is also the isotropic case), else the sample's case."""
        return "1" if self.shape == "disk" else str(self.case)


def plan(a2_values=PAPER_A2, cases=CASES, seeds=(0,), round_clumps=True, shape="clump"):
    """The samples of a sweep, longest first (more member disks per grain).

    ``a2 = 1.0`` gives the disk reference once per seed (case 1: orientation means nothing
    for disks) and, when case 1 is swept, clumps are the grains and ``round_clumps``, the
    12-disk circular clumps of Table 1 in case 1 (same shape as the disks, rough surface:
    shows the clump model's own effect). ``a2 > 1`` gives grains of ``shape`` ('clump' or
    'ellipse', exact) for every case.
    """
    if shape not in GRAIN_SHAPES:
        raise StudyError(f"shape={shape!r} is not one of {list(GRAIN_SHAPES)}")
    specs = []
    for seed in seeds:
        for a2 in sorted({float(a) for a in a2_values}, reverse=True):
            if a2 == 1.0:
                specs.append(SampleSpec(1.0, 1, "disk", int(seed)))
                if round_clumps and 1 in cases and shape == "clump":
                    specs.append(SampleSpec(1.0, 1, "clump", int(seed)))
                continue
            for case in sorted(set(int(c) for c in cases)):
                specs.append(SampleSpec(a2, case, shape, int(seed)))
    specs.sort(key=lambda s: (-s.a2 if s.shape != "disk" else 0.0, s.case, s.seed))
    return specs


def scene_for(spec, base):
    """The validated scene of one sample: ``base`` (a Scene) with the sample's keys."""
    return base.with_changes(grains={"a2": float(spec.a2), "case": int(spec.case),
                                     "shape": spec.shape},
                             protocol={"seed": int(spec.seed)})


def _comparable(scene_dict):
    """A scene dict as the study compares scenes: with the defaults of keys that did not
    exist when it was written (a sample of 2026 without `protocol.boundary` ran walls),
    without what is how it ran rather than what it models."""
    from taichi_dem.scene import Scene, SceneError
    try:
        d = Scene.from_dict(json.loads(json.dumps(scene_dict))).to_dict()
    except SceneError:   # a key this version no longer knows: compare as written
        d = json.loads(json.dumps(scene_dict))
    d.pop("video", None)        # a recorded video is how a sample ran, not what it models
    for section, key in RUNTIME_KEYS:
        d.get(section, {}).pop(key, None)
    return d


def finished(folder):
    return (Path(folder) / "summary.json").is_file()


def check_finished(folder, scene_dict):
    """Raise StudyError if the finished sample in ``folder`` ran another scene."""
    summary = json.loads((Path(folder) / "summary.json").read_text())
    old, new = _comparable(summary.get("scene", {})), _comparable(scene_dict)
    diffs = [f"{s}.{k}: {old.get(s, {}).get(k)!r} -> {v!r}"
             for s, values in new.items() for k, v in values.items()
             if old.get(s, {}).get(k) != v]
    if diffs:
        raise StudyError(f"{folder} holds a finished sample of another scene ({'; '.join(diffs)}); "
                         "use another --out, or --force to rerun it")
    return summary


def checkpoint_action(folder, scene_dict):
    """What to do with an unfinished sample's ``checkpoint.npz`` (written by the engine
    every few minutes): ``"resume"`` (same scene: the engine continues the phase it was
    in), ``"fresh"`` (none, or one of the same sample run with other threads/arch, which
    the engine cannot resume: removed), or StudyError (another scene: use --force)."""
    path = Path(folder) / "checkpoint.npz"
    if not path.is_file():
        return "fresh"
    try:
        with np.load(path, allow_pickle=False) as f:
            saved = json.loads(str(f["meta"])).get("scene")
    except Exception:   # noqa: BLE001 - unreadable: a fresh run rewrites it
        path.unlink()
        return "fresh"
    if json.loads(json.dumps(saved)) == json.loads(json.dumps(scene_dict)):
        return "resume"
    old, new = _comparable(saved or {}), _comparable(scene_dict)
    if old == new:
        path.unlink()
        return "fresh"
    diffs = [f"{s}.{k}: {old.get(s, {}).get(k)!r} -> {v!r}"
             for s, values in new.items() for k, v in values.items() if old.get(s, {}).get(k) != v]
    raise StudyError(f"{path} is a checkpoint of another scene ({'; '.join(diffs)}); "
                     "use another --out, or --force to start it again")


# --------------------------------------------------------------------------- running
def run_sample(folder, toml_text, timeout=None, resume=False, checkpoint_every=None):
    """Run one sample in a fresh process (``python -m taichi_dem biaxial``) into ``folder``;
    ``resume``: continue from its checkpoint (``--resume``).

    Writes ``folder/scene.toml`` and ``folder/run.log`` (the process's output). Returns a
    dict: ``folder``, ``ok``, ``returncode``, ``wall_s``, ``host``, ``log_tail``. Runs the
    same on this machine or on a Dask worker (it imports nothing of the project).
    """
    import platform
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    scene_path = folder / "scene.toml"
    write_text(scene_path, toml_text)
    env = dict(os.environ, TI_SKIP_VERSION_CHECK="ON", ENABLE_TAICHI_HEADER_PRINT="0",
               PYTHONUNBUFFERED="1")
    cmd = [sys.executable, "-m", "taichi_dem", "biaxial", "--scene", str(scene_path),
           "--out", str(folder)]
    if resume:
        cmd.append("--resume")
    if checkpoint_every:
        cmd += ["--checkpoint-every", str(float(checkpoint_every))]
    t0 = time.perf_counter()
    with open(folder / "run.log", "w") as log:
        log.write(" ".join(cmd) + "\n")
        log.flush()
        try:
            rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            rc = -9
            log.write(f"\nkilled after {timeout} s\n")
    wall = time.perf_counter() - t0
    tail = (folder / "run.log").read_text()[-2000:]
    return dict(folder=str(folder), ok=rc == 0 and finished(folder), returncode=rc,
                wall_s=wall, host=platform.node(), log_tail=tail)


def run_local(jobs, workers, report, started=None):
    """Run ``jobs`` (argument tuples of :func:`run_sample`) with at most ``workers`` processes
    at a time; ``started(folder)`` is called as each process starts (progress)."""
    def run(job):
        if started is not None:
            started(job[0])
        return run_sample(*job)

    results = []
    with ThreadPoolExecutor(max_workers=max(1, int(workers))) as pool:
        futures = [pool.submit(run, job) for job in jobs]
        for fut in as_completed(futures):
            res = fut.result()
            report(res)
            results.append(res)
    return results


def run_dask(jobs, address, workers, threads, report):
    """Run ``jobs`` as tasks of a Dask cluster: ``address`` of a scheduler, or a local
    cluster of ``workers`` single-threaded worker processes when ``address`` is empty.

    The output folder must be visible to the workers at the same path (a shared file
    system when the cluster spans machines), and the workers' Python must have this
    project installed (``python -m taichi_dem`` runs there).
    """
    try:
        from dask.distributed import Client, LocalCluster, as_completed as dask_completed
    except ImportError:
        raise StudyError('--scheduler/--dask needs Dask: pip install "dask[distributed]"') from None
    try:   # ship this module's functions by value: the workers need not have scripts/
        import cloudpickle
        cloudpickle.register_pickle_by_value(sys.modules[__name__])
    except Exception:   # noqa: BLE001 - older cloudpickle: workers import `study` themselves
        pass
    cluster = None
    if address:
        client = Client(address)
    else:
        cluster = LocalCluster(n_workers=max(1, int(workers)), threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    results = []
    try:
        futures = [client.submit(run_sample, str(Path(job[0]).resolve()), *job[1:], pure=False,
                                 key=f"sample-{Path(job[0]).name}-{time.time_ns()}")
                   for job in jobs]
        for fut in dask_completed(futures):
            res = fut.result()
            report(res)
            results.append(res)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return results


# --------------------------------------------------------------------------- results
RESULT_COLUMNS = (
    "sample", "a2", "case", "shape", "seed", "n_grains", "n_disks", "n_contacts", "volume",
    "density", "porosity", "coordination", "E1", "E2", "nu12", "nu21",
    "peak_friction_angle_deg", "inertial_number",
    "E1_kinematic_table", "E2_kinematic_table", "E1_kinematic_table_se", "E2_kinematic_table_se",
    "E1_static_table", "E2_static_table", "E1_static_table_se", "E2_static_table_se",
    "model_case", "E1_kinematic_model", "E2_kinematic_model", "E1_static_model", "E2_static_model",
    "E1_kinematic_isotropic", "E2_kinematic_isotropic", "E1_static_isotropic", "E2_static_isotropic",
    "phi_fit", "phi_fit_se", "phi_eq3",
    "E1_initial", "E2_initial",
    "density_interior", "porosity_interior", "coordination_interior",
    "E1_kinematic_interior", "E2_kinematic_interior", "E1_static_interior", "E2_static_interior",
    "wall_time_s")


def sample_row(spec, folder):
    """One row of results.csv: the sample's summary and the predictions of both schemes,
    from its own contact table (all of it, and its contacts in the interior region away
    from the walls, over that region's volume) and from the analytic distributions at
    the interior ``N/V`` (the box's where the table's JSON has no interior)."""
    import homogenize
    from homogenize.distributions import phi_eq3
    from homogenize.schemes import from_contacts
    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text())
    table = homogenize.read_contacts(folder / "contacts.csv")
    s = table.sample
    density = s["n_contacts"] / s["volume"]
    inner = s.get("interior")
    row = dict(sample=spec.name, a2=spec.a2, case=spec.case, shape=spec.shape, seed=spec.seed,
               n_grains=summary["n_grains"], n_disks=summary["n_disks"],
               n_contacts=s["n_contacts"], volume=s["volume"], density=density,
               porosity=summary["porosity"], coordination=summary["coordination"],
               E1=summary["E1"], E2=summary["E2"], nu12=summary["nu12"], nu21=summary["nu21"],
               peak_friction_angle_deg=summary.get("peak_friction_angle_deg"),
               inertial_number=summary.get("inertial_number"), model_case=spec.model_case,
               wall_time_s=summary.get("wall_time_s"))
    if inner:
        x0, x1, y0, y1 = inner["region"]
        keep = ((table["cx"] >= x0) & (table["cx"] < x1) & (table["cy"] >= y0)
                & (table["cy"] < y1))
        row.update(density_interior=inner["density"], porosity_interior=inner["porosity"],
                   coordination_interior=inner["coordination"])
        for scheme in SCHEMES:
            m = from_contacts(table.normals[keep], table.branch[keep], s["kn"], s["kt"],
                              inner["volume"], scheme, groups=0)
            row[f"E1_{scheme}_interior"], row[f"E2_{scheme}_interior"] = m.E1, m.E2
    from taichi_dem.biaxial import INITIAL_STRAIN, secant_modulus
    for name in ("E1", "E2"):     # from the curves: also for samples run before the key
        row[f"{name}_initial"] = secant_modulus(
            read_csv_columns(folder / f"{name.lower()}_test.csv"), INITIAL_STRAIN)
    model_density = inner["density"] if inner else density
    for scheme in SCHEMES:
        m = homogenize.predict(table, scheme)
        row[f"E1_{scheme}_table"], row[f"E2_{scheme}_table"] = m.E1, m.E2
        se = m.stderr or {}
        row[f"E1_{scheme}_table_se"] = se.get("E1")
        row[f"E2_{scheme}_table_se"] = se.get("E2")
        for tag, case in (("model", spec.model_case), ("isotropic", "isotropic")):
            m = homogenize.model(spec.a2, case, density=model_density, radius=s["radius"],
                                 kn=s["kn"], kt=s["kt"], scheme=scheme)
            row[f"E1_{scheme}_{tag}"], row[f"E2_{scheme}_{tag}"] = m.E1, m.E2
    fit = homogenize.fit_phi(table["theta"])
    row["phi_fit"], row["phi_fit_se"] = fit["phi"], fit["stderr"]
    row["phi_eq3"] = phi_eq3(spec.a2, spec.case) if spec.shape in GRAIN_SHAPES and spec.case in (2, 3) else 0.0
    return row


def write_results(rows, path):
    def cell(v):
        if v is None:
            return ""
        if isinstance(v, float):
            return repr(v)
        return str(v)
    lines = [",".join(RESULT_COLUMNS)]
    lines += [",".join(cell(r.get(c)) for c in RESULT_COLUMNS) for r in rows]
    return write_text(path, "\n".join(lines) + "\n")


def _is(shape, wanted):
    return shape in GRAIN_SHAPES if wanted == "grains" else shape == wanted


def group(rows, value, shape="grains", case=None):
    """``{a2: (mean, std, n)}`` of ``value(row)`` over seeds, for one shape (and case);
    shape 'grains': clumps or ellipses, any grain but the disk reference."""
    out = {}
    for r in rows:
        if not _is(r["shape"], shape) or (case is not None and r["case"] != case):
            continue
        v = value(r)
        if v is None or not np.isfinite(v):
            continue
        out.setdefault(r["a2"], []).append(float(v))
    return {a2: (float(np.mean(v)), float(np.std(v, ddof=1)) if len(v) > 1 else 0.0, len(v))
            for a2, v in sorted(out.items())}


def _series(grouped):
    a2 = sorted(grouped)
    y = [grouped[a][0] for a in a2]
    err = [grouped[a][1] for a in a2]
    return {"a2": a2, "y": y, "yerr": err if any(e > 0 for e in err) else None}


# --------------------------------------------------------------------------- figures
def _pooled(specs, folders, column, keep):
    values = []
    for spec in specs:
        if keep(spec) and finished(folders[spec]):
            values.append(read_csv_columns(folders[spec] / "contacts.csv")[column])
    return np.concatenate(values) if values else np.zeros(0)


def _branch_model(dist, a2, radius, rng, n=40000, size_mix=True):
    """Normalised branch lengths of ``n`` contacts sampled from an analytic distribution
    (equal grains of radius R, or the size mix by number fractions), as a density curve."""
    from homogenize import branch_vector
    from homogenize.stats import normalised_branch_length
    th, ta, tb = dist.sample(rng, n)
    if size_mix:
        f = np.array([0.8, 1.0, 1.2])
        p = np.array([0.4, 0.325, 0.275])
        ra, rb = radius * rng.choice(f, n, p=p), radius * rng.choice(f, n, p=p)
    else:
        ra = rb = radius
    l = np.linalg.norm(branch_vector(th, ta, tb, a2, ra, rb), axis=-1)
    return normalised_branch_length(l, a2, radius)


def _density_curve(values, lo, hi, bins=60):
    d, e = np.histogram(values, bins=bins, range=(lo, hi), density=True)
    return 0.5 * (e[1:] + e[:-1]), d


def _interior(row, key):
    """``key_interior`` of a results row (the table's contacts away from the walls), or
    ``key_table`` for samples whose contact table has no interior region."""
    v = row.get(f"{key}_interior")
    return row.get(f"{key}_table") if v is None or v == "" else v


def make_figures(specs, rows, folders, figdir, log=print):
    """Every figure of the study into ``figdir``; returns ``{key: (path, caption)}``."""
    from homogenize.distributions import OrientationEq2, case_distribution, phi_eq3
    from homogenize.stats import normalised_branch_length
    from viz import plots
    figdir = Path(figdir)
    figdir.mkdir(parents=True, exist_ok=True)
    figs = {}
    done = [s for s in specs if finished(folders[s])]
    clumps = [s for s in done if s.shape in GRAIN_SHAPES]
    cases = sorted({s.case for s in clumps})
    radius = 1e-3
    if done:
        radius = json.loads((folders[done[0]] / "contacts.json").read_text())["radius"]
    rng = np.random.default_rng(0)

    # rose of P(theta), one per case at its largest a2 (disks if nothing else)
    for case in cases or [1]:
        pool = [s for s in clumps if s.case == case] or [s for s in done if s.shape == "disk"]
        if not pool:
            continue
        a2 = max(s.a2 for s in pool)
        sel = [s for s in pool if s.a2 == a2]
        theta = _pooled(sel, folders, "theta", lambda s: True)
        is_clump = sel[0].shape in GRAIN_SHAPES
        phi = phi_eq3(a2, case) if is_clump and case in (2, 3) else 0.0
        from homogenize import fit_phi
        fit = fit_phi(theta)["phi"] if theta.size else float("nan")
        models = {f"Eq. 3, phi = {phi:.3f}": (lambda t, p=phi: (1 - p * np.cos(2 * t)) / (2 * np.pi)),
                  f"fit, phi = {fit:.3f}": (lambda t, p=fit: (1 - p * np.cos(2 * t)) / (2 * np.pi))}
        what = f"a2 = {a2}, case {case}" if is_clump else "disks"
        path = figdir / f"rose_case{case}.png"
        plots.plot_rose(theta, model=models, path=path,
                        title=f"P(theta), {what} ({theta.size} contacts; paper Fig. 8b)")
        figs[f"rose_case{case}"] = (path, f"Rose diagram of contact normals P(theta), {what}, "
                                          "all seeds pooled, with Eq. 3 and the fitted phi (paper Fig. 8b).")

    # theta_a / theta_b histograms with Eq. 2, and branch lengths, per a2 of the main case
    main_case = 1 if 1 in cases else (cases[0] if cases else 1)
    for a2 in sorted({s.a2 for s in clumps if s.case == main_case}):
        sel = [s for s in clumps if s.case == main_case and s.a2 == a2]
        ta = _pooled(sel, folders, "theta_a", lambda s: True)
        tb = _pooled(sel, folders, "theta_b", lambda s: True)
        eq2 = OrientationEq2(a2)
        models = {"Eq. 2": eq2.pdf, "uniform": (lambda t: np.full_like(t, 1 / np.pi))}
        key = f"theta_ab_a2_{fmt_a2(a2)}"
        path = figdir / f"{key}.png"
        note = "" if main_case == 1 else " (for aligned grains Eq. 2 holds for theta_a - theta_a_max, not theta_a)"
        plots.plot_angle_histogram({"theta_a": ta, "theta_b": tb}, bins=18, models=models, path=path,
                                   title=f"a2 = {a2}, case {main_case} ({ta.size} contacts; paper Figs. 6, 7a)")
        figs[key] = (path, f"P(theta_a), P(theta_b) of a2 = {a2}, case {main_case}, against Eq. 2 "
                           f"and the uniform density (paper Figs. 6, 7a){note}.")
        if a2 > 1.0:
            l = _pooled(sel, folders, "l", lambda s: True)
            lam = normalised_branch_length(l, a2, radius)
            lo = min(-0.5, float(lam.min()) if lam.size else 0.0)
            hi = max(1.5, float(lam.max()) if lam.size else 1.0)
            dist = case_distribution(str(main_case), a2)
            iso = case_distribution("isotropic", a2)
            m_eq2 = _branch_model(dist, a2, radius, rng)
            m_iso = _branch_model(iso, a2, radius, rng)
            m_one = _branch_model(dist, a2, radius, rng, size_mix=False)
            models = {"Eq. 2, size mix": _density_curve(m_eq2, lo, hi),
                      "isotropic, size mix": _density_curve(m_iso, lo, hi),
                      "Eq. 2, equal grains": _density_curve(m_one, lo, hi)}
            key = f"branch_a2_{fmt_a2(a2)}"
            path = figdir / f"{key}.png"
            plots.plot_branch_length(lam, bins=24, models=models, range=(lo, hi), path=path,
                                     title=f"a2 = {a2}, case {main_case} ({lam.size} contacts; paper Fig. 7b)")
            figs[key] = (path, f"Normalised branch length (l - 2B)/(2A - 2B) of a2 = {a2}, case "
                               f"{main_case}, against contacts sampled from Eq. 2 and from the "
                               "isotropic distribution (paper Fig. 7b). A, B of the mean grain "
                               "R; the size mix spreads values outside [0, 1].")

    # stress-strain and volumetric curves, one figure per case (first seed)
    for case in cases or [1]:
        curves = {}
        pool = [s for s in done if (s.shape == "disk" and case == 1) or (s.shape in GRAIN_SHAPES and s.case == case)]
        seed0 = min((s.seed for s in pool), default=0)
        for s in sorted(pool, key=lambda s: (s.a2, s.shape != "disk")):
            if s.seed != seed0:
                continue
            f = folders[s] / "stress_strain.csv"
            if not f.is_file():
                f = folders[s] / "e2_test.csv"
            c = read_csv_columns(f)
            label = "disks" if s.shape == "disk" else f"a2 = {s.a2}"
            curves[label] = (c["axial_strain"], c["q"], c["volumetric_strain"])
        if curves:
            path = figdir / f"stress_strain_case{case}.png"
            plots.plot_stress_strain(curves, path=path, title=f"biaxial test, case {case}, seed {seed0} (paper Fig. 10)")
            figs[f"stress_strain_case{case}"] = (
                path, f"Deviatoric stress q (solid) and volumetric strain (dashed, contraction "
                      f"positive) against axial strain, vertical loading, case {case} (paper Fig. 10).")

    # porosity and moduli against a2
    def table_of(value, label_fmt="{}"):
        t = {}
        for case in cases:
            g = group(rows, value, "grains", case)
            if g:
                t[label_fmt.format(f"case {case}")] = _series(g)
        g = group(rows, value, "disk")
        if g:
            t[label_fmt.format("disks")] = _series(g)
        return t

    t = table_of(lambda r: r["porosity"])
    if t:
        path = figdir / "porosity.png"
        plots.plot_porosity_vs_a2(t, path=path, title="porosity after confinement (paper Fig. 11)")
        figs["porosity"] = (path, "Porosity against a2 per case, disks as the a2 = 1 reference "
                                  "(paper Fig. 11); error bars: standard deviation over seeds.")
    t = {}
    for case in cases:
        for e in ("E1", "E2"):
            g = group(rows, lambda r, e=e: r[e], "grains", case)
            if g:
                t[f"{e} case {case}"] = _series(g)
    for e in ("E1", "E2"):
        g = group(rows, lambda r, e=e: r[e], "disk")
        if g:
            t[f"{e} disks"] = _series(g)
    if t:
        path = figdir / "moduli_dem.png"
        plots.plot_moduli_vs_a2(t, path=path, title="DEM moduli (paper Fig. 12)")
        figs["moduli_dem"] = (path, "DEM moduli E1 (horizontal loading) and E2 (vertical) "
                                    "against a2 per case (paper Fig. 12).")
    for case in cases:
        t, styles = {}, {}

        def add(label, value, style=None, shape="grains"):
            g = group(rows, value, shape, case)
            if g:
                t[label] = _series(g)
                if style:
                    styles[label] = style

        dash = dict(ls="--", marker=None)
        dot = dict(ls=":", marker="x")
        if case == 1:
            mean = lambda a, b: None if a is None or b is None else 0.5 * (a + b)  # noqa: E731
            add("E DEM", lambda r: mean(r["E1"], r["E2"]))
            add("kinematic, Eq. 2", lambda r: mean(r["E1_kinematic_model"], r["E2_kinematic_model"]), dash)
            add("static, Eq. 2", lambda r: mean(r["E1_static_model"], r["E2_static_model"]), dash)
            add("kinematic, isotropic", lambda r: mean(r["E1_kinematic_isotropic"], r["E2_kinematic_isotropic"]), dict(ls="-.", marker=None))
            add("static, isotropic", lambda r: mean(r["E1_static_isotropic"], r["E2_static_isotropic"]), dict(ls="-.", marker=None))
            add("kinematic, table (interior)", lambda r: mean(_interior(r, "E1_kinematic"),
                                                              _interior(r, "E2_kinematic")), dot)
            add("static, table (interior)", lambda r: mean(_interior(r, "E1_static"),
                                                          _interior(r, "E2_static")), dot)
            g = group(rows, lambda r: mean(r["E1"], r["E2"]), "disk")
            if g:
                t["E DEM disks"] = _series(g)
            what = "E = (E1 + E2)/2"
            paper = "paper Fig. 13"
        else:
            for e in ("E1", "E2"):
                add(f"{e} DEM", lambda r, e=e: r[e])
                add(f"{e} kinematic", lambda r, e=e: r[f"{e}_kinematic_model"], dash)
                add(f"{e} static", lambda r, e=e: r[f"{e}_static_model"], dash)
                add(f"{e} static, table (interior)", lambda r, e=e: _interior(r, f"{e}_static"), dot)
            what = "E1, E2"
            paper = "paper Fig. 14"
        if t:
            path = figdir / f"moduli_case{case}.png"
            plots.plot_moduli_vs_a2(t, path=path, styles=styles, size=(760, 520),
                                    title=f"case {case}: DEM and schemes ({paper})")
            figs[f"moduli_case{case}"] = (
                path, f"Case {case}: {what} of the DEM against the kinematic and static schemes "
                      "from the analytic distributions at each sample's interior N/V (dashed; "
                      "Eq. 2 and, dash-dotted, isotropic angles) and from the contacts of the "
                      f"sample's own table in its interior region (dotted) ({paper}).")
    log(f"figures: {len(figs)} written to {figdir}")
    return figs


# --------------------------------------------------------------------------- media
PHASES = (("compacted", "after frictionless compaction (disks of radius aR)"),
          ("equilibrium", "after replacement and confinement (equilibrium, with force chains)"),
          ("final", "end of the full vertical biaxial test"))


def media_sample(specs, name=None):
    """The sample of the snapshots and video: the one called `name`, else the largest a2 of
    case 1 (clumps), first seed; None if `specs` is empty."""
    pick = [s for s in specs if s.name == name] if name else []
    if not pick and specs:
        case1 = [s for s in specs if s.case == 1 and s.shape in GRAIN_SHAPES] or list(specs)
        top = max(s.a2 for s in case1)
        pick = sorted((s for s in case1 if s.a2 == top), key=lambda s: s.seed)
    return pick[0] if pick else None


def make_media(spec, folder, outdir, size=(1200, 600), hold=12, fps=12, log=print):
    """Snapshots of each saved phase of one sample (title and colour keys in margins) and
    its video: the continuous video of the full test when the sample recorded one
    (``video/full.mp4``, from ``[video] phases = "full"``), copied as
    ``<sample>_full_test.mp4``; otherwise ``<sample>.mp4`` holding each phase state for
    ``hold`` frames (a sample run without a video keeps its phase states only)."""
    import contextlib
    import shutil
    from taichi_dem import biaxial
    from viz.compose import FrameLayout
    from viz.render import SnapshotRenderer
    from viz.video import VideoWriter
    from viz._atomic import atomic_path, save_png
    folder, outdir = Path(folder), Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    table = read_csv_columns(folder / "contacts.csv")
    shots = {}
    recorded = folder / "video" / "full.mp4"
    continuous = recorded.is_file()
    video = outdir / (f"{spec.name}_full_test.mp4" if continuous else f"{spec.name}.mp4")
    held = contextlib.nullcontext() if continuous else VideoWriter(video, fps=fps)
    with SnapshotRenderer(size) as r, held as v:
        for phase, words in PHASES:
            f = folder / "states" / f"{phase}.npz"
            if not f.is_file():
                continue
            st = dict(np.load(f))
            scene = dict(box=tuple(float(b) for b in st["box"]), **biaxial.drawing(st))
            oriented = phase != "compacted" and spec.shape != "disk"
            if not oriented:
                del scene["orientation"]
                scene["plain_color"] = (170, 170, 200)
            fmax = None
            if phase == "equilibrium":
                scene["contacts"] = biaxial.force_chains(st["x"], table)
                scene["chain_width"] = 0.2 * float(np.median(table["l"]))   # strongest: 0.2 l
                fmax = float(np.max(table["fn"])) if len(table["fn"]) else None
            layout = FrameLayout(size, orientation_key=oriented, force_key=fmax is not None)
            frame = layout.compose(r.frame(**scene), title=f"{spec.name}: {phase}", force_max=fmax)
            path = outdir / f"{phase}.png"
            save_png(path, frame)
            shots[phase] = (path, f"{phase}: {words}")
            for _ in range(0 if continuous else hold):
                v.append(frame)
        n_frames = 0 if continuous else v.n_frames
    if continuous:
        import imageio
        with atomic_path(video) as tmp:
            shutil.copyfile(recorded, tmp)
        with imageio.get_reader(video) as reader:
            n_frames = reader.count_frames()
    kind = "continuous video of the full test" if continuous else "video of the phase states"
    log(f"media: {len(shots)} snapshots and a {n_frames}-frame {kind} of {spec.name}")
    return shots, video, n_frames


# --------------------------------------------------------------------------- trends
def _case1_mean_E(rows, key1="E1", key2="E2"):
    """``{a2: mean over seeds of (E1 + E2)/2}``, case 1 clumps with the disks at a2 = 1."""
    g = group(rows, lambda r: 0.5 * (r[key1] + r[key2]), "grains", 1)
    d = group(rows, lambda r: 0.5 * (r[key1] + r[key2]), "disk")
    if 1.0 in d:
        g[1.0] = d[1.0]
    return {a: v[0] for a, v in sorted(g.items())}


def trends(rows):
    """The paper's reported trends (REFERENCE section 4, last paragraph), each judged from
    this run: ``[{'trend', 'paper', 'status', 'detail'}]``, status one of ``shown``,
    ``not shown``, ``not testable with this sweep``. Seed means are compared; with few
    grains the scatter between seeds can be larger than the effects."""
    NT = "not testable with this sweep"
    out = []

    def add(trend, paper, status, detail):
        out.append(dict(trend=trend, paper=paper, status=status, detail=detail))

    # 1. case 1 isotropy
    g1 = group(rows, lambda r: abs(r["E1"] - r["E2"]) / (r["E1"] + r["E2"]), "grains", 1)
    if g1:
        worst = max(g1, key=lambda a: g1[a][0])
        dev = g1[worst][0]
        add("Case 1 stays isotropic", "E1, E2 within about 7 % of their mean (7.3 % at most)",
            "shown" if dev <= 0.075 else "not shown",
            f"largest |E1 - E2| / (E1 + E2) over a2 (seed means): {100 * dev:.1f} % at a2 = {worst}; "
            + ", ".join(f"{a}: {100 * v[0]:.1f} %" for a, v in g1.items()))
    else:
        add("Case 1 stays isotropic", "E1, E2 within about 7 % of their mean", NT, "no case 1 clumps")

    # 2. porosity minimum just above a2 = 1
    p = group(rows, lambda r: r["porosity"], "grains", 1)
    pd = group(rows, lambda r: r["porosity"], "disk")
    ref = pd.get(1.0, p.get(1.0))
    above = {a: v[0] for a, v in p.items() if a > 1.0}
    if ref is None or len(above) < 2:
        add("Porosity drops for a2 just above 1, then rises",
            "up to about 30 % lower than disks near a2 = 1, looser beyond", NT,
            "needs the a2 = 1 reference and two a2 > 1 in case 1")
    else:
        a_min = min(above, key=above.get)
        drop = (ref[0] - above[a_min]) / ref[0]
        rises = max(above[a] for a in above if a > a_min) > above[a_min] if any(a > a_min for a in above) else False
        ok = a_min <= 1.56 and drop > 0 and rises
        add("Porosity drops for a2 just above 1, then rises",
            "up to about 30 % lower than disks near a2 = 1, looser beyond",
            "shown" if ok else "not shown",
            f"reference (a2 = 1) {ref[0]:.3f}; lowest {above[a_min]:.3f} at a2 = {a_min} "
            f"({100 * drop:.1f} % {'below' if drop >= 0 else 'above'} the reference); rises after it: {'yes' if rises else 'no'}; "
            + ", ".join(f"{a}: {v:.3f}" for a, v in above.items()))

    # 3. E peaks near a2 = 1.56
    E = _case1_mean_E(rows)
    if not (min(E, default=9) < 1.2 and any(1.2 <= a <= 1.6 for a in E) and max(E, default=0) > 1.6):
        add("E peaks near a2 = 1.56 (case 1)", "stiffer from 1.0 to 1.56, softer beyond", NT,
            "needs case 1 values below 1.2, in [1.2, 1.6] and above 1.6")
    else:
        a_max = max(E, key=E.get)
        near = 1.2 <= a_max <= 1.6
        add("E peaks near a2 = 1.56 (case 1)", "stiffer from 1.0 to 1.56, softer beyond",
            "shown" if near else "not shown",
            f"largest (E1 + E2)/2 at a2 = {a_max}: " + ", ".join(f"{a}: {v / 1e6:.2f}" for a, v in E.items())
            + " MPa (a2 = 1: disks)")

    # 4. case 2 at a2 = 3: E1/E2 > 3
    g2 = group(rows, lambda r: r["E1"] / r["E2"], "grains", 2)
    if 3.0 in g2:
        ratio = g2[3.0][0]
        add("Case 2 at a2 = 3.0: E1/E2 > 3", "E1/E2 greater than 3 (E1, E2 52 % from their mean)",
            "shown" if ratio > 3 else "not shown",
            f"E1/E2 = {ratio:.2f} (E1, E2 {100 * (ratio - 1) / (ratio + 1):.0f} % from their mean); "
            + ", ".join(f"{a}: {v[0]:.2f}" for a, v in g2.items())
            + "".join(f"; at 0.1 % strain {v[0]:.2f}" for a, v in group(
                rows, lambda r: r["E1_initial"] / r["E2_initial"] if r.get("E2_initial") else None,
                "grains", 2).items() if a == 3.0))
    else:
        add("Case 2 at a2 = 3.0: E1/E2 > 3", "E1/E2 greater than 3", NT, "needs case 2 at a2 = 3.0")

    # 5. Eq. 7: E1(case 2) = E2(case 3)
    c2 = {k: group(rows, lambda r, k=k: r[k], "grains", 2) for k in ("E1", "E2")}
    c3 = {k: group(rows, lambda r, k=k: r[k], "grains", 3) for k in ("E1", "E2")}
    common = sorted(set(c2["E1"]) & set(c3["E1"]))
    if common:
        devs = {}
        for a in common:
            d1 = abs(c2["E1"][a][0] - c3["E2"][a][0]) / (0.5 * (c2["E1"][a][0] + c3["E2"][a][0]))
            d2 = abs(c2["E2"][a][0] - c3["E1"][a][0]) / (0.5 * (c2["E2"][a][0] + c3["E1"][a][0]))
            devs[a] = (d1, d2)
        worst = max(max(v) for v in devs.values())
        add("Eq. 7: E1(case 2) = E2(case 3)", "equal within about 5 % of their mean",
            "shown" if worst <= 0.05 else "not shown",
            f"largest difference {100 * worst:.1f} % of the mean; per a2 "
            "(E1(2) vs E2(3), E2(2) vs E1(3)): "
            + ", ".join(f"{a}: {100 * d1:.1f} %, {100 * d2:.1f} %" for a, (d1, d2) in devs.items()))
    else:
        add("Eq. 7: E1(case 2) = E2(case 3)", "equal within about 5 % of their mean", NT,
            "needs cases 2 and 3 at the same a2")

    # 5b. porosity of cases 2 and 3 close to each other (Fig. 11)
    p2 = group(rows, lambda r: r["porosity"], "grains", 2)
    p3 = group(rows, lambda r: r["porosity"], "grains", 3)
    both = sorted(set(p2) & set(p3))
    paper_p = "cases 2 and 3 very close (the box's 2:1 aspect does not matter)"
    if both:
        gaps = {a: abs(p2[a][0] - p3[a][0]) / (0.5 * (p2[a][0] + p3[a][0])) for a in both}
        worst = max(gaps.values())
        add("Porosity of cases 2 and 3 close", paper_p, "shown" if worst <= 0.05 else "not shown",
            f"largest difference {100 * worst:.1f} % of their mean; "
            + ", ".join(f"{a}: {p2[a][0]:.3f} / {p3[a][0]:.3f}" for a in both))
    else:
        add("Porosity of cases 2 and 3 close", paper_p, NT, "needs cases 2 and 3 at the same a2")

    # 5c. along the grains E grows with a2; across it peaks near 1.56 (Fig. 12)
    paper_g = "along the grains E increases with a2; across them it peaks at 1.56, then falls"
    series = {}
    for case, along, across in ((2, "E1", "E2"), (3, "E2", "E1")):
        series[case] = ({a: v[0] for a, v in group(rows, lambda r, k=along: r[k], "grains", case).items()},
                        {a: v[0] for a, v in group(rows, lambda r, k=across: r[k], "grains", case).items()})
    testable = [c for c, (al, ac) in series.items()
                if len(al) >= 3 and min(al) < 1.5 and max(al) > 1.6]
    if testable:
        words, ok = [], True
        for c in testable:
            al, ac = series[c]
            a2s = sorted(al)
            grows = all(al[x] < al[y] for x, y in zip(a2s, a2s[1:]))
            peak = max(ac, key=ac.get)
            ok &= grows and 1.2 <= peak <= 1.6
            words.append(f"case {c}: along " + " < ".join(f"{al[a] / 1e6:.1f}" for a in a2s)
                         + f" MPa ({'grows' if grows else 'does not grow'}), across peaks at a2 = {peak}")
        add("Along the grains E grows, across it peaks at 1.56", paper_g,
            "shown" if ok else "not shown", "; ".join(words))
    else:
        add("Along the grains E grows, across it peaks at 1.56", paper_g, NT,
            "needs case 2 or 3 at three a2 spanning 1.5")

    # 5d. Eq. 3: the fitted phi of P(theta) against (a2 - 1)/4 in cases 2, 3
    from homogenize.distributions import phi_eq3
    fits = {c: group(rows, lambda r: r.get("phi_fit"), "grains", c) for c in (2, 3)}
    pairs = [(c, a, v[0], phi_eq3(a, c)) for c in (2, 3) for a, v in fits[c].items() if a > 1.0]
    paper_3 = "P(theta) = (1 - phi cos 2 theta) / 2 pi, phi = (a2 - 1)/4 (sign flips for case 3)"
    if pairs:
        worst = max(abs(fit - eq3) for _, _, fit, eq3 in pairs)
        add("Eq. 3 describes P(theta) in cases 2, 3", paper_3,
            "shown" if worst <= 0.1 else "not shown",
            f"largest |phi_fit - phi_eq3| = {worst:.2f}; "
            + ", ".join(f"case {c} a2 = {a}: {fit:.2f} vs {eq3:.2f}" for c, a, fit, eq3 in pairs))
    else:
        add("Eq. 3 describes P(theta) in cases 2, 3", paper_3, NT, "needs cases 2 or 3 with a2 > 1")

    # 6. Eq. 2 needed for the kinematic scheme to show the fall of E beyond 1.5
    K2 = _case1_mean_E(rows, "E1_kinematic_model", "E2_kinematic_model")
    KI = _case1_mean_E(rows, "E1_kinematic_isotropic", "E2_kinematic_isotropic")
    beyond = sorted(a for a in K2 if a >= 1.5)
    if len(beyond) < 2:
        add("Kinematic scheme needs Eq. 2 to show the fall of E beyond a2 = 1.5",
            "with Eq. 2 E falls beyond 1.5; isotropic angles do not", NT,
            "needs two case 1 values of a2 >= 1.5")
    else:
        lo, hi = beyond[0], beyond[-1]
        fall2, falli = K2[hi] < K2[lo], KI[hi] < KI[lo]
        dem = E.get(hi, float("nan")) < E.get(lo, float("nan"))
        add("Kinematic scheme needs Eq. 2 to show the fall of E beyond a2 = 1.5",
            "with Eq. 2 E falls beyond 1.5; isotropic angles do not",
            "shown" if fall2 and not falli else "not shown",
            f"kinematic (E1 + E2)/2 from a2 = {lo} to {hi}, at each sample's interior N/V: Eq. 2 "
            f"{K2[lo] / 1e6:.2f} -> {K2[hi] / 1e6:.2f} MPa ({'falls' if fall2 else 'does not fall'}), "
            f"isotropic {KI[lo] / 1e6:.2f} -> {KI[hi] / 1e6:.2f} MPa ({'falls' if falli else 'does not fall'}); "
            f"DEM {E.get(lo, float('nan')) / 1e6:.2f} -> {E.get(hi, float('nan')) / 1e6:.2f} MPa "
            f"({'falls' if dem else 'does not fall'})")
    return out


# --------------------------------------------------------------------------- report
REPORT_COLUMNS = (("sample", "sample", "{}"), ("n_grains", "grains", "{}"),
                  ("n_contacts", "contacts", "{}"), ("porosity", "porosity", "{:.4f}"),
                  ("coordination", "z", "{:.3f}"), ("E1", "E1 DEM", "{:.2f}"),
                  ("E2", "E2 DEM", "{:.2f}"), ("E1_kinematic_table", "E1 kin. table", "{:.2f}"),
                  ("E2_kinematic_table", "E2 kin. table", "{:.2f}"),
                  ("E1_static_table", "E1 stat. table", "{:.2f}"),
                  ("E2_static_table", "E2 stat. table", "{:.2f}"),
                  ("E1_kinematic_model", "E1 kin. model", "{:.2f}"),
                  ("E2_kinematic_model", "E2 kin. model", "{:.2f}"),
                  ("E1_static_model", "E1 stat. model", "{:.2f}"),
                  ("E2_static_model", "E2 stat. model", "{:.2f}"),
                  ("phi_fit", "phi fit", "{:.3f}"), ("wall_time_s", "time (s)", "{:.0f}"))
MPA = {"E1", "E2"}


def _cell(key, fmt, row):
    v = row.get(key)
    if v is None:
        return ""
    if key.split("_")[0] in MPA and isinstance(v, float):
        v = v / 1e6
    return fmt.format(v)


def write_report(out, rows, figs, shots, video, trend_list, settings, failed):
    """``report.md`` and ``report.html`` in ``out`` (relative links to figures and media)."""
    out = Path(out)
    rel = lambda p: os.path.relpath(p, out)  # noqa: E731
    md = ["# Paper study: elliptical grains, contact statistics and moduli", ""]
    md += ["Settings: " + ", ".join(f"{k} = {v}" for k, v in settings.items()), ""]
    if failed:
        md += [f"**{len(failed)} sample(s) failed**: " + ", ".join(failed) + " (see their run.log).", ""]
    md += ["## The paper's reported trends against this run", "",
           "| trend | paper | this run | numbers |", "| --- | --- | --- | --- |"]
    pipe = lambda text: str(text).replace("|", "\\|")  # noqa: E731
    md += [f"| {pipe(t['trend'])} | {pipe(t['paper'])} | **{t['status']}** | {pipe(t['detail'])} |"
           for t in trend_list]
    md += ["", "Seed means are compared; small samples scatter more than several of these "
           "effects (with one seed, a 'not shown' may be noise). Moduli in MPa below.", "",
           "## Samples (results.csv)", ""]
    md += ["| " + " | ".join(h for _, h, _ in REPORT_COLUMNS) + " |",
           "|" + " --- |" * len(REPORT_COLUMNS)]
    md += ["| " + " | ".join(_cell(k, f, r) for k, _, f in REPORT_COLUMNS) + " |" for r in rows]
    md += ["", "kin./stat.: kinematic and static schemes; table: from the sample's contact table; "
           "model: analytic distributions of the sample's case (disks: case 1, i.e. isotropic) at "
           "the sample's N/V; results.csv also has the isotropic-angle models, jackknife "
           "standard errors, Poisson ratios and the peak friction angle.", "", "## Figures", ""]
    for key, (path, caption) in figs.items():
        md += [f"![{key}]({rel(path)})", "", caption, ""]
    md += ["## Snapshots and video", ""]
    for key, (path, caption) in shots.items():
        md += [f"![{key}]({rel(path)})", "", caption, ""]
    continuous = bool(video) and Path(video).stem.endswith("_full_test")
    words = ("the full biaxial test as it ran (frames recorded by the engine, with q and the "
             "volumetric strain so far)" if continuous else
             "each saved phase state held for a second (the sample recorded no video)")
    if video:
        md += [f"Video: [{rel(video)}]({rel(video)}), {words}.", ""]
    write_text(out / "report.md", "\n".join(md))

    e = html.escape
    h = ["<!doctype html><html><head><meta charset='utf-8'><title>Paper study</title>",
         "<style>body{font-family:sans-serif;max-width:1300px;margin:auto}table{border-collapse:"
         "collapse;font-size:13px}td,th{border:1px solid #bbb;padding:3px 6px}"
         ".shown{color:#070}.not{color:#a00}.nt{color:#777}img{max-width:100%}</style></head><body>",
         "<h1>Paper study: elliptical grains, contact statistics and moduli</h1>",
         "<p>Settings: " + e(", ".join(f"{k} = {v}" for k, v in settings.items())) + "</p>"]
    if failed:
        h.append(f"<p><b>{len(failed)} sample(s) failed</b>: {e(', '.join(failed))}</p>")
    h.append("<h2>The paper's reported trends against this run</h2><table><tr><th>trend</th>"
             "<th>paper</th><th>this run</th><th>numbers</th></tr>")
    for t in trend_list:
        cls = {"shown": "shown", "not shown": "not"}.get(t["status"], "nt")
        h.append(f"<tr><td>{e(t['trend'])}</td><td>{e(t['paper'])}</td><td class='{cls}'><b>"
                 f"{e(t['status'])}</b></td><td>{e(t['detail'])}</td></tr>")
    h.append("</table><p>Seed means are compared; small samples scatter more than several of "
             "these effects. Moduli in MPa below.</p><h2>Samples (results.csv)</h2><table><tr>")
    h += [f"<th>{e(hd)}</th>" for _, hd, _ in REPORT_COLUMNS]
    h.append("</tr>")
    for r in rows:
        h.append("<tr>" + "".join(f"<td>{e(_cell(k, f, r))}</td>" for k, _, f in REPORT_COLUMNS) + "</tr>")
    h.append("</table><h2>Figures</h2>")
    for key, (path, caption) in figs.items():
        h.append(f"<figure><img src='{e(rel(path))}' alt='{e(key)}'><figcaption>{e(caption)}"
                 "</figcaption></figure>")
    h.append("<h2>Snapshots and video</h2>")
    for key, (path, caption) in shots.items():
        h.append(f"<figure><img src='{e(rel(path))}' alt='{e(key)}'><figcaption>{e(caption)}"
                 "</figcaption></figure>")
    if video:
        h.append(f"<video controls src='{e(rel(video))}' style='max-width:100%'></video>"
                 f"<p>Video: {e(words)}.</p>")
    h.append("</body></html>")
    write_text(out / "report.html", "\n".join(h) + "\n")
    return out / "report.html", out / "report.md"
