"""Offscreen snapshots: checked by pixel statistics, not by eye."""
import os
import time

import numpy as np
import pytest

pytest.importorskip("pyvista")

from viz.render import SnapshotRenderer, orientation_colors, render_frame, render_snapshot, scalar_colors

W, H = 800, 400
BOX = (0.0, 2.0, 0.0, 1.0)
WHITE = np.array([255, 255, 255], dtype=np.uint8)


@pytest.fixture(scope="module")
def renderer():
    with SnapshotRenderer(size=(W, H)) as r:
        yield r


def non_background(img):
    return np.any(img != WHITE, axis=-1)


def random_packing(n_try, r, region, seed=0):
    """Random sequential addition of equal disks, all fully inside ``region``."""
    rng = np.random.default_rng(seed)
    x0, x1, y0, y1 = region
    pts = []
    for _ in range(n_try):
        p = rng.uniform([x0 + r, y0 + r], [x1 - r, y1 - r])
        if not pts or np.min(np.hypot(*(np.array(pts) - p).T)) > 2 * r:
            pts.append(p)
    return np.array(pts)


def test_image_shape_and_camera_fit(renderer):
    img = renderer.frame(box=BOX, disk_xy=[[1.0, 0.5]], disk_r=[0.1], plain_color=(255, 0, 0))
    assert img.shape == (H, W, 3) and img.dtype == np.uint8
    red = np.all(img == [255, 0, 0], axis=-1)
    rows, cols = np.nonzero(red)
    # centred where world_to_pixel says, and round (aspect preserved)
    c = renderer.world_to_pixel([[1.0, 0.5]])[0]
    assert abs(cols.mean() + 0.5 - c[0]) < 1.0 and abs(rows.mean() + 0.5 - c[1]) < 1.0
    s = renderer.pixels_per_unit
    assert abs((cols.max() - cols.min() + 1) - 0.2 * s) <= 2
    assert abs((rows.max() - rows.min() + 1) - 0.2 * s) <= 2
    # the box fills the image up to the margin, with its 2:1 shape
    lo = renderer.world_to_pixel([[BOX[0], BOX[2]]])[0]
    hi = renderer.world_to_pixel([[BOX[1], BOX[3]]])[0]
    assert 0 < lo[0] < 0.05 * W and 0.95 * W < hi[0] < W
    assert (hi[0] - lo[0]) == pytest.approx(2 * (lo[1] - hi[1]))


def test_solid_fraction_by_pixels(renderer):
    r = 0.03
    xy = random_packing(1500, r, (0.05, 1.95, 0.05, 0.95), seed=1)
    img = renderer.frame(box=BOX, disk_xy=xy, disk_r=np.full(len(xy), r))
    # pixel window strictly inside the walls; every disk lies inside it
    (c0, r1), (c1, r0) = renderer.world_to_pixel([[0.04, 0.04], [1.96, 0.96]])
    c0, c1, r0, r1 = int(np.ceil(c0)), int(np.floor(c1)), int(np.ceil(r0)), int(np.floor(r1))
    window = non_background(img)[r0:r1, c0:c1]
    s = renderer.pixels_per_unit
    area_window = window.size / s**2
    expected = len(xy) * np.pi * r**2 / area_window
    measured = window.mean()
    assert expected > 0.3
    assert measured == pytest.approx(expected, rel=0.03)
    # nothing but walls outside the box
    (bx0, by1), (bx1, by0) = renderer.world_to_pixel([[BOX[0], BOX[2]], [BOX[1], BOX[3]]])
    outside = non_background(img).copy()
    outside[int(by0) - 3:int(by1) + 4, int(bx0) - 3:int(bx1) + 4] = False
    assert not outside.any()


def test_walls_drawn_and_optional(renderer):
    with_walls = renderer.frame(box=BOX, wall_color=(0, 0, 255), wall_width=3)
    without = renderer.frame(box=BOX, show_walls=False)
    assert not non_background(without).any()
    (x0, y0), = renderer.world_to_pixel([[BOX[0], 0.5]])
    strip = with_walls[int(y0), int(x0) - 3:int(x0) + 4]
    assert np.any(np.all(strip == [0, 0, 255], axis=-1))


def test_force_chain_changes_only_along_segments(renderer):
    xy = np.array([[0.5, 0.5], [1.5, 0.5], [1.0, 0.2], [1.0, 0.8]])
    rad = np.full(4, 0.05)
    plain = renderer.frame(box=BOX, disk_xy=xy, disk_r=rad)
    contacts = {"centre_a": xy[[0, 2]], "centre_b": xy[[1, 3]], "fn": np.array([2.0, 1.0])}
    chains = renderer.frame(box=BOX, disk_xy=xy, disk_r=rad, contacts=contacts,
                            chain_width=0.08, chain_color=(255, 0, 0))
    changed = np.any(plain != chains, axis=-1)
    s = renderer.pixels_per_unit
    # pixels along both segments changed to the chain colour
    for a, b in ((xy[0], xy[1]), (xy[2], xy[3])):
        for t in np.linspace(0.15, 0.85, 15):
            c, rr = renderer.world_to_pixel([a + t * (b - a)])[0]
            assert np.array_equal(chains[int(rr), int(c)], [255, 0, 0])
    # pixels farther than the half width (+2 px) from both segments are untouched
    rows, cols = np.mgrid[0:H, 0:W] + 0.5
    half = (0.04 * s, 0.02 * s)
    far = np.ones((H, W), dtype=bool)
    for (a, b), hw in zip(((xy[0], xy[1]), (xy[2], xy[3])), half):
        pa, pb = renderer.world_to_pixel([a, b])
        d = pb - pa
        t = np.clip(((cols - pa[0]) * d[0] + (rows - pa[1]) * d[1]) / (d @ d), 0, 1)
        dist = np.hypot(cols - pa[0] - t * d[0], rows - pa[1] - t * d[1])
        far &= dist > hw + 2
    assert changed.any() and not changed[far].any()
    # width proportional to fn: the strong horizontal band is twice the weak vertical one
    wide = changed[:, int(renderer.world_to_pixel([[0.75, 0.5]])[0, 0])].sum()
    narrow = changed[int(renderer.world_to_pixel([[1.0, 0.35]])[0, 1]), :].sum()
    assert wide == pytest.approx(0.08 * s, abs=2)
    assert wide / narrow == pytest.approx(2.0, rel=0.15)


def test_chain_threshold_and_zero_forces(renderer):
    xy = np.array([[0.5, 0.5], [1.5, 0.5]])
    base = renderer.frame(box=BOX)
    img = renderer.frame(box=BOX, contacts=(xy[:1], xy[1:], [0.0]))
    assert np.array_equal(base, img)  # fn = 0 draws nothing


def test_orientation_colours(renderer):
    angles = np.array([0.0, np.pi / 2, np.pi, np.pi / 4])
    cols = orientation_colors(angles)
    assert np.array_equal(cols[0], cols[2])  # modulo pi
    assert not np.array_equal(cols[0], cols[1]) and not np.array_equal(cols[1], cols[3])
    # two-disk grains coloured per grain through disk_grain: pixels carry exactly those colours
    xy = np.array([[0.4, 0.5], [0.5, 0.5], [1.4, 0.5], [1.5, 0.5]])
    img = renderer.frame(box=BOX, disk_xy=xy, disk_r=np.full(4, 0.06), disk_grain=[0, 0, 1, 1],
                         orientation=angles[[0, 1]], show_walls=False)
    px = renderer.world_to_pixel(xy).astype(int)
    got = img[px[:, 1], px[:, 0]]
    assert np.array_equal(got[0], cols[0]) and np.array_equal(got[1], cols[0])
    assert np.array_equal(got[2], cols[1]) and np.array_equal(got[3], cols[1])


def test_scalar_field_and_rgb(renderer):
    xy = np.array([[0.5, 0.5], [1.5, 0.5]])
    img = renderer.frame(box=BOX, disk_xy=xy, disk_r=[0.1, 0.1], color=[0.0, 1.0], cmap="viridis")
    px = renderer.world_to_pixel(xy).astype(int)
    expect = scalar_colors([0.0, 1.0], "viridis")
    assert np.array_equal(img[px[:, 1], px[:, 0]], expect)
    img = renderer.frame(box=BOX, disk_xy=xy, disk_r=[0.1, 0.1], colors=[[1.0, 0, 0], [0, 1.0, 0]])
    assert np.array_equal(img[px[:, 1], px[:, 0]], [[255, 0, 0], [0, 255, 0]])
    with pytest.raises(ValueError):
        renderer.frame(box=BOX, disk_xy=xy, disk_r=[0.1, 0.1], color=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError):
        renderer.frame(box=BOX, disk_xy=xy, disk_r=[0.1, 0.1], color=[1, 2], orientation=[0, 1])


def test_ellipses_filled_and_outline(renderer):
    s = renderer.pixels_per_unit
    ell = {"centre": [[0.6, 0.5], [1.4, 0.5]], "A": [0.3, 0.3], "B": [0.1, 0.1], "angle": [0.0, np.pi / 2]}
    img = renderer.frame(box=BOX, ellipses=ell, ellipse_style="filled", colors=[[255, 0, 0], [0, 0, 255]],
                         show_walls=False)
    for k, rgb in enumerate(([255, 0, 0], [0, 0, 255])):
        rows, cols = np.nonzero(np.all(img == rgb, axis=-1))
        wx, wy = cols.max() - cols.min() + 1, rows.max() - rows.min() + 1
        major, minor = (wx, wy) if k == 0 else (wy, wx)
        assert major == pytest.approx(0.6 * s, abs=3) and minor == pytest.approx(0.2 * s, abs=3)
        assert len(rows) / s**2 == pytest.approx(np.pi * 0.3 * 0.1, rel=0.03)
    img = renderer.frame(box=BOX, ellipses=ell, ellipse_color=(0, 0, 0), show_walls=False)
    dark = np.all(img == 0, axis=-1)
    c = renderer.world_to_pixel([[0.6, 0.5], [0.9, 0.5]]).astype(int)
    assert not dark[c[0, 1], c[0, 0]]  # inside is not filled
    assert dark[c[1, 1], c[1, 0] - 2:c[1, 0] + 2].any()  # the outline at the major-axis tip


def test_render_snapshot_png(tmp_path):
    import imageio.v3 as iio

    path = render_snapshot(tmp_path / "snap.png", box=BOX, disk_xy=[[1.0, 0.5]], disk_r=[0.2],
                           size=(320, 176), title="t = 0")
    img = iio.imread(path)
    assert img.shape[:2] == (176, 320)
    assert non_background(img[..., :3]).mean() > 0.05
    assert os.listdir(tmp_path) == ["snap.png"]  # no temp file left
    frame = render_frame(box=BOX, disk_xy=[[1.0, 0.5]], disk_r=[0.2], size=(320, 176))
    assert frame.shape == (176, 320, 3)


def test_large_scene_renders_fast():
    from viz.bench_render import synthetic_clumps

    sc = synthetic_clumps(2000, 32)
    assert len(sc["disk_r"]) == 64000
    with SnapshotRenderer(size=(1600, 800)) as r:
        t = time.perf_counter()
        img = r.frame(box=sc["box"], disk_xy=sc["disk_xy"], disk_r=sc["disk_r"], disk_grain=sc["disk_grain"],
                      orientation=sc["angle"], ellipses=sc["ellipses"], contacts=sc["contacts"])
        dt = time.perf_counter() - t
    assert dt < 10.0
    assert non_background(img).mean() > 0.4
