"""Grain contact table and sample description (REFERENCE section 5).

Member disk-disk contacts between the same two grains form one grain contact: its force
is the sum of the member forces, its contact point and normal the normal-force weighted
means of the members', its overlap the largest member overlap, `n_sub` the member count.
"""
import numpy as np

from . import interior, measure
from .outputs import write_csv, write_json

COLUMNS = ("a", "b", "cx", "cy", "nx", "ny", "theta", "theta_a", "theta_b",
           "lx", "ly", "l", "fn", "ft", "overlap", "n_sub")


def _wrap_half(angle):
    """Wrap into [-pi/2, pi/2)."""
    return (angle + np.pi / 2) % np.pi - np.pi / 2


def grain_contacts(e):
    """The grain contact table of engine `e` as a dict of arrays (columns of COLUMNS)."""
    pc = measure.pair_contacts(e)
    alpha = e.angle.to_numpy().astype(float)
    if len(pc["a"]) == 0:
        return {k: np.zeros(0) for k in COLUMNS}
    pairs, group = np.unique(np.stack([pc["a"], pc["b"]], axis=1), axis=0, return_inverse=True)
    group = group.ravel()
    m = len(pairs)
    force = np.zeros((m, 2))
    np.add.at(force, group, measure.contact_force_vectors(pc))
    weight = pc["fn"] + 1e-300
    wsum = np.bincount(group, weight, m)
    normal = np.stack([np.bincount(group, weight * pc["n"][:, d], m) for d in range(2)], axis=1)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    point = np.stack([np.bincount(group, weight * pc["c"][:, d], m) for d in range(2)], axis=1)
    point /= wsum[:, None]
    overlap = np.zeros(m)
    np.maximum.at(overlap, group, pc["overlap"])
    a, b = pairs[:, 0], pairs[:, 1]
    branch = measure.branch_vectors(e, a, b)
    theta = np.arctan2(normal[:, 1], normal[:, 0]) % (2 * np.pi)
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    return dict(a=a, b=b, cx=point[:, 0], cy=point[:, 1], nx=normal[:, 0], ny=normal[:, 1],
                theta=theta, theta_a=_wrap_half(alpha[a] - theta + np.pi / 2),
                theta_b=_wrap_half(alpha[b] - theta - np.pi / 2),
                lx=branch[:, 0], ly=branch[:, 1], l=np.linalg.norm(branch, axis=1),
                fn=np.sum(force * normal, axis=1), ft=np.sum(force * tangent, axis=1),
                overlap=overlap, n_sub=np.bincount(group, minlength=m))


def table_stress(table, volume):
    """sigma_ij = (1/V) sum f_i l_j (Pa, compression positive) from a grain contact table."""
    n = np.stack([table["nx"], table["ny"]], axis=1)
    t = np.stack([-n[:, 1], n[:, 0]], axis=1)
    f = table["fn"][:, None] * n + table["ft"][:, None] * t
    l = np.stack([table["lx"], table["ly"]], axis=1)
    return np.einsum("ci,cj->ij", f, l) / volume


def fabric(table, n_grains, volume):
    """Normal fabric (1/N_c) sum n n and branch fabric (1/V) sum l n (paper Eq. 11)."""
    n = np.stack([table["nx"], table["ny"]], axis=1)
    l = np.stack([table["lx"], table["ly"]], axis=1)
    count = max(len(n), 1)
    return dict(normal=np.einsum("ci,cj->ij", n, n) / count,
                branch=np.einsum("ci,cj->ij", l, n) / volume)


def sample_description(e, table, scene):
    """The sample JSON of REFERENCE section 5 for engine `e` and its contact table, and
    (an extension) `interior`: the same measures away from the walls (`interior.describe`)."""
    v = measure.volume(e)
    g = scene.grains
    return dict(volume=v, n_grains=e.nb, n_contacts=len(table["a"]), kn=e.material.kn,
                kt=e.material.kt, mu=e.material.mu, a2=g.a2, case=g.case, shape=g.shape,
                radius=g.radius, stress=table_stress(table, v),
                porosity=measure.porosity(e), coordination=2.0 * len(table["a"]) / e.nb,
                clump_disks=int(e.nd // e.nb) if e.clumped else 1,
                thickness=e.material.thickness, boundary=e.boundary,
                cell_tilt=measure.tilt(e),
                interior=interior.describe(e, table, interior.default_margin(scene, measure.box(e))))


def write_contact_table(path, e, scene):
    """Write the grain contact table CSV at `path` and its sample JSON beside it (.json)."""
    from pathlib import Path
    path = Path(path)
    table = grain_contacts(e)
    sample = sample_description(e, table, scene)
    write_csv(path, table, integer=("a", "b", "n_sub"))
    write_json(path.with_suffix(".json"), sample)
    return table, sample
