"""Same input, same output, at any thread count: every reduction of the engine (pair
forces, wall force sums, the Eq. 1 group sums) is summed in a fixed order.

Small scenes run their loops serially on the CPU (`backend.SERIAL_LIGHT`, `SERIAL_HEAVY`);
the scenes here set both to 0, so every loop runs in parallel on a few thousand member
disks (the slow variant keeps the thresholds, on more than 20,000). Each run also counts
its OS threads: Taichi's pool adds one per worker, so a thread count that did not take
effect shows."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).parent.parent

_RUN = """
import json, os, sys
import numpy as np
import taichi_dem.backend as backend
from taichi_dem import Engine, Material, Numerics, measure
from benchmarks.lattice_clumps import lattice_clumps
threads, cycles, out, boundary = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4]
serial = sys.argv[5] == "serial"
cols, rows = int(sys.argv[6]), int(sys.argv[7])
relaxation = sys.argv[8]
if cols * rows < 700:            # below 20,000 member disks: every loop parallel all the same
    backend.SERIAL_LIGHT = backend.SERIAL_HEAVY = 0
a, box = lattice_clumps(cols, rows)   # clumps of a2 = 3, 32 member disks, in contact
mat = Material()
e = Engine(a, box, mat, Numerics(threads=threads, update_every=1, serial_loops=serial),
           boundary=boundary)
b = e.backend
assert (b.serial_light and b.serial_heavy) if serial else not (b.serial_light or b.serial_heavy)
from taichi.lang import impl
assert impl.current_cfg().cpu_max_num_threads == threads   # the runtime's own count
e.set_relaxation(relaxation)
for wall in range(4):
    e.set_wall_servo(wall, 1e5, max_speed=0.2, approach_factor=5.0)
walls = 0
for _ in range(cycles // 250):
    e.step(250)
    walls = max(walls, int(np.count_nonzero(e.wall_force.to_numpy())))
state = e.get_state()
state["rebuilds"] = np.array(e.rebuilds)
np.savez(out, **state)
print(json.dumps(dict(nd=e.nd, walls=walls, contacts=int(len(measure.pair_contacts(e)["i"])),
                      scaled=int(np.count_nonzero(e.pairs.scale.to_numpy() != 1.0)),
                      rebuilds=e.rebuilds, os_threads=len(os.listdir("/proc/self/task")))))
"""
SMALL, PAPER = (8, 12), (20, 35)   # 96 clumps (3,072 member disks); 700 (22,400)


def _runs(tmp_path, cycles, threads=(1, 2, 3), src=ROOT, boundary="walls", loops="default",
          lattice=SMALL, relaxation="damped"):
    script = tmp_path / "run.py"
    script.write_text(_RUN)
    out, info = {}, {}
    for t in threads:
        path = tmp_path / f"state{t}.npz"
        run = subprocess.run([sys.executable, str(script), str(t), str(cycles), str(path),
                              boundary, loops, *map(str, lattice), relaxation],
                             capture_output=True, text=True, cwd=src, timeout=900,
                             env={**os.environ, "PYTHONPATH": str(src)})
        assert run.returncode == 0, run.stderr
        info[t] = json.loads(run.stdout.strip().splitlines()[-1])
        out[t] = dict(np.load(path))
    return out, info


def _same_runs(out, info, threads):
    """The runs at `threads` are those at 1 thread bit for bit, each with its own pool."""
    for t in threads:
        assert info[t]["os_threads"] - info[1]["os_threads"] == t - 1, (t, info)
        assert {k: v for k, v in info[t].items() if k != "os_threads"} == \
            {k: v for k, v in info[1].items() if k != "os_threads"}
        for key in out[1]:
            assert np.array_equal(out[1][key], out[t][key]), (t, key)


def test_clump_scene_is_bit_identical_at_1_2_and_3_threads(tmp_path):
    """3,072 member disks, every loop parallel, servo walls, friction, Eq. 1 every cycle,
    rebuilds: the whole state after 1,000 cycles is the same bit for bit at 1, 2 and 3
    threads, and each run had the worker threads it asked for."""
    out, info = _runs(tmp_path, 1000)
    # the reductions were exercised: wall contacts, grain contacts with Eq. 1 scales
    assert info[1]["walls"] >= 2 and info[1]["contacts"] > 150 and info[1]["scaled"] > 20
    assert info[1]["rebuilds"] > 1
    _same_runs(out, info, (2, 3))


@pytest.mark.slow
def test_paper_size_clump_scene_is_bit_identical_at_1_2_and_3_threads(tmp_path):
    """22,400 member disks, loops parallel by the engine's own thresholds, 1,500 cycles.
    (With atomic wall and group sums, 3 threads changed every field of this state, 2 did
    not: Taichi's chunks happened to keep the order.)"""
    out, info = _runs(tmp_path, 1500, lattice=PAPER)
    assert info[1]["nd"] >= 20_000
    assert info[1]["walls"] >= 2 and info[1]["contacts"] > 1000 and info[1]["scaled"] > 100
    assert info[1]["rebuilds"] > 2
    _same_runs(out, info, (2, 3))


def test_periodic_cell_is_bit_identical_at_1_and_2_threads(tmp_path):
    """The same clumps in a periodic cell, every face servo-held: the cell's stress
    sums (by blocks of disks, `boundaries.cell.PeriodicCell.force_loop`) and the whole
    state after 1,000 cycles are the same bit for bit at 1 and 2 threads."""
    out, info = _runs(tmp_path, 1000, threads=(1, 2), boundary="periodic")
    assert info[1]["walls"] == 4 and info[1]["contacts"] > 150 and info[1]["rebuilds"] > 1
    _same_runs(out, info, (2,))


def test_fire_relaxation_is_bit_identical_at_1_and_2_threads(tmp_path):
    """The clumps under FIRE (`fire.py`): its power and norms are summed by blocks of
    bodies, so the state after 1,000 cycles is the same bit for bit at 1 and 2 threads."""
    out, info = _runs(tmp_path, 1000, threads=(1, 2), relaxation="fire")
    assert info[1]["walls"] >= 2 and info[1]["contacts"] > 150 and info[1]["rebuilds"] > 1
    _same_runs(out, info, (2,))


def test_serial_loops_agree_with_parallel_ones_to_round_off(tmp_path):
    """`numerics.serial_loops` (every CPU loop serial, for one thread) on the same clumps:
    compiled and rounded differently, so not bit for bit, but after 300 cycles the same
    contacts and walls, positions within 1e-12 m and wall forces within 1e-9 relative of
    the parallel run (a loop run twice, or a reduction out of order, would be far off)."""
    serial, _ = _runs(tmp_path, 300, threads=(1,), loops="serial")
    (tmp_path / "p").mkdir()
    parallel, info = _runs(tmp_path / "p", 300, threads=(1,))
    s, p = serial[1], parallel[1]
    assert info[1]["contacts"] > 150
    assert np.array_equal(s["pair_count"], p["pair_count"])
    assert np.abs(s["x"] - p["x"]).max() < 1e-12
    assert np.allclose(s["wall_force"], p["wall_force"], rtol=1e-9, atol=0)


def test_wall_sums_are_those_of_the_wall_contacts():
    """Only the wall candidates are summed (disks that may touch a wall before the next
    rebuild): with the walls servoed fast onto a loose cloud and then compacted affinely,
    the wall sums stay those of every disk-wall contact found by brute force."""
    from taichi_dem import Assembly, Engine, Material, Numerics, generate, measure
    rng = np.random.default_rng(7)
    r = generate.size_mix(400, 1e-3, rng)
    x, box = generate.random_cloud(r, 2.0, 0.3, rng)
    e = Engine(Assembly.disks(x, r, v=rng.normal(0, 0.2, (400, 2))), box,
               Material(mu=0.3, wall_mu=0.3), Numerics())
    for wall in range(4):
        e.set_wall_servo(wall, 1e5, max_speed=0.2, approach_factor=5.0)
    touched = 0
    for chunk in range(30):
        if chunk == 20:
            e.set_affine_compaction(20.0)
        e.step(100)
        wc = measure.wall_contacts(e)
        sums = np.bincount(wc["wall"], weights=wc["fn"], minlength=4)
        assert np.allclose(e.wall_force.to_numpy(), sums, rtol=1e-9, atol=0), chunk
        cand = set(e.domain.cand.to_numpy()[:e.domain.cand_count[None]].tolist())
        assert set(wc["i"].tolist()) <= cand
        touched += len(wc["i"])
    assert touched > 50 and e.rebuilds > 10


@pytest.mark.slow
def test_whole_protocol_is_bit_identical_at_1_and_2_threads(tmp_path):
    """The paper's protocol on 700 grains of a2 = 3.0, case 2 (22,400 member disks):
    identical summary, contact table and curves at 1 and 2 threads (about 10 minutes
    each here)."""
    args = ["biaxial", "--a2", "3.0", "--case", "2", "--grains", "700", "--seed", "1",
            "--strain", "0.002", "--full-strain", "0.004", "--no-pictures", "--quiet"]
    out = {}
    for t in (1, 2):
        out[t] = tmp_path / f"t{t}"
        run = subprocess.run([sys.executable, "-m", "taichi_dem", *args, "--threads", str(t),
                              "--out", str(out[t])], capture_output=True, text=True, cwd=ROOT)
        assert run.returncode == 0, run.stderr
    a, b = (json.loads((out[t] / "summary.json").read_text()) for t in (1, 2))
    for key in a:
        if key not in ("timings", "wall_time_s", "scene"):
            assert a[key] == b[key], key
    for name in ("contacts.csv", "e1_test.csv", "e2_test.csv", "stress_strain.csv"):
        assert (out[1] / name).read_text() == (out[2] / name).read_text(), name
