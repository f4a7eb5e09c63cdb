"""ParaView output read back with pyvista."""
import numpy as np
import pytest

pv = pytest.importorskip("pyvista")

from viz.vtkio import PvdSeries, write_vtp_contacts, write_vtp_particles


def test_particles_roundtrip(tmp_path):
    rng = np.random.default_rng(0)
    xy, r = rng.random((57, 2)), rng.uniform(0.01, 0.02, 57)
    grain = np.arange(57) // 3
    vel = rng.normal(size=(57, 2))
    path = write_vtp_particles(tmp_path / "p.vtp", xy, r, time=1.5, grain=grain, velocity=vel,
                               contact=np.arange(57) % 2 == 0, f32=r.astype(np.float32))
    m = pv.read(path)
    assert m.n_points == 57 and m.n_verts == 57 and m.n_cells == 57
    assert np.allclose(m.points[:, :2], xy) and np.all(m.points[:, 2] == 0)
    assert np.allclose(m.point_data["radius"], r)
    assert np.array_equal(m.point_data["grain"], grain)
    assert m.point_data["velocity"].shape == (57, 3)
    assert np.allclose(m.point_data["velocity"][:, :2], vel)
    assert m.point_data["f32"].dtype == np.float32
    assert np.isclose(m.field_data["TimeValue"][0], 1.5)
    with pytest.raises(ValueError):
        write_vtp_particles(tmp_path / "bad.vtp", xy, r, grain=grain[:5])


def test_contacts_roundtrip(tmp_path):
    rng = np.random.default_rng(1)
    a, b, fn = rng.random((11, 2)), rng.random((11, 2)), rng.random(11)
    m = pv.read(write_vtp_contacts(tmp_path / "c.vtp", a, b, fn=fn, n_sub=np.arange(11)))
    assert m.n_points == 22 and m.n_lines == 11 and m.n_cells == 11
    assert np.allclose(m.cell_data["fn"], fn)
    assert np.array_equal(m.cell_data["n_sub"], np.arange(11))
    lines = m.lines.reshape(-1, 3)
    assert np.all(lines[:, 0] == 2)
    assert np.allclose(m.points[lines[:, 1], :2], a) and np.allclose(m.points[lines[:, 2], :2], b)
    empty = pv.read(write_vtp_contacts(tmp_path / "e.vtp", np.zeros((0, 2)), np.zeros((0, 2)), fn=[]))
    assert empty.n_cells == 0


def test_pvd_series(tmp_path):
    series = PvdSeries(tmp_path / "run.pvd")
    for k in range(3):
        n = 10 + k
        p = write_vtp_particles(tmp_path / "vtp" / f"p_{k:04d}.vtp", np.random.rand(n, 2), np.full(n, 0.1))
        series.append(0.5 * k, p)
        reader = pv.get_reader(tmp_path / "run.pvd")  # valid after every append
        assert reader.number_time_points == k + 1
    assert reader.time_values == [0.0, 0.5, 1.0]
    reader.set_active_time_value(1.0)
    block = reader.read()
    assert block[0].n_points == 12
    assert "vtp/p_0002.vtp" in (tmp_path / "run.pvd").read_text()  # relative paths
    assert sorted(x.name for x in tmp_path.iterdir()) == ["run.pvd", "vtp"]
    resumed = PvdSeries(tmp_path / "run.pvd", resume=True)
    assert len(resumed) == 3 and resumed.entries[-1][0] == 1.0
    assert len(PvdSeries(tmp_path / "run.pvd")) == 0
