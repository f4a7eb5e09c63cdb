"""Engine core (issue 2): each test checks a physical law or an independent computation."""
import math
import numpy as np
import pytest

from taichi_dem import Assembly, Engine, Material, Numerics, LEFT, RIGHT, BOTTOM, TOP
from taichi_dem import measure
from helpers import brute_force_pairs, compacted_disks, contact_set

R = 1e-3
KN = 1.5e7


def test_head_on_collision_duration_and_restitution():
    v0 = 0.1
    a = Assembly.disks([[0.0, 0.0], [2 * R + 1e-5, 0.0]], [R, R], v=[[v0, 0], [-v0, 0]])
    e = Engine(a, (-0.01, 0.01, -0.01, 0.01), Material(mu=0.0), Numerics(damping=0.0, safety=0.02))
    touching, start = False, None
    for _ in range(100000):
        e.step()
        gap = np.linalg.norm(np.diff(e.x.to_numpy(), axis=0)) - 2 * R
        if gap < 0 and not touching:
            touching, start = True, e.time
        if gap >= 0 and touching:
            break
    m_eff = 0.5 * 2650 * math.pi * R**2
    expected = math.pi * math.sqrt(m_eff / KN)
    assert abs((e.time - start) - expected) / expected < 5e-3
    v = measure.synchronous_velocities(e)[0]
    assert abs(abs(v[0, 0]) / v0 - 1) < 1e-3 and v[0, 0] < 0 < v[1, 0]


def _kicked_energy_drift(base, damping, cycles=3000):
    """Largest |E(t) - E(0)| over the kick's kinetic energy K0, E = kinetic + elastic,
    for the packing of `base` rebuilt with `damping`, walls fixed, kicked with random
    velocities (K0 about 1e-5 J against about 1 J stored in the contacts)."""
    e = Engine(Assembly.disks(base.x.to_numpy(), base.radius.to_numpy()), measure.box(base),
               Material(mu=0.0), Numerics(damping=damping))
    e.v.from_numpy(np.random.default_rng(0).normal(0, 2e-3, (e.nb, 2)))
    e.step(1)
    k0 = measure.kinetic_energy(e)
    energy0 = k0 + measure.elastic_energy(e)
    worst = 0.0
    for _ in range(cycles // 150):
        e.step(150)
        worst = max(worst, abs(measure.kinetic_energy(e) + measure.elastic_energy(e) - energy0))
    return worst / k0


def test_energy_conserved_in_dense_frictionless_packing():
    base = compacted_disks(n=300, seed=2)
    # leapfrog: the energy wobbles by about (omega dt)^2 / 8 of the vibration energy; at
    # dt = 0.2 dt_c the stiffest modes have omega dt <= 0.4 (0.02); measured 0.0065 K0
    bound = 0.03
    assert _kicked_energy_drift(base, 0.0) < bound
    # control: the same run with the PFC damping on loses the kick (measured 1.06 K0)
    assert _kicked_energy_drift(base, 0.7, cycles=1500) > 10 * bound


def _spinning_pair(overlap):
    """Disk 0 spinning at fixed speed against disk 1, both of huge mass (kinematic)."""
    heavy = 1e12
    a = Assembly(x=[[0.0, 0.0], [2 * R - overlap, 0.0]], angle=[0, 0], mass=[heavy, heavy],
                 inertia=[heavy, heavy], area=[math.pi * R**2] * 2, disk_body=[0, 1],
                 disk_offset=[[0, 0], [0, 0]], disk_radius=[R, R], w=[0.1, 0.0])
    return Engine(a, (-0.01, 0.01, -0.01, 0.01), Material(mu=0.45), Numerics(damping=0.0, dt=1e-3))


def test_friction_sticks_then_slides_and_history_vanishes():
    overlap = 1e-5
    e = _spinning_pair(overlap)
    fn = KN * overlap
    lever = R - overlap / 2
    slipped = []
    for _ in range(120):
        e.step()
        pc = measure.pair_contacts(e)
        assert len(pc["i"]) == 1
        displacement = 0.1 * lever * e.time      # surface displacement of disk 0 at the contact
        elastic = 1.0e7 * displacement
        ft = pc["ft"][0]                         # disk 0's surface drags disk 1 along +t
        if elastic < 0.45 * fn * (1 - 1e-9):
            assert ft == pytest.approx(elastic, rel=1e-6)
        else:
            slipped.append(ft / (0.45 * pc["fn"][0]))
    assert len(slipped) > 20 and np.allclose(slipped, 1.0, rtol=1e-9)
    # separate: the history is dropped
    e.x.from_numpy(np.array([[0.0, 0.0], [2 * R + 1e-6, 0.0]]))
    e.step()
    e.x.from_numpy(np.array([[0.0, 0.0], [2 * R - overlap, 0.0]]))
    e.w.from_numpy(np.zeros(2))
    e.v.from_numpy(np.zeros((2, 2)))
    e.step()
    assert abs(measure.pair_contacts(e)["ft"][0]) < 1e-12


@pytest.mark.parametrize("seed", [0, 1])
def test_broadphase_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = 400
    radius = rng.uniform(0.5e-3, 1.5e-3, n)
    x = rng.uniform(0, 0.04, (n, 2))
    x[:20, 0] = rng.uniform(-1e-3, 0.5e-3, 20)    # at and beyond the left and right walls
    x[20:40, 0] = rng.uniform(0.0395, 0.0415, 20)
    # overlapping random disks, heavy so that they drift a fraction of the skin per step
    e = Engine(Assembly.disks(x, radius, density=1e9), (0.0, 0.04, 0.0, 0.04),
               Material(mu=0.3), Numerics(damping=0.0, safety=0.01), pair_capacity=4)
    assert contact_set(e) == brute_force_pairs(x, radius)
    rebuilds = e.rebuilds
    for _ in range(30):
        e.step(3)
        assert contact_set(e) == brute_force_pairs(e.x.to_numpy(), radius)
    assert e.rebuilds > rebuilds                    # both reuse and rebuild were exercised
    assert e.cycle / (e.rebuilds - rebuilds) > 2


def test_servo_reaches_and_holds_stress_and_contact_stress_agrees():
    e = compacted_disks(n=300, seed=3)
    e.step(2000)
    s = measure.wall_stress(e)
    for w in ("left", "right", "bottom", "top"):
        assert abs(s[w] - 1e5) / 1e5 < 0.01
    sigma = measure.contact_stress(e)
    assert abs(sigma[0, 0] - s["xx"]) / s["xx"] < 0.02
    assert abs(sigma[1, 1] - s["yy"]) / s["yy"] < 0.02
    assert abs(sigma[0, 1]) < 0.05 * s["xx"]      # a finite sample carries some shear


def test_capacity_overflow_grows_without_losing_contacts():
    e = compacted_disks(n=300, seed=4)
    state = dict(x=e.x.to_numpy(), r=e.radius.to_numpy())
    box = measure.box(e)
    tight = Engine(Assembly.disks(state["x"], state["r"]), box, Material(mu=0.0), Numerics(),
                   pair_capacity=1)
    assert tight.pairs.capacity > 1
    assert tight.pairs.slots > 300 + 64            # the pair arrays grew too (overflow 3)
    assert contact_set(tight) == brute_force_pairs(state["x"], state["r"])
    assert contact_set(tight) == contact_set(e)
