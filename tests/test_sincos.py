"""The inline sin and cos of body angles (`taichi_dem/sincos.py`) against NumPy's libm."""
import numpy as np
import taichi as ti

from taichi_dem import runtime
from taichi_dem.sincos import sincos


@ti.kernel
def _sincos(angle: ti.types.ndarray(), out: ti.types.ndarray()):
    for k in range(angle.shape[0]):
        out[k, 0], out[k, 1] = sincos(angle[k])


def test_sincos_matches_libm_to_round_off_over_every_quadrant():
    runtime.init("cpu", "float64")
    rng = np.random.default_rng(2)
    quadrants = np.arange(-8, 9) * np.pi / 2   # the reduction's edges, both sides
    angle = np.concatenate([rng.uniform(-10, 10, 100_000), quadrants,
                            np.nextafter(quadrants, 10), np.nextafter(quadrants, -10),
                            rng.uniform(-1e-8, 1e-8, 1000), [0.0]])
    out = np.zeros((len(angle), 2))
    _sincos(angle, out)
    assert np.abs(out[:, 0] - np.sin(angle)).max() < 1e-15
    assert np.abs(out[:, 1] - np.cos(angle)).max() < 1e-15
    assert np.abs(out[:, 0] ** 2 + out[:, 1] ** 2 - 1).max() < 1e-15
    # tiny angles: sin a = a to the last bit's order
    small = np.abs(angle) < 1e-8
    assert np.abs(out[small, 0] - angle[small]).max() <= 1e-24
    far = rng.uniform(-1e4, 1e4, 10_000)   # the reduction loses digits: ~1e-16 |angle|
    out = np.zeros((len(far), 2))
    _sincos(far, out)
    assert np.abs(out[:, 0] - np.sin(far)).max() < 1e-11
