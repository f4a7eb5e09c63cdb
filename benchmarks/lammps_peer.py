"""LAMMPS side of the engine-vs-LAMMPS benchmark (same scene as our engine runs).

Scene: a dense frictional disk packing (``benchmarks.packing.make_packing``) in a
rectangular box with 4 fixed frictional walls, linear spring-slider contacts
(LAMMPS ``pair_style gran/hooke/history`` and ``fix wall/gran granular hooke ...
tangential linear_history ...`` = the same law for the walls, see ``wall_model``; no damping: gamma_n = gamma_t = 0), no gravity, 2D (thickness t = 1 m, so a disk of
radius r has mass density*pi*r^2*t and moment of inertia m r^2 / 2), time step
dt = 0.1*sqrt(m_min/kN).

Conventions checked on the installed LAMMPS builds (see benchmarks/README.md and
tests/test_lammps_peer.py):

* ``units si``; for ``gran/hooke/history`` Kn and Kt are spring constants in N/m (not
  divided by the effective mass): F_n = Kn*overlap - m_eff*gamma_n*v_n, and the
  tangential force is -Kt times the accumulated tangential displacement, capped at
  xmu*F_n. Two-disk head-on contact duration = pi*sqrt(m_eff/Kn) (test).
* ``atom_style sphere`` data files give a *3D* density: LAMMPS sets
  mass = 4/3*pi*r^3*density even with ``dimension 2`` (checked on 29Sep2021 and
  22Jul2025). We therefore write density_lammps = 0.75*density*t/r per atom so that
  mass = density*pi*r^2*t.
* ``fix nve/sphere disc`` uses I = m r^2/2 (2D disks).
* ``compute pressure`` in 2D divides the virial by the box *area* xprd*yprd; the box
  here is exactly the wall box, so the pair-virial pressure is the contact stress
  sigma = (1/V) sum f (x) l with V = W*H*t (compression positive), in Pa.
"""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

DENSITY = 2650.0  # kg/m^3
THICKNESS = 1.0  # m
KN = 1.5e7  # N/m
KT = 1.0e7  # N/m
MU = 0.45


def _f(x) -> str:
    """Full-precision float text (numpy 2 scalars' repr is not LAMMPS-readable)."""
    return repr(float(x))


# --------------------------------------------------------------------------- binaries

def find_lammps(binary: str | None = None) -> str | None:
    """Path of a LAMMPS executable: ``binary``, $LAMMPS_BINARY, lmp_serial/lmp_mpi/lmp
    on PATH, or the ``lmp`` of the PyPI wheel next to this Python. None if none."""
    if binary:
        p = shutil.which(binary) or (binary if os.path.exists(binary) else None)
        if p:
            return p
        raise FileNotFoundError(f"LAMMPS binary {binary!r} not found")
    env = os.environ.get("LAMMPS_BINARY")
    if env:
        p = shutil.which(env) or (env if os.path.exists(env) else None)
        if p:
            return p
    for name in ("lmp_serial", "lmp_mpi", "lmp"):
        p = shutil.which(name)
        if p:
            return p
    p = Path(sys.executable).parent / "lmp"
    return str(p) if p.exists() else None


def _resolve(binary: str) -> tuple[list[str], dict]:
    """(argv prefix, extra env) to start ``binary``; the PyPI wheel's ``lmp`` is a Python
    launcher: use the real executable and put the wheel's MPICH on LD_LIBRARY_PATH."""
    env = {}
    try:
        with open(binary, "rb") as fh:
            head = fh.read(200)
    except OSError:
        head = b""
    if head.startswith(b"#!") and b"python" in head.split(b"\n")[0]:
        py = head.split(b"\n")[0][2:].decode().strip()
        out = subprocess.run(
            [py, "-c", "import lammps, os, sys; print(os.path.dirname(lammps.__file__)); "
                       "print(os.path.join(sys.prefix, 'lib'))"],
            capture_output=True, text=True, check=True).stdout.split("\n")
        real = os.path.join(out[0].strip(), "lmp")
        libdir = out[1].strip()
        env["LD_LIBRARY_PATH"] = ":".join(
            x for x in (os.environ.get("LD_LIBRARY_PATH", ""), libdir) if x)
        return [real], env
    return [binary], env


_INFO_CACHE: dict = {}


def lammps_info(binary: str | None = None) -> dict:
    """Version, packages, MPI flavour, OpenMP support and the matching mpirun."""
    binary = find_lammps(binary)
    if binary is None:
        raise FileNotFoundError("no LAMMPS binary found")
    if binary in _INFO_CACHE:
        return _INFO_CACHE[binary]
    argv, env = _resolve(binary)
    txt = subprocess.run(argv + ["-h"], capture_output=True, text=True,
                         env={**os.environ, **env}).stdout
    m = re.search(r"Large-scale Atomic/Molecular Massively Parallel Simulator - (.+)", txt)
    pk = re.search(r"Installed packages:\s*\n\s*\n?(.*?)\n\s*\n", txt, re.S)
    pkgs = pk.group(1).split() if pk else []
    mpi = re.search(r"MPI v[\d.]+: *(.*)", txt)
    mpi = mpi.group(1).strip() if mpi else ""
    if "MPICH" in mpi:
        flavour = "mpich"
    elif "Open MPI" in mpi:
        flavour = "openmpi"
    elif "STUBS" in mpi or not mpi:
        flavour = "serial"
    else:
        flavour = "other"
    mpirun = None
    if flavour == "mpich" and argv[0] != binary:  # PyPI wheel: its own MPICH launcher
        cand = Path(binary).parent / "mpirun"
        mpirun = str(cand) if cand.exists() else None
    elif flavour == "openmpi":
        mpirun = "/usr/bin/mpirun" if os.path.exists("/usr/bin/mpirun") else shutil.which("mpirun")
    elif flavour != "serial":
        mpirun = shutil.which("mpirun")
    info = dict(binary=binary, argv=argv, env=env, version=m.group(1).strip() if m else "?",
                packages=pkgs, mpi=mpi, mpi_flavour=flavour, mpirun=mpirun,
                openmp="OPENMP" in pkgs,
                granular="GRANULAR" in pkgs, rigid="RIGID" in pkgs)
    _INFO_CACHE[binary] = info
    return info


# --------------------------------------------------------------------------- inputs

def disk_masses(radius, density=DENSITY, thickness=THICKNESS):
    return density * math.pi * np.asarray(radius) ** 2 * thickness


def default_dt(radius, kn=KN, density=DENSITY, thickness=THICKNESS, factor=0.1):
    """dt = factor*sqrt(m_min/kN) with the 2D disk mass."""
    return factor * math.sqrt(disk_masses(np.min(radius), density, thickness) / kn)


def write_lammps_data(path, packing: dict, density: float = DENSITY,
                      thickness: float = THICKNESS, mass=None, mol=None) -> None:
    """LAMMPS data file (atom_style sphere, 2D) for ``packing`` (pos, radius, box, vel).

    Per-atom density is written as 0.75*density*thickness/r so that LAMMPS's
    mass = 4/3 pi r^3 rho_lammps equals the 2D disk mass density*pi*r^2*thickness.
    ``mass`` (n,) overrides the per-atom masses (rigid-clump members); ``mol`` (n,) adds a
    Molecules section (read with ``fix property/atom mol``).
    """
    pos = np.asarray(packing["pos"], float)
    r = np.asarray(packing["radius"], float)
    n = len(r)
    xmin, xmax, ymin, ymax = packing["box"]
    vel = np.asarray(packing.get("vel", np.zeros((n, 2))), float)
    omega = np.asarray(packing.get("omega", np.zeros(n)), float)
    if mass is None:
        rho_l = 0.75 * density * thickness / r
    else:
        rho_l = np.asarray(mass, float) / (4.0 / 3.0 * math.pi * r ** 3)
    zh = 2.0 * r.max()
    lines = ["LAMMPS data file: benchmarks/lammps_peer.py (2D disks, SI units)", "",
             f"{n} atoms", "1 atom types", "",
             f"{_f(xmin)} {_f(xmax)} xlo xhi", f"{_f(ymin)} {_f(ymax)} ylo yhi",
             f"{_f(-zh)} {_f(zh)} zlo zhi", "", "Atoms # sphere", ""]
    lines += [f"{k + 1} 1 {_f(2 * r[k])} {_f(rho_l[k])} {_f(pos[k, 0])} {_f(pos[k, 1])} 0.0"
              for k in range(n)]
    lines += ["", "Velocities", ""]
    lines += [f"{k + 1} {_f(vel[k, 0])} {_f(vel[k, 1])} 0.0 0.0 0.0 {_f(omega[k])}" for k in range(n)]
    if mol is not None:
        lines += ["", "Molecules", ""]
        lines += [f"{k + 1} {int(mol[k])}" for k in range(n)]
    Path(path).write_text("\n".join(lines) + "\n")


def wall_model(kn: float = KN, kt: float = KT, mu: float = MU) -> str:
    """Wall-disk contact law, same as the disk-disk one (Hooke normal spring, linear
    history tangential spring, Coulomb cap, no damping).

    Written with the ``granular`` wall model syntax, which both tested builds accept and
    which gives contact duration pi*sqrt(m/kN) against a wall on both. The classic
    ``fix wall/gran hooke/history Kn Kt 0 0 mu 0`` is equivalent on 29Sep2021, but on
    22Jul2025 (PyPI wheel) it gives NaN forces with gamma_n = 0 (checked: a single disk
    hitting a wall).
    """
    return (f"wall/gran granular hooke {_f(kn)} 0.0 tangential linear_history {_f(kt)} 0.0 "
            f"{_f(mu)} damping velocity")


def lammps_input(data_file: str, box, dt: float, steps: int, kn: float = KN,
                 kt: float = KT, mu: float = MU, *, warmup: int = 100, skin: float = 2e-4,
                 walls: bool = True, rigid: bool = False, thermo_every: int | None = None,
                 thermo_keys: list[str] | None = None, atom_map: bool = False,
                 extra: list[str] | None = None, final_dump: str | None = "final.dump",
                 contacts: bool = True) -> str:
    """Input script text for the benchmark run (or a variant for tests).

    ``pair_style gran/hooke/history Kn Kt gamma_n gamma_t xmu dampflag`` with
    gamma_n = gamma_t = 0, dampflag 0; walls ``fix wall/gran granular hooke ...`` with the
    same constants (``wall_model``); ``fix nve/sphere disc`` (disks) or ``fix rigid/small molecule`` (clumps,
    intra-clump pairs excluded); ``fix enforce2d``; ``neighbor skin bin`` with
    ``neigh_modify delay 0 every 1 check yes``. A ``run warmup`` (untimed: LAMMPS's
    setup, first neighbour build, allocations) precedes the timed ``run steps``; the
    caller reads the second "Loop time".
    """
    xmin, xmax, ymin, ymax = box
    L = ["units si", "dimension 2", "boundary f f p", "atom_style sphere"]
    if atom_map or rigid:  # rigid/small needs an atom map
        L.append("atom_modify map array")
    L += ["comm_modify vel yes", "processors * * 1"]
    if rigid:
        L += ["fix mol all property/atom mol ghost yes",
              f"read_data {data_file} fix mol NULL Molecules"]
    else:
        L.append(f"read_data {data_file}")
    L += [f"pair_style gran/hooke/history {_f(kn)} {_f(kt)} 0.0 0.0 {_f(mu)} 0",
          "pair_coeff * *",
          f"neighbor {_f(skin)} bin",
          "neigh_modify delay 0 every 1 check yes"]
    if rigid:
        L.append("neigh_modify exclude molecule/intra all")
    L.append(f"timestep {_f(dt)}")
    if rigid:
        L.append("fix integ all rigid/small molecule")
    else:
        L.append("fix integ all nve/sphere disc")
    if walls:
        L += [f"fix wx all {wall_model(kn, kt, mu)} xplane {_f(xmin)} {_f(xmax)}",
              f"fix wy all {wall_model(kn, kt, mu)} yplane {_f(ymin)} {_f(ymax)}"]
    L.append("fix e2d all enforce2d")
    L += list(extra or [])
    if thermo_keys is None:
        L.append("compute ppair all pressure NULL pair")
        keys = ["step"] + ([] if rigid else ["ke"]) + ["c_ppair[1]", "c_ppair[2]", "c_ppair[4]"]
        if rigid:
            L += ["compute pvir all pressure NULL virial",
                  "compute kerig all ke/rigid integ",
                  "compute rotrig all erotate/rigid integ"]
            keys += ["c_pvir[1]", "c_pvir[2]", "c_kerig", "c_rotrig"]
        if contacts:
            L += ["compute cnt all contact/atom", "compute zsum all reduce sum c_cnt"]
            keys.append("c_zsum")
    else:
        keys = thermo_keys
    L += ["thermo_style custom " + " ".join(keys), "thermo_modify norm no lost error"]
    if warmup > 0:
        L += [f"thermo {max(warmup, 1)}", f"run {warmup}"]
    L += [f"thermo {thermo_every or max(steps, 1)}", f"run {steps}"]
    if final_dump:
        cols = "id mol x y vx vy omegaz" if rigid else "id x y vx vy omegaz"
        L.append(f"write_dump all custom {final_dump} {cols} modify sort id")
    return "\n".join(L) + "\n"


# --------------------------------------------------------------------------- running

_LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs(?: \((\d+) OpenMP threads?\))?"
                   r" for (\d+) steps with (\d+) atoms")


def parse_log(text: str) -> dict:
    """Runs in a LAMMPS log: loop times and the thermo rows of each run."""
    runs = []
    blocks = re.split(r"\n(?=\s*Step )", text)
    for b in blocks[1:]:
        m = _LOOP.search(b)
        if not m:
            continue
        head = b.strip().split("\n")[0].split()
        rows = []
        for line in b[: m.start()].strip().split("\n")[1:]:
            parts = line.split()
            if len(parts) == len(head):
                try:
                    rows.append([float(p) for p in parts])
                except ValueError:
                    pass
        nb = re.search(r"Neighbor list builds = (\d+)", b)
        dang = re.search(r"Dangerous builds = (\d+)", b)
        perf = re.search(r"Performance: (.*)", b)
        brk = dict(re.findall(r"\n(Pair|Neigh|Comm|Output|Modify|Other)\s*\|\s*[0-9.eE+-]+\s*\|"
                              r"\s*[0-9.eE+-]+\s*\|\s*[0-9.eE+-]+\s*\|\s*[0-9.eE+-]+\s*\|\s*([0-9.]+)", b))
        runs.append(dict(loop_s=float(m.group(1)), procs=int(m.group(2)),
                         threads=int(m.group(3) or 1), steps=int(m.group(4)),
                         atoms=int(m.group(5)), head=head, rows=rows,
                         neigh_builds=int(nb.group(1)) if nb else None,
                         dangerous_builds=int(dang.group(1)) if dang else None,
                         performance=perf.group(1).strip() if perf else None,
                         breakdown_pct={k: float(v) for k, v in brk.items()}))
    return dict(runs=runs)


def _read_dump(path):
    lines = Path(path).read_text().split("\n")
    i = next(k for k, s in enumerate(lines) if s.startswith("ITEM: ATOMS"))
    cols = lines[i].split()[2:]
    data = np.loadtxt(lines[i + 1:], ndmin=2)
    return {c: data[:, k] for k, c in enumerate(cols)}


def run_input(input_text: str, files: dict | None = None, ranks: int = 1,
              omp_threads: int = 1, binary: str | None = None, workdir=None,
              timeout: float | None = None) -> dict:
    """Write ``input_text`` (and ``files``: name -> text) to a work dir, run LAMMPS there,
    return dict(log, parsed, workdir, wall_total_s, command)."""
    info = lammps_info(binary)
    wd = Path(workdir or tempfile.mkdtemp(prefix="lmp_bench_"))
    wd.mkdir(parents=True, exist_ok=True)
    (wd / "in.bench").write_text(input_text)
    for name, text in (files or {}).items():
        (wd / name).write_text(text)
    cmd = list(info["argv"]) + ["-in", "in.bench", "-log", "log.lammps", "-screen", "none"]
    if omp_threads > 1:
        if not info["openmp"]:
            raise RuntimeError(f"{info['binary']} has no OPENMP package")
        cmd += ["-sf", "omp", "-pk", "omp", str(omp_threads)]
    env = {**os.environ, **info["env"], "OMP_NUM_THREADS": str(omp_threads)}
    if ranks > 1:
        if not info["mpirun"]:
            raise RuntimeError(f"no mpirun for {info['binary']} ({info['mpi']})")
        pre = [info["mpirun"], "-np", str(ranks)]
        if info["mpi_flavour"] == "openmpi":
            pre += ["--bind-to", "none"]
            env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                       OMPI_MCA_btl_vader_single_copy_mechanism="none")
        cmd = pre + cmd
    t0 = time.time()
    proc = subprocess.run(cmd, cwd=wd, env=env, capture_output=True, text=True,
                          timeout=timeout)
    wall = time.time() - t0
    log = (wd / "log.lammps").read_text() if (wd / "log.lammps").exists() else ""
    if proc.returncode != 0 or "ERROR" in log:
        err = [s for s in (log + proc.stdout + proc.stderr).split("\n") if "ERROR" in s]
        raise RuntimeError(f"LAMMPS failed (rc {proc.returncode}) in {wd}: "
                           f"{err[:3] or proc.stderr[-2000:]}")
    return dict(log=log, parsed=parse_log(log), workdir=str(wd), wall_total_s=wall,
                command=" ".join(cmd), info=info)


def _wall_stress(pos, r, box, kn, thickness):
    """Normal wall stresses from the final wall overlaps (tangential wall forces ignored)."""
    xmin, xmax, ymin, ymax = box
    fx = kn * (np.maximum(r - (pos[:, 0] - xmin), 0).sum() + np.maximum(pos[:, 0] + r - xmax, 0).sum())
    fy = kn * (np.maximum(r - (pos[:, 1] - ymin), 0).sum() + np.maximum(pos[:, 1] + r - ymax, 0).sum())
    sxx = fx / 2.0 / ((ymax - ymin) * thickness)
    syy = fy / 2.0 / ((xmax - xmin) * thickness)
    return sxx, syy


def run_lammps(packing: dict, steps: int, dt: float | None = None, kn: float = KN,
               kt: float = KT, mu: float = MU, ranks: int = 1, omp_threads: int = 1,
               binary: str | None = None, *, density: float = DENSITY,
               thickness: float = THICKNESS, warmup: int = 100, skin: float | None = None,
               workdir=None, keep: bool = False) -> dict:
    """Run the disk benchmark scene in LAMMPS; return timings and end state.

    Timed part = LAMMPS's "Loop time" of ``run steps`` after an untimed ``run warmup``.
    Returns dict(wall_s, steps_per_s, disk_steps_per_s, mean_stress [Pa, pair-virial
    contact stress (sxx+syy)/2 with V = W*H*t], stress (2x2 from pxx, pyy, pxy),
    wall_stress (sxx, syy from wall overlaps), kinetic_energy [J, translational +
    rotational with I = m r^2/2], ke_lammps (translational, LAMMPS), coordination
    (disk-disk contacts per disk at the end), pos, vel, omega (final), dt, n, steps,
    ranks, omp_threads, neigh_builds, breakdown_pct, version, command, total_wall_s).
    """
    r = np.asarray(packing["radius"], float)
    n = len(r)
    if dt is None:
        dt = default_dt(r, kn, density, thickness)
    if skin is None:
        skin = 0.2 * float(np.mean(r))
    wd = Path(workdir or tempfile.mkdtemp(prefix="lmp_bench_"))
    wd.mkdir(parents=True, exist_ok=True)
    write_lammps_data(wd / "data.bench", packing, density, thickness)
    text = lammps_input("data.bench", packing["box"], dt, steps, kn, kt, mu,
                        warmup=warmup, skin=skin)
    try:
        res = run_input(text, ranks=ranks, omp_threads=omp_threads, binary=binary, workdir=wd)
        run = res["parsed"]["runs"][-1]
        row = dict(zip(run["head"], run["rows"][-1]))
        d = _read_dump(wd / "final.dump")
        order = np.argsort(d["id"])
        pos = np.column_stack([d["x"][order], d["y"][order]])
        vel = np.column_stack([d["vx"][order], d["vy"][order]])
        om = d["omegaz"][order]
    finally:
        if not keep and workdir is None:
            shutil.rmtree(wd, ignore_errors=True)
    m = disk_masses(r, density, thickness)
    ke = 0.5 * np.sum(m * np.einsum("ij,ij->i", vel, vel)) + 0.5 * np.sum(0.5 * m * r ** 2 * om ** 2)
    # LAMMPS's 2D pressure = virial / (xprd*yprd); its box is the wall box, so dividing
    # by the thickness gives the contact stress (1/V) sum f_i l_j with V = W*H*t
    sxx, syy, sxy = (row["c_ppair[1]"] / thickness, row["c_ppair[2]"] / thickness,
                     row["c_ppair[4]"] / thickness)
    wall = run["loop_s"]
    return dict(
        wall_s=wall, steps_per_s=steps / wall, disk_steps_per_s=n * steps / wall,
        mean_stress=0.5 * (sxx + syy), stress=np.array([[sxx, sxy], [sxy, syy]]),
        wall_stress=_wall_stress(pos, r, packing["box"], kn, thickness),
        kinetic_energy=float(ke), ke_lammps=row.get("KinEng"),
        coordination=row.get("c_zsum", float("nan")) / n,
        pos=pos, vel=vel, omega=om, dt=dt, n=n, steps=steps, ranks=ranks,
        omp_threads=omp_threads, neigh_builds=run["neigh_builds"],
        dangerous_builds=run["dangerous_builds"], breakdown_pct=run["breakdown_pct"],
        version=res["info"]["version"], binary=res["info"]["binary"],
        command=res["command"], total_wall_s=res["wall_total_s"], workdir=str(wd))


# --------------------------------------------------------------------------- clumps

def placeholder_clump_template(a2: float = 1.56, n_members: int = 20):
    """Placeholder clump of ``n_members`` disks on the major axis of the ellipse with
    semi-axes A = a, B = 1/a (units of the equivalent radius R, a = sqrt(a2)): centres
    evenly spaced on [-(A - B^2/A), A - B^2/A] (the evolute end points), radius = the
    largest disk centred there inside the ellipse, B*sqrt(1 - x^2/(A^2 - B^2)),
    floored at 0.15 B. Returns (offsets (m, 2), radii (m,)) in units of R.
    The project's real template (PFC-style envelope) can be passed instead."""
    a = math.sqrt(a2)
    A, B = a, 1.0 / a
    if A - B < 1e-12:  # circle: one ring would be needed; use a single centred disk
        return np.zeros((n_members, 2)), np.full(n_members, 1.0)
    xe = A - B * B / A
    x = np.linspace(-xe, xe, n_members)
    rad = B * np.sqrt(np.clip(1.0 - x ** 2 / (A * A - B * B), 0.0, None))
    rad = np.maximum(rad, 0.15 * B)
    return np.column_stack([x, np.zeros_like(x)]), rad


def clump_packing(n_grains: int = 2000, seed: int = 0, a2: float = 1.56, template=None,
                  phi: float = 0.84, aspect: float = 2.0, v0: float = 1e-3,
                  cache_dir=None) -> dict:
    """Clumps placed as in the paper's protocol step 3: a jammed packing of disks of
    radius a*R_i (make_packing), each disk replaced by the clump of equivalent radius R_i
    (inscribed ellipse A = a R_i) with a random orientation, all clumps shrunk by the
    same factor ``shrink`` (about 0.98) so that nothing overlaps at the start. This is a
    loose assembly (solid fraction about phi/a2), i.e. the paper's step 3 state before
    re-confinement, with few contacts. Returns the member disks (pos, radius, mol,
    vel: the grain velocity), box, grain centres, grain radii, angles, shrink."""
    from benchmarks.packing import make_packing

    a = math.sqrt(a2)
    base = make_packing(n_grains, seed, phi, aspect, cache_dir=cache_dir, v0=v0)
    # the packing of disks of radius a*R_i is the R_i packing scaled by a (same seed)
    Rg = np.asarray(base["radius"], float)  # equivalent radius of each grain
    # shrink every clump so that no member overlaps a member of another grain or a
    # wall at the start (the inscribed clumps touch their disks at the tips, and the
    # disks overlap by up to ~2 %): without it the released overlap energy sends the
    # few tip-contacting grains off at m/s speeds.
    from benchmarks.packing import _candidate_pairs
    p0 = np.asarray(base["pos"], float) - [base["box"][0], base["box"][2]]
    pr = _candidate_pairs(p0, Rg, 0.0)
    worst = 0.0
    if len(pr):
        d = np.linalg.norm(p0[pr[:, 1]] - p0[pr[:, 0]], axis=1)
        worst = max(worst, float(np.max((Rg[pr[:, 0]] + Rg[pr[:, 1]]) / d)) - 1.0)
    W0, H0 = base["box"][1] - base["box"][0], base["box"][3] - base["box"][2]
    for q, L in ((p0[:, 0], W0), (p0[:, 1], H0)):
        worst = max(worst, float(np.max(Rg / np.minimum(q, L - q))) - 1.0)
    shrink = 1.0 / (1.0 + worst) * (1.0 - 1e-6)
    Rg = Rg * shrink
    base = dict(base, pos=np.asarray(base["pos"]) * a,
                box=tuple(a * np.asarray(base["box"], float)))
    off, rad = template if template is not None else placeholder_clump_template(a2)
    off = np.asarray(off, float)
    rad = np.asarray(rad, float)
    m = len(rad)
    rng = np.random.default_rng(seed + 7919)
    th = rng.uniform(0.0, 2.0 * np.pi, n_grains)
    c, s = np.cos(th), np.sin(th)
    ox = (c[:, None] * off[None, :, 0] - s[:, None] * off[None, :, 1]) * Rg[:, None]
    oy = (s[:, None] * off[None, :, 0] + c[:, None] * off[None, :, 1]) * Rg[:, None]
    pos = np.stack([base["pos"][:, 0, None] + ox, base["pos"][:, 1, None] + oy], -1)
    radius = rad[None, :] * Rg[:, None]
    vel = np.repeat(np.asarray(base["vel"])[:, None, :], m, axis=1)
    return dict(pos=pos.reshape(-1, 2), radius=radius.reshape(-1), vel=vel.reshape(-1, 2),
                mol=np.repeat(np.arange(1, n_grains + 1), m), box=base["box"],
                grain_pos=np.asarray(base["pos"]), grain_radius=Rg, grain_angle=th,
                shrink=shrink,
                n_grains=n_grains, n_members=m, a2=a2)


def run_lammps_clumps(steps: int, dt: float | None = None, kn: float = KN, kt: float = KT,
                      mu: float = MU, ranks: int = 1, omp_threads: int = 1,
                      binary: str | None = None, *, n_grains: int = 2000, seed: int = 0,
                      a2: float = 1.56, template=None, packing: dict | None = None,
                      density: float = DENSITY, thickness: float = THICKNESS,
                      warmup: int = 100, skin: float | None = None, workdir=None,
                      keep: bool = False) -> dict:
    """Rigid-clump benchmark: ``fix rigid/small molecule`` over member disks.

    Each grain's mass is density*pi*R_i^2*t (the ideal ellipse area; the placeholder
    template ignores the member union), split over its members in proportion to r_k^2;
    LAMMPS computes the body inertia from the members (point masses + 0.4 m r^2 each).
    dt defaults to 0.1*sqrt(m_grain_min/kN). Returns body_steps_per_s, disk_steps_per_s,
    wall_s, mean_stress (LAMMPS virial pressure incl. the rigid-body constraint virial,
    /t), mean_stress_pair (member pair virial only), wall_stress, kinetic_energy
    (ke/rigid + erotate/rigid), grain final positions.
    """
    pk = packing or clump_packing(n_grains, seed, a2, template)
    r = np.asarray(pk["radius"], float)
    mol = np.asarray(pk["mol"])
    ng = int(pk["n_grains"])
    mg = density * math.pi * np.asarray(pk["grain_radius"]) ** 2 * thickness
    r2sum = np.bincount(mol - 1, r ** 2, ng)
    mass = mg[mol - 1] * r ** 2 / r2sum[mol - 1]
    if dt is None:
        dt = 0.1 * math.sqrt(mg.min() / kn)
    if skin is None:
        skin = 0.2 * float(np.mean(pk["grain_radius"]))
    wd = Path(workdir or tempfile.mkdtemp(prefix="lmp_clump_"))
    wd.mkdir(parents=True, exist_ok=True)
    write_lammps_data(wd / "data.bench", pk, density, thickness, mass=mass, mol=mol)
    text = lammps_input("data.bench", pk["box"], dt, steps, kn, kt, mu, warmup=warmup,
                        skin=skin, rigid=True)
    try:
        res = run_input(text, ranks=ranks, omp_threads=omp_threads, binary=binary, workdir=wd)
        run = res["parsed"]["runs"][-1]
        row = dict(zip(run["head"], run["rows"][-1]))
        d = _read_dump(wd / "final.dump")
    finally:
        if not keep and workdir is None:
            shutil.rmtree(wd, ignore_errors=True)
    order = np.argsort(d["id"])
    pos = np.column_stack([d["x"][order], d["y"][order]])
    w = mass
    gx = np.bincount(mol - 1, w * pos[:, 0], ng) / np.bincount(mol - 1, w, ng)
    gy = np.bincount(mol - 1, w * pos[:, 1], ng) / np.bincount(mol - 1, w, ng)
    wall = run["loop_s"]
    na = len(r)
    return dict(
        wall_s=wall, steps_per_s=steps / wall, body_steps_per_s=ng * steps / wall,
        disk_steps_per_s=na * steps / wall,
        mean_stress=0.5 * (row["c_pvir[1]"] + row["c_pvir[2]"]) / thickness,
        mean_stress_pair=0.5 * (row["c_ppair[1]"] + row["c_ppair[2]"]) / thickness,
        wall_stress=_wall_stress(pos, r, pk["box"], kn, thickness),
        kinetic_energy=float(row["c_kerig"] + row["c_rotrig"]),
        member_contacts_per_grain=row.get("c_zsum", float("nan")) / ng,
        grain_pos=np.column_stack([gx, gy]), pos=pos, dt=dt, n_grains=ng, n_disks=na,
        steps=steps, ranks=ranks, omp_threads=omp_threads, neigh_builds=run["neigh_builds"],
        breakdown_pct=run["breakdown_pct"], version=res["info"]["version"],
        binary=res["info"]["binary"], command=res["command"],
        total_wall_s=res["wall_total_s"], workdir=str(wd))


def clump_wall_impact(offsets, radii, angle: float, v0: float = 0.01, *, gap: float = 1e-6,
                      kn: float = KN, density: float = DENSITY, thickness: float = THICKNESS,
                      binary: str | None = None, workdir=None) -> dict:
    """One rigid clump hits the left wall: a short deterministic check of clump physics.

    Members ``offsets`` (body frame, centred) and ``radii`` (m), body turned by ``angle``,
    moving at -v0 along x from ``gap`` off the wall at x = -0.01 m; frictionless, no
    damping, dt = 1/200 of the contact duration. Member masses are density pi r^2 t
    (their sum is the body mass here); LAMMPS's ``rigid/small`` inertia is that of point
    masses plus 0.4 m r^2 per member (a sphere's), returned as ``inertia``. Returns
    mass, inertia, lever (y offset of the touching member), dt, steps, and the body's
    final vx, vy, omega and the contact duration (s: steps with the tip member in contact).
    """
    offsets, radii = np.asarray(offsets, float), np.asarray(radii, float)
    c, s = math.cos(angle), math.sin(angle)
    world = offsets @ np.array([[c, s], [-s, c]])
    reach = radii - world[:, 0]
    tip = int(np.argmax(reach))
    m_k = density * math.pi * radii ** 2 * thickness
    mass = float(m_k.sum())
    centre = (m_k[:, None] * world).sum(axis=0) / mass
    world = world - centre
    inertia = float(np.sum(m_k * np.sum(world ** 2, axis=1)) + 0.4 * np.sum(m_k * radii ** 2))
    lever = float(world[tip, 1])
    m_eff = 1.0 / (1.0 / mass + lever ** 2 / inertia)
    t_c = math.pi * math.sqrt(m_eff / kn)
    dt = t_c / 200.0
    x0 = -0.01 + float(reach[tip] + centre[0]) + gap
    steps = int((gap / v0 + 1.5 * t_c) / dt)
    pos = world + [x0, 0.0]
    pk = dict(pos=pos, radius=radii, box=(-0.01, 0.01, -0.01, 0.01),
              vel=np.tile([-v0, 0.0], (len(radii), 1)))
    wd = Path(workdir or tempfile.mkdtemp(prefix="lmp_impact_"))
    try:
        write_lammps_data(wd / "data.impact", pk, density, thickness, mass=m_k,
                          mol=np.ones(len(radii), int))
        text = lammps_input("data.impact", pk["box"], dt, steps, kn, 0.0, 0.0, warmup=0,
                            skin=0.1 * float(radii.min()), rigid=True, thermo_every=1,
                            final_dump=None,
                            thermo_keys=["step", "v_vx", "v_vy", "v_wz", "v_xtip"],
                            extra=[f"comm_modify vel yes cutoff {_f(4 * float(reach.max()))}",
                                   f'variable xtip equal "x[{tip + 1}]"',
                                   'variable vx equal "vcm(all,x)"',
                                   'variable vy equal "vcm(all,y)"',
                                   'variable wz equal "omega(all,z)"'])
        res = run_input(text, binary=binary, workdir=wd)
    finally:
        if workdir is None:
            shutil.rmtree(wd, ignore_errors=True)
    rows = np.array(res["parsed"]["runs"][-1]["rows"], float)
    touching = rows[:, 4] - radii[tip] < -0.01
    return dict(mass=mass, inertia=inertia, lever=lever, tip=tip, x0=x0, dt=dt, steps=steps,
                vx=float(rows[-1, 1]), vy=float(rows[-1, 2]), omega=float(rows[-1, 3]),
                duration=float(touching.sum() * dt), m_eff=m_eff)


# --------------------------------------------------------------------------- CLI

def _main(argv=None):
    import argparse
    import json

    from benchmarks.packing import make_packing

    ap = argparse.ArgumentParser(description="LAMMPS peer of the DEM benchmark")
    ap.add_argument("--n", type=int, nargs="+", default=[2000])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--omp", type=int, default=1)
    ap.add_argument("--binary", default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--phi", type=float, default=0.84)
    ap.add_argument("--clumps", action="store_true", help="rigid-clump variant (2000 x 20)")
    ap.add_argument("--grains", type=int, default=2000)
    a = ap.parse_args(argv)
    out = []
    if a.clumps:
        res = run_lammps_clumps(a.steps, ranks=a.ranks, omp_threads=a.omp, binary=a.binary,
                                n_grains=a.grains, seed=a.seed)
        out.append({k: v for k, v in res.items() if not isinstance(v, np.ndarray)})
    else:
        for n in a.n:
            pk = make_packing(n, a.seed, a.phi)
            res = run_lammps(pk, a.steps, ranks=a.ranks, omp_threads=a.omp, binary=a.binary)
            out.append({k: (v.tolist() if isinstance(v, np.ndarray) and v.size <= 4 else v)
                        for k, v in res.items()
                        if not (isinstance(v, np.ndarray) and v.size > 4)})
    for o in out:
        print(json.dumps(o, default=lambda x: x.tolist() if hasattr(x, "tolist") else str(x)))


if __name__ == "__main__":
    _main()
