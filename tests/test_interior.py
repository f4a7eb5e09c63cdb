"""Interior measurements (taichi_dem.interior) against the box-wide ones and the walls."""
import numpy as np
import pytest

from taichi_dem import export, interior, measure
from helpers import compacted_disks


@pytest.fixture(scope="module")
def packing():
    e = compacted_disks(n=300, seed=3)
    return e, export.grain_contacts(e)


def test_zero_margin_is_the_whole_box(packing):
    """With no margin every grain is inside: the grain-centred stress average equals the
    branch-vector sum over the contacts, porosity and N/V are the box-wide values."""
    e, table = packing
    d = interior.describe(e, table, 0.0)
    v = measure.volume(e)
    np.testing.assert_allclose(d["stress"], export.table_stress(table, v), rtol=1e-10, atol=1e-6)
    # only the slivers of the disks pressed into the walls are cut off
    assert 0 <= d["porosity"] - measure.porosity(e) < 2e-4
    assert d["density"] == pytest.approx(len(table["a"]) / v, rel=1e-12)
    assert d["coordination"] == pytest.approx(2 * len(table["a"]) / e.nb, rel=1e-12)


def test_interior_stress_matches_the_walls(packing):
    """At equilibrium the mean stress of the interior carries the wall stress (within the
    sampling scatter of ~100 grains), and the wall layer is looser than the interior."""
    e, table = packing
    margin = 4e-3
    d = interior.describe(e, table, margin)
    walls = measure.wall_stress(e)
    s = np.array(d["stress"])
    assert 0.5 * np.trace(s) == pytest.approx(0.5 * (walls["xx"] + walls["yy"]), rel=0.08)
    assert abs(s[0, 1]) < 0.1 * np.trace(s)
    assert d["porosity"] < measure.porosity(e)
    assert d["n_grains"] < e.nb


def test_region_larger_than_the_box_is_refused():
    with pytest.raises(ValueError, match="margin"):
        interior.region((0.0, 1.0, 0.0, 0.2), 0.1)
