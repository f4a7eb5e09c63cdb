"""The preparation's servo phases as a scene sets them: the confinement (after the affine
pre-compaction, if asked for) and the closing across aligned grains, each under the
scene's relaxation (`protocol.relaxation`, `Engine.set_relaxation`).

Under FIRE the confinement's loose stage is the affine pre-compaction at
`fire_affine_speed` (servo walls sweeping a loose packing at speed align the grains
along them), and the closing across runs its walls at `fire_wall_speed` (a sweep across
the major axes keeps the alignment); docs/protocol_speed.md has the measurements."""
import math

from . import protocol


def closing_speed(p):
    """The closing walls' speed cap (m/s) under the scene's relaxation."""
    return p.fire_wall_speed if p.relaxation == "fire" else p.max_wall_speed


def affine_speed(p):
    """The confinement's affine pre-compaction speed (m/s, 0: none) under the relaxation."""
    return p.fire_affine_speed if p.relaxation == "fire" else p.affine_speed


def confine_phase(e, scene, phase, progress, start=None, on_chunk=None):
    """Affine pre-compaction (if the scene asks) then servo walls to equilibrium."""
    p = scene.protocol
    speed = p.speed if p.equilibrium == "speed" else None

    targets = dict(stress_error=p.stress_tolerance, criterion=speed or p.force_ratio)
    last = {}

    def report(cycles, err, value):
        last.update(stress_error=err, criterion=value)
        progress(phase, cycles, engine=e, targets=targets, **last)

    start = e.cycle if start is None else start
    e.set_relaxation(p.relaxation, p.fire_dt_max)
    if affine_speed(p) > 0:
        diameter = 2 * float(e.size.to_numpy().mean())
        n = protocol.compact_affinely(e, p.confinement, affine_speed(p) / diameter,
                                      max_cycles=p.max_cycles, start=start, on_chunk=on_chunk,
                                      progress=lambda c, bulk, poro: progress(
                                          f"{phase} (affine)", c, engine=e, targets=dict(bulk_stress=0.5),
                                          bulk_stress=bulk, porosity=poro))
        progress(f"{phase} (affine)", n, engine=e, final=True)
    n = protocol.confine(e, p.confinement, alpha=p.servo_alpha, max_speed=p.max_wall_speed,
                         approach_factor=p.approach_factor, tolerance=p.stress_tolerance, force_ratio=p.force_ratio,
                         speed=speed, max_cycles=p.max_cycles, progress=report,
                         start=start, on_chunk=on_chunk)
    progress(phase, n, engine=e, targets=targets, final=True, **last)
    return n


def closes_across(scene):
    """Whether the confinement starts by closing the walls across aligned grains."""
    g = scene.grains
    return scene.protocol.approach == "across" and g.shape != "disk" and g.case != 1


def close_across(e, scene, progress, start=None, on_chunk=None):
    """The walls across the grains' major axes (top and bottom for case 2, the sides for
    case 3) servo to the confinement while the other two stand still: the replaced
    grains close onto their flat sides first instead of being pressed tip to tip.
    Stops when those walls carry the confinement; returns the cycles run."""
    p = scene.protocol
    walls = protocol.across_walls(0.0 if scene.grains.case == 2 else math.pi / 2)
    e.set_relaxation(p.relaxation, p.fire_dt_max)
    return protocol.confine(e, p.confinement, alpha=p.servo_alpha, max_speed=closing_speed(p),
                            approach_factor=p.approach_factor, tolerance=p.stress_tolerance,
                            force_ratio=math.inf, max_cycles=p.max_cycles, walls=walls,
                            start=start, on_chunk=on_chunk,
                            progress=lambda c, err, value: progress("closing", c, stress_error=err))
