"""Ellipse geometry against independent computations (sampled boundary, quadrature)."""
import numpy as np
import pytest
from scipy.integrate import quad

from homogenize import geometry as geo

R = 1e-3


def boundary(a2, alpha, m=400_000):
    """Densely sampled ellipse boundary rotated by alpha, centred at the origin."""
    A, B = geo.semi_axes(a2, R)
    t = np.linspace(0.0, 2 * np.pi, m, endpoint=False)
    x, y = A * np.cos(t), B * np.sin(t)
    c, s = np.cos(alpha), np.sin(alpha)
    return np.stack((c * x - s * y, s * x + c * y), -1)


@pytest.mark.parametrize("a2", [1.0, 1.56, 3.0])
def test_contact_vectors_are_support_points_of_the_rotated_ellipses(a2):
    """theta_a from the definition alpha - theta + pi/2; the contact point is where x.n is largest."""
    rng = np.random.default_rng(3)
    for _ in range(8):
        theta, alpha_a, alpha_b = rng.uniform(0, 2 * np.pi, 3)
        n = np.array([np.cos(theta), np.sin(theta)])
        theta_a = geo.orientation_to_contact_plane(alpha_a, theta)
        theta_b = geo.orientation_to_contact_plane(alpha_b, theta + np.pi)
        l_ac, l_bc = geo.contact_vectors(theta, theta_a, theta_b, a2, R)
        pa, pb = boundary(a2, alpha_a), boundary(a2, alpha_b)
        np.testing.assert_allclose(l_ac, pa[np.argmax(pa @ n)], atol=2e-4 * R)
        np.testing.assert_allclose(l_bc, pb[np.argmax(pb @ -n)], atol=2e-4 * R)
        l = geo.branch_vector(theta, theta_a, theta_b, a2, R)
        np.testing.assert_allclose(l, l_ac - l_bc, atol=1e-15)


def test_angle_ranges_and_flat_side():
    x = np.linspace(-20, 20, 10001)
    assert np.all((geo.wrap_half(x) >= -np.pi / 2) & (geo.wrap_half(x) < np.pi / 2))
    assert np.all((geo.wrap_full(x) >= 0) & (geo.wrap_full(x) < 2 * np.pi))
    # theta_a = 0: the major axis lies along the contact plane, the contact is on the flat side
    A, B = geo.semi_axes(3.0, R)
    l_ac, _ = geo.contact_vectors(0.7, 0.0, 0.0, 3.0, R)
    np.testing.assert_allclose(l_ac, B * np.array([np.cos(0.7), np.sin(0.7)]), atol=1e-16)
    l_ac, _ = geo.contact_vectors(0.7, -np.pi / 2, 0.0, 3.0, R)
    np.testing.assert_allclose(np.hypot(*l_ac), A, rtol=1e-14)


def test_branch_vector_disks_bounds_and_swap_symmetry():
    rng = np.random.default_rng(4)
    th = rng.uniform(0, 2 * np.pi, 1000)
    ta, tb = rng.uniform(-np.pi / 2, np.pi / 2, (2, 1000))
    l = geo.branch_vector(th, ta, tb, 1.0, R)
    np.testing.assert_allclose(l, 2 * R * np.stack((np.cos(th), np.sin(th)), -1), atol=1e-15)
    lo, hi = geo.branch_length_range(3.0, R)
    l = geo.branch_vector(th, ta, tb, 3.0, R)
    n = np.stack((np.cos(th), np.sin(th)), -1)
    assert np.all(np.sum(l * n, -1) >= lo * (1 - 1e-12))
    assert np.all(np.hypot(l[:, 0], l[:, 1]) <= hi * (1 + 1e-12))
    # seen from b: normal theta + pi, the roles of theta_a and theta_b exchanged
    np.testing.assert_allclose(geo.branch_vector(th + np.pi, tb, ta, 3.0, R), -l, atol=1e-15)
    h, g = geo.contact_frame_components(ta, 3.0, R)
    l_ac, _ = geo.contact_vectors(th, ta, tb, 3.0, R)
    t = np.stack((-n[:, 1], n[:, 0]), -1)
    np.testing.assert_allclose(l_ac, h[:, None] * n + g[:, None] * t, atol=1e-15)


@pytest.mark.parametrize("a2", [1.21, 3.0])
def test_radius_of_curvature_by_finite_differences(a2):
    """rho = ds/dpsi measured along a sampled parametric boundary."""
    A, B = geo.semi_axes(a2, R)
    t = np.linspace(0.0, 2 * np.pi, 200_001)
    x, y = A * np.cos(t), B * np.sin(t)
    dx, dy = np.gradient(x, t), np.gradient(y, t)
    psi = np.unwrap(np.arctan2(dx, -dy))      # outward normal = tangent turned by -90 degrees
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))))
    rho_fd = np.gradient(s, t) / np.gradient(psi, t)
    sel = slice(1000, -1000, 997)
    np.testing.assert_allclose(rho_fd[sel], geo.radius_of_curvature(psi[sel], a2, R), rtol=1e-6)


@pytest.mark.parametrize("a2", [1.0, 1.56, 3.0])
def test_arc_length_by_quadrature_and_its_derivative(a2):
    A, B = geo.semi_axes(a2, R)
    speed = lambda u: np.hypot(A * np.sin(u), B * np.cos(u))
    for ta in (-1.4, -0.6, 0.0, 0.3, 1.2, np.pi / 2 - 1e-9):
        p = geo.support_point(np.pi / 2 - ta, a2, R)
        u = np.arctan2(p[1] / B, p[0] / A)           # parametric angle of the contact point
        ref = quad(speed, u, np.pi / 2, epsabs=1e-16, epsrel=1e-13)[0]   # from the minor vertex
        assert geo.arc_length(ta, a2, R) == pytest.approx(ref, rel=1e-10, abs=1e-18)
    ta = np.linspace(-1.5, 1.5, 31)
    d = 1e-6
    ds = (geo.arc_length(ta + d, a2, R) - geo.arc_length(ta - d, a2, R)) / (2 * d)
    np.testing.assert_allclose(ds, geo.radius_of_curvature(np.pi / 2 - ta, a2, R), rtol=1e-7)
    per = quad(speed, 0, 2 * np.pi, epsrel=1e-13)[0]
    assert geo.half_perimeter(a2, R) == pytest.approx(per / 2, rel=1e-12)
