"""Reliability (issue 8): bad input, stability at the extremes, kill and resume."""
import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from taichi_dem import (Assembly, Engine, InstabilityError, Material, Numerics, Scene,
                        SceneError, measure, protocol)
from taichi_dem.biaxial import prepare_sample
from taichi_dem.clump_shape import make_clump
from helpers import compacted_disks

R = 1e-3


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize("data, name", [
    ({"grains": {"radius": -1e-3}}, "grains.radius"),
    ({"grains": {"radius": 0.0}}, "grains.radius"),
    ({"material": {"kn": 0.0}}, "material.kn"),
    ({"material": {"density": -5.0}}, "material.density"),
    ({"material": {"mu": -0.1}}, "material.mu"),
    ({"grains": {"a2": 0.8}}, "grains.a2"),
    ({"grains": {"n": 0}}, "grains.n"),
    ({"grains": {"n": 2.5}}, "grains.n"),
    ({"grains": {"case": 4}}, "grains.case"),
    ({"grains": {"colour": 1}}, "grains.colour"),
    ({"grain": {"n": 10}}, "grain"),
    ({"numerics": {"arch": "tpu"}}, "numerics.arch"),
    ({"numerics": {"precision": "float16"}}, "numerics.precision"),
    ({"numerics": {"safety": "fast"}}, "numerics.safety"),
    ({"protocol": {"aspect": 0.0}}, "protocol.aspect"),
    ({"protocol": {"confinement": float("nan")}}, "protocol.confinement"),
    ({"protocol": {"affine_speed": -0.1}}, "protocol.affine_speed"),
    ({"numerics": {"cycles_per_launch": 0}}, "numerics.cycles_per_launch"),
])
def test_bad_scene_values_name_the_parameter(data, name):
    with pytest.raises(SceneError, match=name.replace(".", r"\.")):
        Scene.from_dict(data)


def test_bad_toml_and_clump_disks_and_box(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[grains]\nn = = 3\n")
    with pytest.raises(SceneError, match="not valid TOML"):
        Scene.from_toml(bad)
    with pytest.raises(SceneError, match="cannot be read"):
        Scene.from_toml(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="n_disks"):
        make_clump(3.0, 4)
    a = Assembly.disks([[0.0, 0.0]], [R])
    with pytest.raises(SceneError, match="box"):
        Engine(a, (1.0, 0.0, 0.0, 1.0))


def test_packing_that_cannot_fit_fails_early():
    scene = Scene.from_dict({"grains": {"n": 50, "shape": "disk", "a2": 1.0},
                             "protocol": {"initial_solid_fraction": 0.7}})
    with pytest.raises(ValueError, match="initial_solid_fraction"):
        prepare_sample(scene)


def test_cli_rejects_bad_values_before_work(tmp_path):
    cmd = [sys.executable, "-m", "taichi_dem", "biaxial", "--a2", "0.5", "--out", str(tmp_path)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and "grains.a2" in run.stderr
    run = subprocess.run(cmd[:5] + ["1.56", "--clump-disks", "3", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and "n_disks" in run.stderr


def test_time_step_above_critical_is_refused():
    a = Assembly.disks([[0.0, 0.0], [2.5e-3, 0.0]], [R, R])
    with pytest.raises(SceneError, match="critical time step"):
        Engine(a, (-0.01, 0.01, -0.01, 0.01), numerics=Numerics(dt=1e-4))


# -------------------------------------------------------------- stability


def test_near_critical_time_step_is_stable_and_beyond_stops_cleanly():
    base = compacted_disks(n=200, seed=5)
    x, r, box = base.x.to_numpy(), base.radius.to_numpy(), measure.box(base)
    for factor, stable in ((0.9, True), (1.5, False)):
        e = Engine(Assembly.disks(x, r), box, Material(mu=0.45),
                   Numerics(dt=factor * base.dt_critical, damping=0.0), allow_unstable_dt=True)
        e.v.from_numpy(np.random.default_rng(0).normal(0, 1e-3, (e.nb, 2)))
        if stable:
            e.step(3000)
            e.check_health()
            assert np.all(np.isfinite(e.x.to_numpy()))
        else:
            with pytest.raises(InstabilityError, match="cause: time step") as why:
                e.step(3000)
            assert "1.50 times the critical" in str(why.value)


STIFF = Material(kn=1.5e9, kt=1.0e9, wall_kn=1.5e9, wall_kt=1.0e9, mu=0.0)   # kN x 100


@pytest.mark.parametrize("material, stress", [(STIFF, 1e7)])
def test_stiff_contacts_and_high_stress_confine_without_blow_up(material, stress):
    e = compacted_disks(n=150, seed=6, stress=stress, material=material)
    s = measure.wall_stress(e)
    assert abs(s["xx"] - stress) / stress < 0.01
    assert abs(measure.contact_stress(e)[1, 1] - s["yy"]) / s["yy"] < 0.02
    pc = measure.pair_contacts(e)
    # mean overlap from the wall stress alone: sum fn |l| = (s_xx + s_yy) V for
    # frictionless disks, so <u> = (s_xx + s_yy) V / (kN sum |l|), 0.013 R here (kN / stress
    # = 150); measured 0.0121 R, 8 % below (the larger grains carry more force): 15 %
    x = e.x.to_numpy()
    branch = np.linalg.norm(x[pc["j"]] - x[pc["i"]], axis=1)
    expected = (s["xx"] + s["yy"]) * measure.volume(e) / (material.kn * branch.sum())
    assert pc["overlap"].mean() == pytest.approx(expected, rel=0.15)
    # the largest of N contact forces with an exponential tail is about ln(N) times the
    # mean (ln 287 = 5.7); measured 3.7
    assert pc["overlap"].max() < math.log(len(branch)) * expected


def test_10_mpa_on_paper_contacts_stops_cleanly():
    """kN / sigma = 1.5: overlaps would exceed the radii; the run stops with the cause
    (the time step is the stable default)."""
    with pytest.raises(InstabilityError, match="cause: overlap") as why:
        compacted_disks(n=150, seed=6, stress=1e7, material=Material(mu=0.0))
    assert "kN / (stress t) = 1.5 " in str(why.value)


def test_non_finite_state_stops_with_its_cause():
    """Two disks on the same centre have no contact normal: NaN forces at a stable dt."""
    x = [[0.0, 0.0], [0.0, 0.0], [3 * R, 0.0]]
    e = Engine(Assembly.disks(x, [R] * 3), (-0.01, 0.01, -0.01, 0.01), Material(mu=0.0))
    with pytest.raises(InstabilityError, match="cause: non-finite state"):
        e.step(256)


@pytest.mark.parametrize("mu", [0.0, 10.0])
def test_friction_extremes_hold_the_confinement(mu):
    e = compacted_disks(n=150, seed=7)
    e.set_friction(mu=mu)
    protocol.confine(e, 1e5, max_speed=0.5)
    sigma = measure.contact_stress(e)
    assert sigma[0, 0] == pytest.approx(1e5, rel=0.02)


def test_single_grain_bounces_off_a_wall_and_empty_box():
    """One disk against the left wall, undamped: contact duration pi sqrt(m / k_wall),
    elastic rebound, nothing touches it afterwards."""
    v0 = 0.1
    a = Assembly.disks([[-2e-3 + R + 1e-6, 0.0]], [R], v=[[-v0, 0.0]])
    e = Engine(a, (-2e-3, 2e-3, -2e-3, 2e-3), Material(mu=0.45, wall_mu=0.45),
               Numerics(damping=0.0, safety=0.02))
    touching = []
    for _ in range(400):
        e.step()
        touching.append(e.wall_force.to_numpy()[0] > 0)
    m = e.mass.to_numpy()[0]
    expected = math.pi * math.sqrt(m / e.material.wall_kn)
    # counted in whole steps (dt = expected / 157): within two steps
    assert abs(sum(touching) * e.dt - expected) < 2.5 * e.dt
    v = measure.synchronous_velocities(e)[0][0]
    assert v[0] == pytest.approx(v0, rel=1e-3) and abs(v[1]) < 1e-12
    assert measure.coordination(e) == 0.0 and not touching[-1]
    with pytest.raises(SceneError, match="grains.n"):
        Scene.from_dict({"grains": {"n": 0}})


def test_large_initial_overlaps_are_pushed_apart_without_explosion():
    rng = np.random.default_rng(3)
    n = 200
    r = np.full(n, R)
    x = rng.uniform(0.005, 0.025, (n, 2))      # solid fraction 2.5: deep overlaps everywhere
    e = Engine(Assembly.disks(x, r), (0.0, 0.03, 0.0, 0.03), Material(mu=0.0), Numerics(safety=0.1))
    stored = measure.elastic_energy(e)
    for _ in range(10):      # damped: the energy only falls (an explosion would create some)
        e.step(2000)
        assert measure.kinetic_energy(e) + measure.elastic_energy(e) < stored
    # the disks fill 0.70 of the box, below jamming (0.84): the overlaps left are those of
    # collisions at the speeds left, sqrt(2) v_max sqrt(m / kN) at most (measured none;
    # 9e-4 R at 20,000 cycles); the energy fell by 1.3e-8 (bound 1e-4)
    pc = measure.pair_contacts(e)
    collision = math.sqrt(2) * measure.max_speed(e) * math.sqrt(e.mass.to_numpy().max() / e.material.kn)
    assert pc["overlap"].max(initial=0.0) <= collision
    assert measure.kinetic_energy(e) + measure.elastic_energy(e) < 1e-4 * stored
    # nobody left the box, nor presses into a wall deeper than a collision does
    assert np.all(np.abs(e.x.to_numpy() - 0.015) <= 0.015 - R + collision)


def test_a2_3_clumps_reach_and_hold_confinement():
    scene = Scene.from_dict({"grains": {"n": 60, "a2": 3.0, "clump_disks": 32, "case": 1},
                             "protocol": {"full_strain": 0.0}})
    sample = prepare_sample(scene)
    e = sample.engine
    e.step(3000)
    s = measure.wall_stress(e)
    for w in ("left", "right", "bottom", "top"):
        assert abs(s[w] - 1e5) / 1e5 < 0.02
    assert measure.contact_stress(e)[0, 0] == pytest.approx(s["xx"], rel=0.02)


FLOAT32_RUN = """
import json, sys
import numpy as np
from taichi_dem import Assembly, Engine, Material, Numerics, generate, measure, protocol
precision, state = sys.argv[1], sys.argv[2]
f32 = lambda a: np.asarray(a, float).astype(np.float32).astype(float)
R = f32(1e-3)   # the same disks in both precisions (1e-3 is 4.7e-8 off in float32)
# head-on collision of two disks: contact duration (gap crossings interpolated), rebound
v0 = 0.1
a = Assembly.disks([[0.0, 0.0], [2 * R + 1e-5, 0.0]], [R, R], v=[[v0, 0], [-v0, 0]])
e = Engine(a, (-0.01, 0.01, -0.01, 0.01), Material(mu=0.0),
           Numerics(damping=0.0, safety=0.02, precision=precision))
gap = [float(np.diff(e.x.to_numpy()[:, 0].astype(float))[0]) - 2 * R]
for _ in range(300):
    e.step()
    gap.append(float(np.diff(e.x.to_numpy()[:, 0].astype(float))[0]) - 2 * R)
gap = np.array(gap)
k0 = int(np.argmax(gap < 0))
k1 = len(gap) - 1 - int(np.argmax(gap[::-1] < 0))
t_in = k0 - 1 + gap[k0 - 1] / (gap[k0 - 1] - gap[k0])
t_out = k1 + gap[k1] / (gap[k1] - gap[k1 + 1])
out = dict(duration=(t_out - t_in) * e.dt,
           rebound=float(measure.synchronous_velocities(e)[0][1, 0] / v0))
# 300 undamped, frictional steps of a kicked packing, the same start in both precisions
if precision == "float64":
    rng = np.random.default_rng(8)
    r = generate.size_mix(150, R, rng)
    x, box = generate.random_cloud(r, 2.0, 0.35, rng)
    c = Engine(Assembly.disks(x, r), box, Material(mu=0.0), Numerics())
    protocol.confine(c, 1e5, max_speed=0.5)
    np.savez(state, x=f32(c.x.to_numpy()), r=f32(c.radius.to_numpy()), box=f32(measure.box(c)))
s = np.load(state)
p = Engine(Assembly.disks(s["x"], s["r"]), tuple(s["box"]), Material(mu=0.45),
           Numerics(damping=0.0, precision=precision))
p.v.from_numpy(f32(np.random.default_rng(0).normal(0, 2e-3, (p.nb, 2))).astype(p.np_real))
p.step(300)
out.update(elastic=measure.elastic_energy(p), stress=measure.contact_stress(p).tolist(),
           mean_overlap=float(measure.pair_contacts(p)["overlap"].mean()), length=float(s["box"][1] - s["box"][0]))
print(json.dumps(out))
"""


def test_float32_run_is_close_to_float64(tmp_path):
    """A two-disk collision and 300 steps of a kicked packing (walls fixed, no servo to
    pull both back to the same stress), from the same float32-representable start.

    Positions are float64 in both precisions (engine docstring), so float32 resolves a
    branch vector (about 2 R long), not a position in the box: to eps 2 R (2.4e-10 m).
    Before that (positions in float32, resolved to eps L = 4e-9 m in this box) the
    collision lasted 3.2e-5 longer, rebounded 1.2e-4 faster and the kicked packing's
    stresses were 2.7 Pa from float64's: each fails its bound below."""
    script = tmp_path / "run.py"
    script.write_text(FLOAT32_RUN)
    out = {}
    for precision in ("float64", "float32"):
        run = subprocess.run([sys.executable, str(script), precision, str(tmp_path / "state.npz")],
                             capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr
        out[precision] = json.loads(run.stdout.strip().splitlines()[-1])
    m_eff = 0.5 * 2650 * math.pi * R**2
    duration = math.pi * math.sqrt(m_eff / 1.5e7)
    a, b = out["float64"], out["float32"]
    eps = float(np.finfo(np.float32).eps)
    # leapfrog at dt = t_c / 111: measured 4e-5 from the closed form in both precisions;
    # float32 9e-7 from float64 (the gap after the contact 1e-11 m apart, on steps of
    # 9e-8 m), its rebound velocity 6.4e-6 off float64's (the overlap, 3.3e-6 m at most,
    # read to eps 2 R: 7e-5 of it)
    assert a["duration"] == pytest.approx(duration, rel=2e-4)
    assert b["duration"] == pytest.approx(a["duration"], rel=1e-5)
    assert a["rebound"] == pytest.approx(1.0, abs=1e-4)
    assert b["rebound"] == pytest.approx(a["rebound"], abs=2e-5)
    # branch vectors resolved to eps 2 R, 1.9e-5 of the mean overlap (1.3e-5 m): stresses
    # and stored energy agree to that (measured 0.23 Pa, 2.3e-6 of the mean stress, and
    # 2.1e-6 of the energy)
    resolution = eps * 2 * R / a["mean_overlap"]
    assert 1e-5 < resolution < 3e-5
    sa, sb = np.array(a["stress"]), np.array(b["stress"])
    assert np.abs(sb - sa).max() < resolution * np.trace(sa) / 2
    assert b["elastic"] == pytest.approx(a["elastic"], rel=resolution)


# ------------------------------------------------------- checkpoints, resume
ARGS = ["biaxial", "--a2", "1.56", "--case", "1", "--grains", "30", "--seed", "3",
        "--threads", "1", "--strain", "0.004", "--full-strain", "0.006", "--no-pictures",
        "--checkpoint-every", "0.5"]
PREPARATION, STRAIN_TESTS = ("compaction", "closing", "confinement"), ("E2", "E1", "full")


def _checkpoint(path):
    """(meta, engine cycle) of the checkpoint at `path`, or (None, None)."""
    try:
        with np.load(path) as f:
            return json.loads(str(f["meta"])), int(f["s_cycle"])
    except Exception:
        return None, None


def _phase(path):
    return (_checkpoint(path)[0] or {}).get("phase")


def _kill_during(cmd, out, phases, log):
    """Start `cmd`, SIGKILL it once its checkpoint is in one of `phases`; check that
    every file it left under its final name is complete. Returns (meta, cycle)."""
    with open(log, "w") as stderr:
        run = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=stderr)
        deadline = time.time() + 300
        while time.time() < deadline and run.poll() is None and \
                _phase(out / "checkpoint.npz") not in phases:
            time.sleep(0.1)
        os.kill(run.pid, signal.SIGKILL)
        run.wait()
    meta, cycle = _checkpoint(out / "checkpoint.npz")
    assert meta is not None and meta["phase"] in phases, meta
    for path in out.rglob("*"):
        if path.suffix == ".json":
            json.loads(path.read_text())
        elif path.suffix == ".npz" and not path.name.startswith("."):
            np.load(path).files
    assert not (out / "summary.json").exists()
    return meta, cycle


def _assert_started_at(log_text, meta, cycle):
    """The first progress line of a resumed run ("[phase] cycle n ...", n counted from
    the phase's start) is in the checkpoint's phase, past the cycles it had done; a run
    that started over reports the compaction's first chunk."""
    first = next(line for line in log_text.splitlines() if line.startswith("["))
    label, n = re.match(r"\[([^\]]+)\] cycle (\d+)", first).groups()
    done = meta["done"] if meta["phase"] in STRAIN_TESTS else cycle - meta["start"]
    assert label.split(" (")[0] == meta["phase"], (first, meta["phase"])
    assert int(n) > done > 0, (first, done)


def test_sigkill_then_resume_is_bit_identical_and_leaves_no_partial_file(tmp_path):
    """Killed once in the preparation, resumed and killed again in a strain test, then
    resumed to the end: each resume starts at its checkpoint; the result is the
    uninterrupted run's, bit for bit (one thread)."""
    cmd = [sys.executable, "-m", "taichi_dem"] + ARGS
    reference = subprocess.run(cmd + ["--quiet", "--out", str(tmp_path / "a")],
                               capture_output=True, text=True, timeout=600)
    assert reference.returncode == 0, reference.stderr
    out = tmp_path / "b"
    _kill_during(cmd + ["--quiet", "--out", str(out)], out, PREPARATION, tmp_path / "run.log")
    meta, cycle = _checkpoint(out / "checkpoint.npz")
    log = tmp_path / "resume1.log"
    _kill_during(cmd + ["--out", str(out), "--resume"], out, STRAIN_TESTS, log)
    _assert_started_at(log.read_text(), meta, cycle)
    meta, cycle = _checkpoint(out / "checkpoint.npz")
    resumed = subprocess.run(cmd + ["--out", str(out), "--resume"], capture_output=True,
                             text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    _assert_started_at(resumed.stderr, meta, cycle)
    a = json.loads((tmp_path / "a" / "summary.json").read_text())
    b = json.loads((out / "summary.json").read_text())
    for key in ("porosity", "coordination", "E1", "E2", "n_contacts", "peak_friction_angle_deg"):
        assert a[key] == b[key]
    assert (tmp_path / "a" / "stress_strain.csv").read_text() == (out / "stress_strain.csv").read_text()
    assert not list(out.rglob("*.part")) and not (out / "checkpoint.npz").exists()
