"""Protocols: plain Python that drives the engine through the paper's phases.

Each phase runs in chunks of cycles and checks its stopping criterion between chunks;
a phase that does not converge within its cycle limit raises with what it reached.
"""
import numpy as np

from . import measure
from .engine import LEFT, RIGHT, BOTTOM, TOP, WALL_NAMES


class ConvergenceError(RuntimeError):
    """A phase did not reach its criterion within its cycle limit."""


ALL_WALLS = (LEFT, RIGHT, BOTTOM, TOP)


def stress_error(engine, target, walls=ALL_WALLS):
    """Largest relative error |sigma_wall - target| / target over `walls`."""
    s = measure.wall_stress(engine)
    return max(abs(s[WALL_NAMES[w]] - target) for w in walls) / target


def compact_affinely(engine, stress, rate, *, handover=0.5, max_cycles=1_000_000, chunk=100,
                     progress=None, start=None, on_chunk=None):
    """Shrink the box and the grain centres together (affine field, `rate` 1/s) until
    the mean stress of the grain-grain contacts reaches `handover` x `stress` (Pa).
    Returns the cycles run; 0 if the packing is that dense already (a resumed run
    passes straight through). The servo walls then finish the confinement.

    A loose packing (clumps just placed inside their disks: solid fraction 0.84 / a2)
    compacts everywhere at once instead of being swept up by walls at their capped
    speed. The bulk stress, not the wall stress, decides: right after the replacement
    the walls carry a few clump tips that were pressed against them. Compacting too fast
    jams the packing loose (a quench) and leaves the walls a long creep; see
    docs/protocol_speed.md for the measured trade.
    """
    start = engine.cycle if start is None else start
    begun = engine.cycle
    engine.set_affine_compaction(rate)
    try:
        while True:
            bulk = 0.5 * np.trace(measure.contact_stress(engine, include_walls=False)) / stress
            if bulk >= handover:
                return engine.cycle - begun
            if engine.cycle - start >= max_cycles:
                raise ConvergenceError(f"affine compaction did not reach {handover * stress:.3g} Pa "
                                       f"in {max_cycles} cycles; raise protocol.max_cycles")
            engine.step(chunk)
            if progress is not None:
                progress(engine.cycle - start, bulk, measure.porosity(engine))
            if on_chunk is not None:
                on_chunk(start)
    finally:
        engine.set_affine_compaction(0.0)


def across_walls(alignment):
    """The walls that close across the major axes of grains aligned at `alignment`
    (0: horizontal grains, the top and bottom walls; pi/2: vertical, the side walls)."""
    return (BOTTOM, TOP) if abs(np.cos(alignment)) > abs(np.sin(alignment)) else (LEFT, RIGHT)


def confine(engine, stress, *, alpha=0.5, max_speed=0.05, approach_factor=1.0, tolerance=0.01,
            force_ratio=1e-4, speed=None, max_cycles=1_000_000, chunk=250, progress=None,
            start=None, on_chunk=None, walls=ALL_WALLS):
    """Servo `walls` (default all four) to `stress` (Pa) until equilibrium; the others
    stand still.

    Equilibrium: every servo wall within `tolerance` of the target and the unbalanced
    force ratio below `force_ratio` (or, if `speed` is given, every body slower than
    `speed` m/s; `force_ratio=math.inf` asks for the stress alone). Returns the number
    of cycles run. `start`: the cycle the phase began at (to resume it);
    `on_chunk(start)` is called after every unconverged chunk (checkpoints).
    """
    for wall in ALL_WALLS:
        if wall in walls:
            engine.set_wall_servo(wall, stress, alpha=alpha, max_speed=max_speed,
                                  approach_factor=approach_factor)
        else:
            engine.set_wall_velocity(wall, 0.0)
    start = engine.cycle if start is None else start
    while engine.cycle - start < max_cycles:
        engine.step(chunk)
        err = stress_error(engine, stress, walls)
        if speed is None:
            still = measure.unbalanced_force_ratio(engine)
            done = still < force_ratio
        else:
            still = measure.max_speed(engine)
            done = still < speed
        if progress is not None:
            progress(engine.cycle - start, err, still)
        if err < tolerance and done:
            return engine.cycle - start
        if on_chunk is not None:
            on_chunk(start)
    raise ConvergenceError(f"confinement to {stress:.3g} Pa did not converge in {max_cycles} "
                           f"cycles: stress error {err:.3g}, criterion value {still:.3g}; raise "
                           f"protocol.max_cycles or loosen the tolerance")
