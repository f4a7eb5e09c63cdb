"""FIRE relaxation (`protocol.relaxation = "fire"`, `fire.py`): the preparation reaches the
damped protocol's equilibrium criteria, checked from the contacts themselves, for disks,
clumps and ellipses in walls and in the periodic cell, in fewer cycles and to the same
packing; a broken mixing or an unstable time step does not pass."""
import math

import numpy as np
import pytest
import taichi as ti

from taichi_dem import Scene, measure, protocol
from taichi_dem.biaxial import prepare_sample
from taichi_dem.fabric import orientation_order
from taichi_dem.health import InstabilityError
from taichi_dem.protocol import ConvergenceError

from helpers import loose_disks

STRESS = 1e5


def scene(shape, boundary="walls", relaxation="fire", n=40, a2=2.25, case=2, seed=0):
    a2 = 1.0 if shape == "disk" else a2
    grains = {"n": n, "a2": a2, "case": case, "shape": shape}
    if shape == "clump":
        grains["clump_disks"] = 8
    return Scene.from_dict({"grains": grains,
                            "protocol": {"seed": seed, "full_strain": 0.0, "boundary": boundary,
                                         "relaxation": relaxation, "confinement": STRESS}})


def net_forces(e):
    """Each body's net force (N) summed in NumPy from the contact lists: the engine's
    force sums recomputed independently."""
    net = np.zeros((e.nb, 2))
    pc = measure.pair_contacts(e)
    f = measure.contact_force_vectors(pc)   # on disk j, so on body b; minus on a
    np.add.at(net, pc["b"], f)
    np.add.at(net, pc["a"], -f)
    if not e.periodic:
        wc = measure.wall_contacts(e)
        np.add.at(net, wc["b"], measure.contact_force_vectors(wc))
    return net, pc


def equilibrium_from_contacts(e, net, pc):
    """(unbalanced force ratio, largest relative face stress error) from the contacts
    (`net_forces`)."""
    ratio = np.mean(np.linalg.norm(net, axis=1)) / np.mean(np.hypot(pc["fn"], pc["ft"]))
    if e.periodic:
        stress = np.diag(measure.contact_stress(e))   # compression positive
        error = np.max(np.abs(stress - STRESS)) / STRESS
    else:
        wc = measure.wall_contacts(e)
        lengths = e.domain.side_lengths() * e.material.thickness
        load = np.bincount(wc["wall"], weights=wc["fn"], minlength=4)
        error = np.max(np.abs(load / lengths - STRESS)) / STRESS
    return ratio, error


@pytest.mark.parametrize("shape,boundary", [("disk", "walls"), ("ellipse", "walls"),
                                            ("clump", "walls"), ("disk", "periodic")])
def test_fire_prepares_to_the_damped_criteria(shape, boundary):
    sample = prepare_sample(scene(shape, boundary, n=80 if boundary == "periodic" else 40))
    e = sample.engine
    net, pc = net_forces(e)
    ratio, error = equilibrium_from_contacts(e, net, pc)
    p = sample.scene.protocol
    assert ratio < 1.001 * p.force_ratio
    assert error < 1.001 * p.stress_tolerance
    f = e.f.to_numpy()
    assert np.allclose(net, f, rtol=0, atol=1e-6 * np.abs(f).max() + 1e-9)
    assert not e.relaxing and e.par.dt[None] == e.dt   # the strain tests run damped


def test_fire_prepares_the_damped_packing_in_far_fewer_cycles():
    """60 ellipses of case 2: every phase of the preparation in fewer cycles, the whole
    in under a third (measured: 10,750 against 46,500 cycles); porosity and orientation
    order as the damped protocol's (measured: 0.006 and 0.05 apart, as far as the damped
    protocol's seeds 0 and 1 are from each other: 0.008 and 0.06)."""
    damped, fire = (prepare_sample(scene("ellipse", relaxation=r, n=60)) for r in ("damped", "fire"))
    for phase in damped.cycles:
        assert fire.cycles[phase] < damped.cycles[phase]
    assert sum(fire.cycles.values()) < sum(damped.cycles.values()) / 3
    assert abs(measure.porosity(fire.engine) - measure.porosity(damped.engine)) < 0.015
    s = [orientation_order(x.engine.angle.to_numpy(), 2)[0] for x in (damped, fire)]
    assert abs(s[0] - s[1]) < 0.1


def confine_fire(e, max_cycles):
    e.set_relaxation("fire")
    return protocol.confine(e, STRESS, max_speed=2.0, max_cycles=max_cycles)


def test_a_broken_mixing_or_time_step_does_not_reach_equilibrium():
    """The loose disks FIRE confines in N cycles (measured: 3,750). With the mixing
    turned away from the forces it takes longer (resets still stop the bodies; measured
    1.8 N); with no mixing and no reset (no dissipation at all), or a time step held at
    5 or 20 times the engine's (past the stability limit), the same confinement fails in
    3 N cycles with a clear error."""
    n = confine_fire(loose_disks(), 10**6)

    def broken(turn=None, dt=None):
        e = loose_disks()
        e.set_relaxation("fire")
        if turn is not None:
            e.fire.turn = turn
        if dt is not None:
            e.fire.dt[None] = e.fire.dt_min[None] = e.fire.dt_max[None] = dt * e.dt
        return protocol.confine(e, STRESS, max_speed=2.0, max_cycles=3 * n)

    @ti.func
    def against_the_forces(e: ti.template(), b, force, torque):
        m = e.fire.mix[None]
        e.v[b] = m[0] * e.v[b] - m[1] * force
        e.w[b] = m[0] * e.w[b] - m[2] * torque

    @ti.func
    def untouched(e: ti.template(), b, force, torque):
        pass

    assert broken(turn=against_the_forces) > 1.3 * n
    with pytest.raises(ConvergenceError, match="did not converge"):
        broken(turn=untouched)
    with pytest.raises(ConvergenceError, match="did not converge"):
        broken(dt=5.0)
    with pytest.raises(InstabilityError, match="unstable run"):
        broken(dt=20.0)


def test_fire_keeps_to_its_time_step_bounds_and_damping_comes_back():
    e = loose_disks()
    confine_fire(e, 10**6)
    dt = float(e.fire.dt[None])
    assert e.dt * 0.02 <= dt <= 2.0 * e.dt and math.isclose(float(e.par.dt[None]), dt, rel_tol=1e-12)
    assert e.fire.resets[None] > 0   # it did stop the bodies on the way
    e.set_relaxation("damped")
    assert e.par.dt[None] == e.dt and not e.relaxing


def test_no_load_is_not_uphill():
    """Grains that touch nothing have zero power: FIRE's time step grows to its cap and
    nothing is reset (a zero power counted as uphill would keep it at its floor while a
    periodic cell closes on grains out of contact)."""
    e = loose_disks()
    assert len(measure.pair_contacts(e)["a"]) == 0
    e.set_relaxation("fire")
    e.step(100)
    assert e.fire.resets[None] == 0
    assert math.isclose(float(e.fire.dt[None]), float(e.fire.dt_max[None]), rel_tol=1e-12)


def test_relaxation_and_its_time_step_are_checked_before_any_work():
    from taichi_dem.scene import SceneError
    with pytest.raises(SceneError, match="protocol.relaxation"):
        Scene.from_dict({"protocol": {"relaxation": "quench"}})
    with pytest.raises(SceneError, match="protocol.fire_dt_max"):
        Scene.from_dict({"protocol": {"fire_dt_max": 20.0}})
    with pytest.raises(SceneError, match="protocol.relaxation"):
        loose_disks(n=10).set_relaxation("quench")
