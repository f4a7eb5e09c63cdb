"""Our engine's side of the benchmark: the LAMMPS scene of ``lammps_peer`` in ``taichi_dem``.

Taichi's runtime (arch, default float, CPU threads) is fixed per process, so every
configuration runs in its own subprocess: ``run_worker(spec)`` starts
``python -m benchmarks.engine_peer`` with a JSON spec on stdin and returns the JSON it
prints. The worker

1. builds the scene (``disk_scene`` or ``clump_scene``; same packing, masses, contact law,
   walls and time step as ``lammps_peer``),
2. constructs the Engine (compiles the pair-list build and force kernels, first rebuild)
   and times it (``construct_s``), then one ``step`` (compiles the cycle kernels:
   ``first_step_s``); ``compile_s`` is their sum,
3. runs ``warmup - 1`` more untimed steps (so the timed window starts after the same
   number of steps as LAMMPS's untimed ``run warmup``), then times ``steps`` steps
   (``Engine.step``, synchronised), and optionally
4. profiles a further window phase by phase (``profile``: Python timers around each
   kernel call with ``ti.sync()``; ``kernel_profiler``: Taichi's kernel profiler), and
5. measures the end state (``measure``): disk-disk contact stress, wall stress, kinetic
   energy, coordination.

The scene matches ``lammps_peer.run_lammps`` exactly: Material(kn 1.5e7, kt 1.0e7, mu
0.45, walls the same law with wall_mu 0.45; the engine's default wall_mu is 0),
Numerics(dt = 0.1 sqrt(m_min/kN), damping 0), Verlet skin 0.2 mean(r) as in LAMMPS.
For clumps the Eq. 1 stiffness rule is off (update_every = 0): LAMMPS has no such rule.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DENSITY, THICKNESS, KN, KT, MU = 2650.0, 1.0, 1.5e7, 1.0e7, 0.45
A2_CLUMP, MEMBERS_CLUMP = 1.56, 20


# ----------------------------------------------------------------------- scenes (NumPy)

def lammps_clump_template(a2=A2_CLUMP, members=MEMBERS_CLUMP):
    """The project's clump template at R = 1 (make_clump), as (offsets, radii)."""
    from taichi_dem.clump_shape import make_clump
    s = make_clump(a2, members, 1.0)
    return np.array(s.offsets, float), np.array(s.radii, float)


def clump_masses_lammps(pk, density=DENSITY, thickness=THICKNESS):
    """Grain mass and inertia as LAMMPS ``fix rigid/small`` builds them from
    ``run_lammps_clumps``'s data file: m_g = rho pi R_g^2 t split over the members in
    proportion to r_k^2, I = sum m_k (|o_k|^2 + 0.4 r_k^2) (point masses + sphere spin)."""
    r = np.asarray(pk["radius"], float)
    mol = np.asarray(pk["mol"]) - 1
    ng = int(pk["n_grains"])
    mg = density * math.pi * np.asarray(pk["grain_radius"], float) ** 2 * thickness
    r2 = np.bincount(mol, r ** 2, ng)
    mk = mg[mol] * r ** 2 / r2[mol]
    pos = np.asarray(pk["pos"], float)
    com = np.stack([np.bincount(mol, mk * pos[:, a], ng) for a in (0, 1)], 1) / mg[:, None]
    d2 = np.sum((pos - com[mol]) ** 2, 1)
    inertia = np.bincount(mol, mk * (d2 + 0.4 * r ** 2), ng)
    return mg, inertia, com


def disk_scene(n, seed=0, phi=0.84):
    """(packing, dt, skin_m) of the disk benchmark (``benchmarks.packing.make_packing``)."""
    from benchmarks.packing import make_packing
    pk = make_packing(n, seed, phi)
    r = np.asarray(pk["radius"], float)
    dt = 0.1 * math.sqrt(DENSITY * math.pi * r.min() ** 2 * THICKNESS / KN)
    return pk, dt, 0.2 * float(r.mean())


def clump_scene(n_grains=2000, seed=0, dense=False):
    """(clump packing, dt, skin_m) as ``run_lammps_clumps`` builds them, with the
    project's template. ``dense``: the re-confined contacting sample (``dense_clumps``)."""
    from benchmarks import lammps_peer as lp
    if dense:
        from benchmarks.dense_clumps import dense_clump_packing
        pk = dense_clump_packing(n_grains, seed)
    else:
        pk = lp.clump_packing(n_grains, seed, A2_CLUMP, template=lammps_clump_template())
    mg = DENSITY * math.pi * np.asarray(pk["grain_radius"]) ** 2 * THICKNESS
    dt = 0.1 * math.sqrt(mg.min() / KN)
    return pk, dt, 0.2 * float(np.mean(pk["grain_radius"]))


# ----------------------------------------------------------------------- engine (Taichi)

def material():
    from taichi_dem.scene import Material
    return Material(kn=KN, kt=KT, mu=MU, wall_kn=KN, wall_kt=KT, wall_mu=MU,
                    density=DENSITY, thickness=THICKNESS)


def spatial_order(pos, cell, box):
    """Indices that sort points by grid cell, column-major in a snake (boustrophedon)."""
    cx = np.floor((pos[:, 0] - box[0]) / cell).astype(np.int64)
    cy = np.floor((pos[:, 1] - box[2]) / cell).astype(np.int64)
    cy = np.where(cx % 2 == 1, cy.max() - cy, cy)
    return np.lexsort((cy, cx))


def build_assembly(spec):
    """(Assembly, box, dt, skin_fraction) for a spec's scene."""
    from taichi_dem.assembly import Assembly
    if spec["scene"] == "disks":
        pk, dt, skin = disk_scene(spec["n"], spec.get("seed", 0), spec["phi"])
        pos, rad, vel = (np.asarray(pk[k], float) for k in ("pos", "radius", "vel"))
        if spec.get("presort", True):  # disks in grid-cell order, as LAMMPS keeps its atoms
            # (atom_modify sort, every 1000 steps); the packing file is in random order
            order = spatial_order(pos, 2 * rad.max() + skin, pk["box"])
            pos, rad, vel = pos[order], rad[order], vel[order]
        a = Assembly.disks(pos, rad, DENSITY, THICKNESS, v=vel)
        return a, tuple(pk["box"]), dt, skin / float(np.min(pk["radius"]))
    pk, dt, skin = clump_scene(spec["n"], spec.get("seed", 0), spec.get("dense", False))
    off1, rad1 = lammps_clump_template()
    mg, inertia, com = clump_masses_lammps(pk)
    ng, m = int(pk["n_grains"]), int(pk["n_members"])
    rg = np.asarray(pk["grain_radius"], float)
    radii = (rad1[None, :] * rg[:, None]).reshape(-1)
    ang = np.asarray(pk["grain_angle"], float)
    offsets = (off1[None, :, :] * rg[:, None, None]).reshape(-1, 2)
    a = Assembly(x=com, angle=ang, mass=mg, inertia=inertia, area=math.pi * rg ** 2,
                 disk_body=np.repeat(np.arange(ng), m), disk_offset=offsets, disk_radius=radii,
                 v=np.asarray(pk.get("grain_vel", pk["vel"][::m]), float),
                 w=np.asarray(pk.get("grain_omega", np.zeros(ng)), float))
    # the member world positions must be LAMMPS's: check the rebuilt layout
    err = np.abs(a.disk_positions() - np.asarray(pk["pos"], float)).max()
    if err > 1e-9:
        raise RuntimeError(f"clump member positions differ from the LAMMPS data by {err:.2e} m")
    return a, tuple(pk["box"]), dt, skin / float(radii.min())


def _init_taichi(spec):
    """ti.init ourselves when the kernel profiler is wanted, then tell taichi_dem.runtime."""
    from taichi_dem import runtime
    import taichi as ti
    if spec.get("kernel_profiler"):
        kw = dict(arch=ti.cpu, default_fp=runtime.real_type(spec["precision"]), default_ip=ti.i32,
                  debug=False, log_level=ti.WARN, kernel_profiler=True)
        if spec.get("threads"):
            kw["cpu_max_num_threads"] = int(spec["threads"])
        ti.init(**kw)
        runtime._current = ("cpu", spec["precision"], spec.get("threads"), False)
    return ti


def _profile(e, ti, steps):
    """Wall time per cycle (s, synchronised Python timers): "step", `Engine.step(steps)`
    at the engine's own cycles per launch; "one_cycle", one-cycle launches (`_launch(1)`,
    rebuilds included); "forces", the contact-force pass launched alone on the same
    state (`_forces`, no gather); "body_update" = one_cycle - forces (body update and
    gather, walls, the launch's bookkeeping)."""
    clock = time.perf_counter
    out = {}
    e._launch(1)   # compiles the one-cycle launch
    ti.sync()
    t0 = clock()
    e.step(steps)
    ti.sync()
    out["step"] = (clock() - t0) / steps
    t0 = clock()
    for _ in range(steps):
        e._launch(1)
        ti.sync()
    out["one_cycle"] = (clock() - t0) / steps
    e.finish_forces()
    t0 = clock()
    for _ in range(steps):
        e._forces(e.pairs, e.frictional, e.dt_value)
        ti.sync()
    out["forces"] = (clock() - t0) / steps
    e._pending = True
    e.finish_forces()
    out["body_update"] = out["one_cycle"] - out["forces"]
    return out


def _empty_kernel_cost(ti, e):
    """Launch cost of a trivial kernel (s) and of a trivial data-oriented template kernel."""
    f = e.health

    @ti.kernel
    def nothing():
        f[2] = f[2] + 0.0

    nothing()
    ti.sync()
    n = 2000
    t0 = time.perf_counter()
    for _ in range(n):
        nothing()
    ti.sync()
    return (time.perf_counter() - t0) / n


def worker(spec):
    t_start = time.perf_counter()
    ti = _init_taichi(spec)
    from taichi_dem.engine import Engine
    from taichi_dem.scene import Numerics
    from taichi_dem import measure

    a, box, dt, skin_frac = build_assembly(spec)
    t_scene = time.perf_counter()
    num = Numerics(dt=dt, damping=0.0, precision=spec["precision"], threads=spec.get("threads"),
                   skin=skin_frac, update_every=0)
    e = Engine(a, box, material(), num, pair_capacity=spec.get("pair_capacity", 12))
    ti.sync()
    t_con = time.perf_counter()
    if spec.get("matched_start"):
        _verlet_start(e)
    e.step(1)
    ti.sync()
    t_first = time.perf_counter()
    e.step(max(spec.get("warmup", 100) - 1, 0))
    ti.sync()
    steps = int(spec["steps"])
    rebuilds0 = e.rebuilds
    t0 = time.perf_counter()
    e.step(steps)
    ti.sync()
    loop = time.perf_counter() - t0
    out = dict(scene=spec["scene"], n=a.n_bodies, n_disks=a.n_disks, precision=spec["precision"],
               threads=spec.get("threads"), steps=steps, loop_s=loop, steps_per_s=steps / loop,
               disk_steps_per_s=a.n_disks * steps / loop, body_steps_per_s=a.n_bodies * steps / loop,
               dt=dt, scene_s=t_scene - t_start, construct_s=t_con - t_scene,
               first_step_s=t_first - t_con, compile_s=t_first - t_scene,
               rebuilds_in_timed=e.rebuilds - rebuilds0, pair_capacity=e.pairs.capacity,
               cycle=e.cycle)
    if spec.get("measure"):
        out.update(_measure(e, measure))
    if spec.get("profile"):
        ps = int(spec.get("profile_steps", steps))
        out["profile_steps"] = ps
        out["profile_s_per_step"] = _profile(e, ti, ps)
        out["empty_kernel_s"] = _empty_kernel_cost(ti, e)
    if spec.get("kernel_profiler"):
        ti.profiler.clear_kernel_profiler_info()
        ps = int(spec.get("profile_steps", steps))
        e.step(ps)
        ti.sync()
        rec = {}
        try:
            from taichi.profiler.kernel_profiler import get_default_kernel_profiler
            prof = get_default_kernel_profiler()
            prof._update_records()  # noqa: SLF001 (private, Taichi 1.7)
            prof._count_statistics()  # noqa: SLF001
            for name, st in prof._statistical_results.items():  # noqa: SLF001
                rec[name] = [st.counter, st.total_time / 1e3]  # ms -> s
        except Exception as exc:  # the private API may move between Taichi versions
            out["kernel_profiler_error"] = repr(exc)
        out["kernel_profiler_s_per_step"] = {k: v[1] / ps for k, v in rec.items()}
        out["kernel_profiler_calls_per_step"] = {k: v[0] / ps for k, v in rec.items()}
    return out


def _verlet_start(e):
    """Make the leapfrog start from LAMMPS's velocity-Verlet state: the packing's
    velocities are v(0) (LAMMPS), our engine stores v(-dt/2), so v(-dt/2) = v(0) -
    dt/2 F(0)/m with F(0) the forces the constructor computed (same for spins)."""
    h = 0.5 * e.dt_value
    m, inertia = e.mass.to_numpy(), e.inertia.to_numpy()
    e.v.from_numpy((e.v.to_numpy() - h * e.f.to_numpy() / m[:, None]).astype(e.np_real))
    e.w.from_numpy((e.w.to_numpy() - h * e.torque.to_numpy() / inertia).astype(e.np_real))


def _measure(e, measure):
    sig = measure.contact_stress(e, include_walls=False)
    ws = measure.wall_stress(e)
    return dict(mean_stress=0.5 * float(sig[0, 0] + sig[1, 1]), stress=sig.tolist(),
                wall_stress=[ws["xx"], ws["yy"]], kinetic_energy=measure.kinetic_energy(e),
                coordination=float(2.0 * len(measure.pair_contacts(e)["i"]) / e.nd))


# ----------------------------------------------------------------------- driver side

def run_worker(spec, timeout=900, cold_cache=False):
    """Run one configuration in a fresh Python process; returns the worker's dict.

    cold_cache: give Taichi an empty offline kernel cache (compile time from scratch).
    """
    env = dict(os.environ, TI_SKIP_VERSION_CHECK="ON", ENABLE_TAICHI_HEADER_PRINT="0",
               PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    tmp = None
    if cold_cache:
        tmp = tempfile.mkdtemp(prefix="ticache_")
        env["TI_OFFLINE_CACHE_FILE_PATH"] = tmp
    try:
        proc = subprocess.run([sys.executable, "-m", "benchmarks.engine_peer"], input=json.dumps(spec),
                              capture_output=True, text=True, timeout=timeout, env=env, cwd=REPO)
    finally:
        if tmp:
            import shutil
            shutil.rmtree(tmp, ignore_errors=True)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"engine worker failed (rc {proc.returncode}) for {spec}:\n"
                           f"{proc.stderr[-3000:]}")
    return json.loads(lines[-1])


if __name__ == "__main__":
    print(json.dumps(worker(json.loads(sys.stdin.read()))), flush=True)
