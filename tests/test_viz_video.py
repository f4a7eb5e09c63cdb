"""VideoWriter: streamed MP4/GIF read back with imageio."""
import os

import numpy as np
import pytest

iio = pytest.importorskip("imageio.v3")

from viz.video import VideoWriter


def stripe_frame(i, w=150, h=100):
    f = np.full((h, w, 3), 255, dtype=np.uint8)
    f[:, 20 * i:20 * i + 20] = (255, 0, 0)
    return f


@pytest.mark.parametrize("ext", ["mp4", "gif"])
def test_frames_count_size_and_content(tmp_path, ext):
    path = tmp_path / f"run.{ext}"
    with VideoWriter(path, fps=10) as video:
        for i in range(7):
            video.append(stripe_frame(i))
            assert not path.exists()  # written under a temporary name until closed
    assert video.n_frames == 7 and video.frame_size == (160, 112)  # padded to multiples of 16
    frames = iio.imread(path)[..., :3]
    assert frames.shape == (7, 112, 160, 3)
    for i in (0, 3, 6):  # the red stripe moved with the frame index
        row = frames[i, 50].astype(int)
        red = (row[:, 0] > 180) & (row[:, 1] < 80)
        assert red[20 * i + 5:20 * i + 15].all() and red.sum() < 30
    assert os.listdir(tmp_path) == [path.name]


def test_float_frames_and_size_mismatch(tmp_path):
    path = tmp_path / "f.mp4"
    with pytest.raises(ValueError):
        with VideoWriter(path, fps=5) as video:
            video.append(np.zeros((64, 64, 3)))
            video.append(np.zeros((64, 80, 3)))
    assert os.listdir(tmp_path) == []  # failed block: no output, no temp file


def test_no_frames_writes_nothing(tmp_path):
    with VideoWriter(tmp_path / "empty.mp4") as video:
        pass
    assert video.close() is None and os.listdir(tmp_path) == []


def test_rendered_frames_to_video(tmp_path):
    pytest.importorskip("pyvista")
    from viz.render import SnapshotRenderer

    path = tmp_path / "disks.mp4"
    with SnapshotRenderer(size=(320, 160)) as r, VideoWriter(path, fps=8) as video:
        for k in range(4):
            video.append(r.frame(box=(0, 2, 0, 1), disk_xy=[[0.3 + 0.4 * k, 0.5]], disk_r=[0.15],
                                 plain_color=(0, 0, 255)))
    frames = iio.imread(path)
    assert frames.shape == (4, 160, 320, 3)
    # the blue disk moved right from frame to frame
    xs = [np.nonzero((f[..., 2].astype(int) - f[..., 0]) > 100)[1].mean() for f in frames]
    assert np.all(np.diff(xs) > 40)
