"""The paper's Fig. 3 validation: two clumps pressed together, force against overlap.

Both clumps are made kinematic by a huge density: clump a rests, clump b approaches it
along x at a constant speed, so the overlap grows by the same amount every cycle and the
contact force is read without any dynamics. With the stiffness update of paper Eq. 1
applied every cycle the grain contact behaves as one spring of stiffness kN.
"""
import numpy as np

from .assembly import Assembly
from .clump_shape import make_clump
from .engine import Engine
from . import measure
from .scene import Material, Numerics

HEAVY_DENSITY = 1e21  # kg/m^3: contact forces change no velocity measurably


def press_clumps(a2=1.0, n_disks=12, update_every=1, max_overlap=0.1, cycles=4000,
                 radius=1e-3, kn=1.5e7, turn=0.0, sample_every=1, precision="float64"):
    """Press two clumps together; return dict of arrays cycle, overlap (m), force (N), n_sub.

    overlap: grain overlap 2 a R - centre distance; force: normal force on clump b;
    n_sub: number of member disk-disk contacts; max_overlap in units of R.
    turn: rotation of clump b about its centre (rad), so members meet off-centre.
    """
    shape = make_clump(a2, n_disks, radius)
    reach = shape.bounding_radius
    speed_dt = max_overlap * radius / cycles          # approach per cycle, m
    a = Assembly.clumps(x=[[0.0, 0.0], [2 * reach, 0.0]], angle=[0.0, turn], shapes=[shape],
                        shape_index=[0, 0], density=HEAVY_DENSITY)
    dt = 1e-3
    a.v[1] = (-speed_dt / dt, 0.0)
    box = (-4 * reach, 6 * reach, -3 * reach, 3 * reach)
    e = Engine(a, box, Material(kn=kn, kt=kn / 1.5, mu=0.0),
               Numerics(dt=dt, damping=0.0, update_every=update_every, precision=precision))
    cycle, overlap, force, n_sub = [], [], [], []
    for _ in range(cycles // sample_every):
        e.step(sample_every)
        cycle.append(e.cycle)
        x = e.x.to_numpy()
        d = x[1] - x[0]
        dist = np.linalg.norm(d)
        overlap.append(2 * reach - dist)
        force.append(float(e.f.to_numpy()[1] @ d / dist))
        n_sub.append(len(measure.pair_contacts(e)["i"]))
    return dict(cycle=np.array(cycle), overlap=np.array(overlap), force=np.array(force),
                n_sub=np.array(n_sub))
