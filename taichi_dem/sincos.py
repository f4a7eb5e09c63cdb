"""sin and cos of a body's angle in one inline `ti.func`, for the loops that turn every
body every cycle (ellipse shape matrices, clump member placement).

Taichi's `ti.sin`, `ti.cos` on a CPU are two calls into libm per body (12 % of an
ellipse cycle at 2,000 grains). Here: the angle reduced by multiples of pi/2 (Cody-Waite,
pi/2 in two parts), then fdlibm's minimax polynomials of sin and cos on [-pi/4, pi/4],
swapped and signed by quadrant. In float64; angles in rad. Measured against NumPy
(tests/test_sincos.py): 4e-16 for |angle| < 10 rad; at 1e4 rad 1e-12, as Taichi's fast
math merges the two parts of the reduction.
"""
import taichi as ti

_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_HI = 1.57079632673412561417e+00   # the first 33 bits of pi/2
_PIO2_LO = 6.07710050650619224932e-11   # pi/2 - _PIO2_HI
_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
      2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
      -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)


@ti.func
def _poly(z, c: ti.template()):
    p = ti.cast(c[5], ti.f64)
    for k in ti.static(range(4, -1, -1)):
        p = c[k] + z * p
    return p


@ti.func
def sincos(angle):
    """(sin, cos) of `angle` (rad), float64."""
    a = ti.cast(angle, ti.f64)
    k = ti.round(a * _TWO_OVER_PI)
    r = (a - k * _PIO2_HI) - k * _PIO2_LO
    z = r * r
    s = r + r * z * _poly(z, _S)
    c = 1.0 - 0.5 * z + z * z * _poly(z, _C)
    q = ti.cast(k, ti.i64) & 3
    sin_a, cos_a = s, c
    if q == 1:
        sin_a, cos_a = c, -s
    elif q == 2:
        sin_a, cos_a = -s, -c
    elif q == 3:
        sin_a, cos_a = -c, s
    return sin_a, cos_a
