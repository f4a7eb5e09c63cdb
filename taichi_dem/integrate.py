"""Time integration: the central-difference (leapfrog) scheme of PFC. Velocities live at
half steps, `v += dt * (F + F_damp) / m; x += dt * v`, then contact forces at the new
positions. Local non-viscous damping `F_damp = -alpha |F| sign(v)` acts per degree of
freedom. The boundary adds its motion (the walls' affine compaction, the periodic cell's
affine field) and moves itself; the bodies place their members; each member's Verlet
test flags a rebuild.

The walls' affine compaction rebuilds before the Verlet criterion (`verlet_half`) would
fall below COMPACTION_FLOOR skins.
"""
import math

import numpy as np
import taichi as ti

from .faces import LEFT, RIGHT, BOTTOM, TOP

COMPACTION_FLOOR = 0.25


def critical_time_step(assembly, material):
    """sqrt(m / k) for the lightest body and the stiffest contact (translation and rotation), s."""
    k = max(material.kn, material.wall_kn)
    dt = math.sqrt(assembly.mass.min() / k)
    if assembly.semi_axes is not None:   # a normal force at the tip of the major axis
        A = assembly.semi_axes[:, 0]
        dt = min(dt, float(np.sqrt(assembly.inertia / (k * A**2)).min()))
    if assembly.clumped:
        b = assembly.disk_body
        arm = np.hypot(*assembly.disk_offset.T) + assembly.disk_radius
        reach = np.zeros(assembly.n_bodies)
        np.maximum.at(reach, b, arm)
        dt = min(dt, float(np.sqrt(assembly.inertia / (k * reach**2)).min()))
    return dt


def verlet_half(skin, shrink, reach):
    """Displacement (m) since the last rebuild that triggers the next one: half the skin,
    less what the affine compaction has taken from it (pairs up to `reach` apart came
    closer by shrink * distance; shrink counts the cycle about to run)."""
    return 0.5 * (skin - shrink * reach)


@ti.func
def update_bodies(e: ti.template(), pl: ti.template(), affine: ti.template(), gather,
                  fire: ti.template()):
    """Leapfrog update of bodies and boundary, unless `stop` is set; counts itself in
    `done` and sets `stop` if a disk moved far enough since the last rebuild (half the
    skin, less the affine shrink) to need one. gather: the body forces still lack their
    partner sides: add them first (a Python bool or a run-time value). Clumps place
    their members and check their displacement in the same body loop. fire: FIRE's
    mixing and time step (`fire.py`) in place of local damping."""
    p = e.par
    if ti.static(fire):
        e.fire.loads(e, pl, gather)
        e.fire.adapt(e, not affine)
    dt = p.dt[None]
    alpha = p.damping[None]
    rate = p.affine_rate[None]
    half = p.verlet_half[None]
    centre = 0.5 * ti.Vector([e.domain.pos[LEFT] + e.domain.pos[RIGHT], e.domain.pos[BOTTOM] + e.domain.pos[TOP]])
    field, home_map, half = e.domain.begin_cycle(e, affine, dt, rate, centre, half)
    ti.loop_config(serialize=e.backend.serial_light)
    for b in range(e.nb):
        if e.stop[None] == 0:
            force = e.f[b]
            torque = e.torque[b]
            if ti.static(fire):
                e.fire.turn(e, b, force, torque)
            elif gather:
                load = e.bodies.body_load(e, pl, b)
                force = ti.Vector([load[0], load[1]])
                torque = load[2]
            if ti.static(e.damped and not fire):
                for d in ti.static(range(2)):
                    force[d] -= alpha * ti.abs(force[d]) * e._sign(e.v[b][d])
                torque -= alpha * ti.abs(torque) * e._sign(e.w[b])
            e.v[b] += dt * force / e.mass[b]
            e.domain.move(e, b, affine, dt, rate, centre, field)
            e.w[b] += dt * torque / e.inertia[b]
            e.angle[b] += dt * e.w[b]
            e.bodies.turned(e, pl, b, affine, rate, centre, half, home_map)
    e.domain.end_cycle(e, affine, dt, rate, centre)
    if e.stop[None] == 0:
        e.done[None] += 1
        e.stop[None] = e.moved[None]
