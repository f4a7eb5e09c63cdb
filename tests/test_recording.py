"""Videos of the run (taichi_dem.recording): frame count for the interval, frames that move,
the last frame against the saved final state (pixels), the ParaView series, the scene keys."""
import json

import numpy as np
import pytest

from taichi_dem.biaxial import run_biaxial
from taichi_dem.progress import Progress
from taichi_dem.recording import frame_due, phase_key
from taichi_dem.scene import Scene, SceneError

EVERY_STRAIN = 0.0005
WIDTH = 480


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("recorded")
    scene = Scene.from_dict({
        "grains": {"n": 30, "a2": 1.56},
        "protocol": {"small_strain": 0.001, "full_strain": 0.004, "seed": 1},
        "numerics": {"threads": 1},
        "video": {"phases": "full", "every_strain": EVERY_STRAIN, "width": WIDTH, "paraview": True}})
    run_biaxial(scene, out, progress=Progress(enabled=False), pictures=False)
    return out


def _frames(path):
    import imageio
    with imageio.get_reader(path) as reader:
        return [np.asarray(f) for f in reader]


def _expected_frames(strains, step):
    """The recorder's rule: the first call at or after each multiple of `step`, and the last."""
    frames, next_due = 0, 0.0
    for i, s in enumerate(strains):
        due, next_due = frame_due(s, next_due, step)
        if due or i == len(strains) - 1:
            frames += 1
    return frames


def test_video_has_the_frame_count_of_its_interval(run):
    curve = np.genfromtxt(run / "stress_strain.csv", delimiter=",", names=True)
    strains = curve["axial_strain"][1:]              # one progress call per row after the first
    expected = _expected_frames(strains, EVERY_STRAIN)
    assert expected >= 0.004 / EVERY_STRAIN          # about one frame per interval, and the last
    frames = _frames(run / "video" / "full.mp4")
    assert len(frames) == expected
    report = json.loads((run / "video" / "recording.json").read_text())["phases"]
    assert [p["phase"] for p in report] == ["full"] and report[0]["frames"] == expected
    assert report[0]["cycles"] > 0 and report[0]["frames_per_s"] > 0 and report[0]["slowdown"] >= 1
    assert not (run / "video" / "e2.mp4").exists()   # only the phases asked for


def test_consecutive_frames_differ_and_the_grains_move(run):
    from viz.compose import FrameLayout
    frames = _frames(run / "video" / "full.mp4")
    for a, b in zip(frames, frames[1:]):
        assert np.abs(a.astype(int) - b.astype(int)).mean() > 0.05
    col, row = FrameLayout((WIDTH, WIDTH // 2), panel="test").scene_offset
    scene = lambda f: f[row:row + WIDTH // 2, col:col + WIDTH].astype(int)   # noqa: E731
    assert np.abs(scene(frames[0]) - scene(frames[-1])).mean() > 0.5


def _match_fraction(frame, xy, r, colors, box):
    """Fraction of member disks showing their colour (within the codec's error) at the
    centre or half a radius from it (force chains cover some centres)."""
    from viz.compose import FrameLayout
    from viz.render import SnapshotRenderer
    col, row = FrameLayout((WIDTH, WIDTH // 2), panel="test").scene_offset
    best = np.full(len(xy), 255)
    with SnapshotRenderer((WIDTH, WIDTH // 2)) as renderer:
        renderer._fit(box)                        # the camera the recorder's frame had
        for dx, dy in ((0, 0), (0.5, 0), (-0.5, 0), (0, 0.5), (0, -0.5)):
            px = renderer.world_to_pixel(xy + np.column_stack([dx * r, dy * r]))
            c = np.clip(np.floor(px[:, 0]).astype(int) + col, 0, frame.shape[1] - 1)
            rr = np.clip(np.floor(px[:, 1]).astype(int) + row, 0, frame.shape[0] - 1)
            best = np.minimum(best, np.abs(frame[rr, c].astype(int) - colors.astype(int)).max(axis=1))
    return float(np.mean(best < 40))


def test_last_frame_shows_the_saved_final_state(run):
    from viz.render import orientation_colors
    last = _frames(run / "video" / "full.mp4")[-1]
    with np.load(run / "states" / "final.npz") as f:
        st = {k: f[k] for k in f.files}
    box, xy, r = tuple(st["box"]), st["disk_xy"], st["disk_r"]
    colors = orientation_colors(st["angle"])[st["disk_body"]]
    here = _match_fraction(last, xy, r, colors, box)
    # the same grains one grain diameter (2 R = 2 mm) to the right, or with each other's colours
    shifted = _match_fraction(last, xy + [2e-3, 0], r, colors, box)
    perm = np.random.default_rng(0).permutation(len(st["angle"]))
    swapped = _match_fraction(last, xy, r, orientation_colors(st["angle"][perm])[st["disk_body"]], box)
    assert here > 0.85
    assert shifted < here - 0.4 and swapped < here - 0.4


def test_paraview_series_of_the_same_frames(run):
    import pyvista as pv
    frames = len(_frames(run / "video" / "full.mp4"))
    reader = pv.get_reader(str(run / "video" / "paraview" / "full.pvd"))
    assert len(reader.time_values) == frames
    assert len(list((run / "video" / "paraview" / "full").glob("grains_*.vtp"))) == frames
    grains = pv.read(sorted((run / "video" / "paraview" / "full").glob("grains_*.vtp"))[-1])
    with np.load(run / "states" / "final.npz") as f:
        xy = f["disk_xy"]
    assert grains.n_points == len(xy)
    assert np.allclose(np.asarray(grains.points)[:, :2], xy, atol=1e-9)
    assert {"radius", "grain", "orientation"} <= set(grains.point_data.keys())


def test_frame_rule_and_phase_names():
    assert frame_due(0.0, 0.0, 10) == (True, 10)
    assert frame_due(9, 10, 10) == (False, 10)
    assert frame_due(25, 10, 10) == (True, 30)
    assert [phase_key(p) for p in ("compaction", "confinement (affine)", "E2 (y-loading)",
                                   "full (y-loading)", "y-loading", "closing")] == \
        ["compaction", "confinement", "e2", "full", None, None]


@pytest.mark.parametrize("video, words", [
    ({"phases": "e2,fulll"}, ["video.phases", "fulll", "compaction", "full"]),
    ({"every": -5}, ["video.every", "[0,"]),
    ({"format": "avi"}, ["video.format", "mp4", "gif"]),
    ({"width": 64}, ["video.width", "[320, 3840]"]),
    ({"paraview": "yes"}, ["video.paraview", "true or false"]),
])
def test_bad_video_keys_fail_with_their_name_and_range(video, words):
    with pytest.raises(SceneError) as err:
        Scene.from_dict({"video": video})
    for w in words:
        assert w in str(err.value)


def test_cli_refuses_a_bad_phase_before_any_work(capsys):
    from taichi_dem.cli import main
    assert main(["biaxial", "--out", "/nonexistent/never", "--video", "e3"]) == 2
    assert "video.phases" in capsys.readouterr().err
