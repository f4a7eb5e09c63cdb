"""The scheduler: how cycles are launched, and when Python checks in between.

Each launch runs whole cycles (body update, Eq. 1 update, contact forces): where every
loop is serial (`backend.serial_cycles`), as many as come before the next rebuild or
health check (`serial_cycles`, a run-time loop), else `backend.cycles_per_launch` of them
where nothing needs Python in between, or one (`cycles`, unrolled). The gather of each
cycle's pair forces is done by the next cycle's body update and by
`Engine.finish_forces` at the end. Health is checked every HEALTH_EVERY cycles (launches
end there) and the shape's contact failures after every launch.
"""
import taichi as ti

from . import forces, stiffness
from .health import InstabilityError
from .integrate import COMPACTION_FLOOR, update_bodies

HEALTH_EVERY = 256


def step(e, n):
    """Advance `e` by `n` cycles; forces, torques and face sums are those of the final
    state."""
    end = e.cycle + n
    while e.cycle < end:
        launch(e, min(end - e.cycle, HEALTH_EVERY - e.cycle % HEALTH_EVERY))
        if e.cycle % HEALTH_EVERY == 0:
            e.check_health()
    e.finish_forces()


def launch(e, left):
    """One launch of at most `left` cycles; rebuilds if a disk needs it, or if the walls'
    affine compaction left the Verlet criterion below COMPACTION_FLOOR skins (a cell's
    follows its strain itself)."""
    affine = e.affine_rate != 0
    compaction = affine and not e.periodic
    every, k = e.numerics.update_every, e.backend.cycles_per_launch
    increment = e.affine_rate * e.dt_value   # a cycle's affine strain
    refresh = 0
    if e.backend.serial_cycles:
        out = serial_cycles(e, e.pairs, e.frictional, affine, e.relaxing, int(e._pending),
                            e.cycle, left, e._affine_shrink, increment, e.skin, e.reach)
        (done, refresh), stopped = divmod(out // 2, 2), out % 2
        if compaction:
            for _ in range(done):   # the kernel's own sums
                e._affine_shrink += increment
    else:
        if compaction:
            grown = e._affine_shrink > 0   # not right after a rebuild
            e._affine_shrink += increment
            if grown and e._verlet_half() < COMPACTION_FLOOR * e.skin:
                e.rebuild()
                e._affine_shrink = increment
            e.par.write(verlet_half=e._verlet_half())
        if affine or left < k or (e.with_scale and (e.cycle + k) // every != e.cycle // every):
            k = 1
        with_stiffness = e.with_scale and (e.cycle + 1) % every == 0
        out = cycles(e, e.pairs, e.frictional, e._pending, affine, with_stiffness, k, e.relaxing)
        done, stopped = divmod(out, 2)
    for _ in range(done):
        e.cycle += 1
        e.time += e.dt_value
    if stopped:   # the last body update needs a rebuild before its forces
        e._pending = False   # that update gathered the forces before it
        e.rebuild()
        if e.with_scale and e.cycle % every == 0:   # that cycle's Eq. 1 update
            stiffness.update(e, e.pairs)
        forces.forces(e, e.pairs, e.frictional, e.dt_value)
    if done:
        e._pending = True
    if refresh:   # before the next cycle: the compaction took the skin to its floor
        e.rebuild()
    failure = e.shape.failure(e)
    if failure:
        raise InstabilityError(f"unstable run at cycle {e.cycle}, cause: {failure}")


@ti.kernel
def cycles(e: ti.template(), pl: ti.template(), friction: ti.template(), gather: ti.template(),
           affine: ti.template(), with_stiffness: ti.template(), n: ti.template(),
           fire: ti.template()) -> ti.i32:
    """Up to `n` whole cycles in one launch (Taichi's CPU workers stay awake between its
    loops, and Python's launch cost is paid once): body update, the Eq. 1 stiffness
    update if `with_stiffness` (n = 1), contact forces. gather: the first body update
    must add the partner sides of the last forces. Stops after a body update that needs
    a rebuild, before its forces. fire: FIRE in place of damping (`fire.py`). Returns
    2 * (body updates done) + 1 if it stopped for a rebuild."""
    e.moved[None] = 0
    e.stop[None] = 0
    e.done[None] = 0
    for c in ti.static(range(n)):
        update_bodies(e, pl, affine, gather or c > 0, fire)
        if ti.static(with_stiffness):
            stiffness.apply(e, pl)
        forces.contact_forces(e, pl, friction, e.par.dt[None])
    return 2 * e.done[None] + e.stop[None]


@ti.kernel
def serial_cycles(e: ti.template(), pl: ti.template(), friction: ti.template(),
                  affine: ti.template(), fire: ti.template(), gather: ti.i32, first: ti.i32,
                  n: ti.i32, shrink: ti.f64, increment: ti.f64, skin: ti.f64,
                  reach: ti.f64) -> ti.i32:
    """`cycles` where every loop is serial: up to `n` cycles from cycle `first`, looped at
    run time (one copy of the cycle's code, any n), stopping after a body update that
    needs a rebuild or a contact the shape could not resolve (`failed`); the Eq. 1 update
    in the cycles that end on a multiple of `update_every`. gather (0/1): the first body
    update must add the partner sides of the last forces; fire: as `cycles`. The walls'
    affine compaction: `shrink`, the strain since the last rebuild, grows by `increment` a
    cycle and sets the Verlet criterion (`verlet_half`, skin and reach in m); before a
    cycle that would leave it below COMPACTION_FLOOR skins, the launch stops for a rebuild
    (not right after one). Returns 4 * (body updates done) + 2 if it stopped before a
    cycle for that rebuild + 1 if after a body update (`cycles`)."""
    e.moved[None] = 0
    e.stop[None] = 0
    e.done[None] = 0
    refresh = 0
    strain = shrink
    ti.loop_config(serialize=True)
    for c in range(n):
        if ti.static(affine and not e.periodic):
            grown = strain + increment
            if strain > 0 and 0.5 * (skin - grown * reach) < COMPACTION_FLOOR * skin:
                refresh = 1
                break
            strain = grown
            e.par.verlet_half[None] = 0.5 * (skin - strain * reach)
        update_bodies(e, pl, affine, gather or c > 0, fire)
        if ti.static(e.with_scale):
            if (first + c + 1) % ti.static(e.numerics.update_every) == 0:
                stiffness.apply(e, pl)
        forces.contact_forces(e, pl, friction, e.par.dt[None])
        if e.stop[None] != 0 or e.shape.failed():
            break
    return 4 * e.done[None] + 2 * refresh + e.stop[None]
