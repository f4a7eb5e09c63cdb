"""Kinematic and static schemes: closed forms, identities, quadrature, sampling, trends."""
import numpy as np
import pytest

from homogenize import (SCHEMES, Quadrature, case_distribution, closed_form, from_contacts,
                        from_distribution, model, synthetic_table)
from homogenize.schemes import SchemeError, invert, symmetrise, to_mandel

R = 1e-3
KN, KT = 1.5e7, 1.0e7
DENSITY = 6.0e5          # contacts per m^3 (about 2 per grain of area pi R^2, per m)


# ---------------------------------------------------------------- 1. isotropic disks
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("case", ["isotropic", "1"])
def test_disks_closed_forms_from_the_integral(scheme, case):
    cf = closed_form(scheme, DENSITY, 2 * R, KN, KT)
    m = model(1.0, case, DENSITY, R, KN, KT, scheme)
    for E in (m.E1, m.E2):
        assert E == pytest.approx(cf["E"], rel=1e-6)
    for nu in (m.nu12, m.nu21):
        assert nu == pytest.approx(cf["nu"], rel=1e-6)
    assert m.bulk == pytest.approx(DENSITY * (2 * R) ** 2 * KN / 4, rel=1e-6)
    assert m.G12 == pytest.approx(cf["E"] / (2 * (1 + cf["nu"])), rel=1e-6)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_disks_closed_forms_from_a_synthetic_table(scheme):
    """Within 4 of the stated (grouped-jackknife) standard errors, which are ~E/sqrt(N)."""
    cf = closed_form(scheme, DENSITY, 2 * R, KN, KT)
    tab = synthetic_table(case_distribution("isotropic", 1.0), 40_000, R, DENSITY, KN, KT,
                          np.random.default_rng(21))
    m = from_contacts(tab.normals, tab.branch, KN, KT, tab.sample["volume"], scheme)
    for key, ref in (("E1", cf["E"]), ("E2", cf["E"]), ("nu12", cf["nu"]), ("nu21", cf["nu"])):
        se = m.stderr[key]
        assert 0 < se < 3 * abs(ref) / np.sqrt(40_000)
        assert abs(getattr(m, key) - ref) < 4 * se
    bulk = DENSITY * (2 * R) ** 2 * KN / 4
    assert abs(m.bulk - bulk) < 4 * m.stderr["bulk"]
    # both schemes give the same bulk modulus, up to second order in the sampled anisotropy
    other = from_contacts(tab.normals, tab.branch, KN, KT, tab.sample["volume"],
                          SCHEMES[1 - SCHEMES.index(scheme)], groups=0)
    assert other.bulk == pytest.approx(m.bulk, rel=1e-4)


def test_disks_equal_stiffnesses_make_the_schemes_coincide():
    for case in ("isotropic", "1"):
        k = model(1.0, case, DENSITY, R, KN, KN, "kinematic")
        s = model(1.0, case, DENSITY, R, KN, KN, "static")
        np.testing.assert_allclose(to_arr(k), to_arr(s), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(k.C, s.C, rtol=1e-12, atol=1e-9 * np.abs(k.C).max())
    assert model(1.0, 1, DENSITY, R, KN, KT, "kinematic").bulk == pytest.approx(
        model(1.0, 1, DENSITY, R, KN, KT, "static").bulk, rel=1e-12)


def to_arr(m):
    return np.array([m.E1, m.E2, m.nu12, m.nu21, m.G12, m.bulk])


# ---------------------------------------------------------------- identities
def test_energy_and_equilibrium_identities_on_an_ellipse_table():
    rng = np.random.default_rng(8)
    tab = synthetic_table(case_distribution(2, 3.0), 500, R, DENSITY, KN, KT, rng)
    n, l, V = tab.normals, tab.branch, tab.sample["volume"]
    K = KN * n[:, :, None] * n[:, None, :] + KT * (np.eye(2) - n[:, :, None] * n[:, None, :])
    kin = from_contacts(n, l, KN, KT, V, "kinematic", groups=0)
    sta = from_contacts(n, l, KN, KT, V, "static", groups=0)
    for _ in range(3):
        e = rng.normal(size=(2, 2)); e = e + e.T
        du = l @ e.T                                              # du_i = eps_ij l_j
        assert np.einsum("ij,ijkl,kl", e, kin.C, e) == pytest.approx(
            np.einsum("ci,cik,ck", du, K, du) / V, rel=1e-12)
        sig = rng.normal(size=(2, 2)); sig = sig + sig.T
        A = np.linalg.inv(np.einsum("ci,cj->ij", l, n) / V)
        f = (n @ A) @ sig.T                                       # dF_i = sig_ij m_j, m = A^T n
        np.testing.assert_allclose(np.einsum("ci,cj->ij", f, l) / V, sig, atol=1e-9 * np.abs(sig).max())
        work = np.einsum("ci,cik,ck", f, np.linalg.inv(K), f) / V
        assert np.einsum("ij,ijkl,kl", sig, sta.S, sig) == pytest.approx(work, rel=1e-12)
    np.testing.assert_allclose(invert(invert(kin.C)), symmetrise(kin.C), rtol=1e-10,
                               atol=1e-12 * np.abs(kin.C).max())
    # the static scheme (uniform stress) is softer than the kinematic one (uniform strain)
    assert np.all(np.linalg.eigvalsh(to_mandel(kin.C) - to_mandel(sta.C)) > -1e-9 * np.abs(kin.C).max())


# ---------------------------------------------------------------- quadrature
@pytest.mark.parametrize("scheme", SCHEMES)
def test_quadrature_converges_geometrically_at_the_predicted_rate(scheme):
    """Error ~ exp(-2 n atanh(1/a2)); n = 128 (default) is at rounding against n = 256."""
    a2 = 3.0
    for case in ("1", "2"):
        ref = model(a2, case, DENSITY, R, KN, KT, scheme, quadrature=Quadrature(256, 256)).E1
        err = {n: abs(model(a2, case, DENSITY, R, KN, KT, scheme, quadrature=Quadrature(n, n)).E1 / ref - 1)
               for n in (16, 32, 128)}
        rate = np.log(err[16] / err[32]) / 16
        assert 0.75 < rate / (2 * np.arctanh(1 / a2)) < 1.35
        assert err[128] < 1e-13


def test_full_grid_agrees_with_the_factorised_quadrature():
    q = Quadrature(48, 48)
    for case in ("1", "2", "3"):
        d = case_distribution(case, 2.25)
        for scheme in SCHEMES:
            f = from_distribution(d, DENSITY, R, KN, KT, scheme, q, method="factorised")
            g = from_distribution(d, DENSITY, R, KN, KT, scheme, q, method="full")
            np.testing.assert_allclose(to_arr(f), to_arr(g), rtol=1e-9)


# ---------------------------------------------------------------- 2. ellipses
def test_case1_synthetic_tables_converge_to_the_integral_at_rate_one_half():
    a2 = 2.25
    d = case_distribution(1, a2)
    ref = model(a2, 1, DENSITY, R, KN, KT, "kinematic")
    sizes = (1000, 4000, 16000, 64000)
    rms = []
    rng = np.random.default_rng(2024)
    for size in sizes:
        errs = []
        for rep in range(12):
            tab = synthetic_table(d, size, R, DENSITY, KN, KT, rng)
            m = from_contacts(tab.normals, tab.branch, KN, KT, tab.sample["volume"], "kinematic",
                              groups=20 if rep == 0 else 0)
            errs.append(m.E1 / ref.E1 - 1)
            if rep == 0:
                assert abs(m.E1 - ref.E1) < 4 * m.stderr["E1"]
        rms.append(np.sqrt(np.mean(np.square(errs))))
    slope = np.polyfit(np.log(sizes), np.log(rms), 1)[0]
    assert -0.75 < slope < -0.3
    assert rms[-1] < 0.01


@pytest.mark.parametrize("scheme", SCHEMES)
def test_case2_and_case3_are_mirror_images_and_case1_is_isotropic(scheme):
    for a2 in (1.21, 1.56, 2.25, 3.0):
        m2 = model(a2, 2, DENSITY, R, KN, KT, scheme)
        m3 = model(a2, 3, DENSITY, R, KN, KT, scheme)
        assert m2.E1 == pytest.approx(m3.E2, rel=1e-10) and m2.E2 == pytest.approx(m3.E1, rel=1e-10)
        assert m2.nu12 == pytest.approx(m3.nu21, rel=1e-10)
        assert m2.E1 > m2.E2        # stiffer along the grains' major axes
        m1 = model(a2, 1, DENSITY, R, KN, KT, scheme)
        assert m1.E1 == pytest.approx(m1.E2, rel=1e-10)
        C = m1.C
        assert C[0, 0, 0, 0] - C[0, 0, 1, 1] == pytest.approx(2 * C[0, 1, 0, 1], rel=1e-10)
        assert abs(C[0, 0, 0, 1]) < 1e-10 * C[0, 0, 0, 0]


# ---------------------------------------------------------------- 3. the paper's Section 5.3 finding
def test_case1_kinematic_modulus_falls_with_eq2_and_rises_with_isotropic_theta_a():
    a2s = (1.0, 1.21, 1.56, 2.25, 3.0)
    eq2 = np.array([model(a, 1, DENSITY, R, KN, KT, "kinematic").E1 for a in a2s])
    iso = np.array([model(a, 1, DENSITY, R, KN, KT, "kinematic", orientation="uniform").E1 for a in a2s])
    assert eq2[-1] < eq2[0]
    assert np.all(np.diff(eq2[:-1]) < 0)      # falls through 2.25 (minimum near a2 = 2.55)
    assert np.all(np.diff(iso) > 0)


def test_bad_inputs_are_refused():
    with pytest.raises(SchemeError, match="scheme"):
        model(1.0, 1, DENSITY, R, KN, KT, "mixed")
    with pytest.raises(SchemeError, match="density"):
        model(1.0, 1, -1.0, R, KN, KT, "static")
    with pytest.raises(SchemeError, match="kt"):
        model(1.0, 1, DENSITY, R, KN, float("nan"), "static")
    with pytest.raises(SchemeError, match="n_theta"):
        Quadrature(2, 64)
    n, l = np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([[2 * R, 0.0], [-2 * R, 0.0]])
    for scheme in SCHEMES:           # collinear contacts: no 2D stiffness
        with pytest.raises(SchemeError, match="singular"):
            from_contacts(n, l, KN, KT, 1e-6, scheme, groups=0)
