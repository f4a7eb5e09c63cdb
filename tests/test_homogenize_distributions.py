"""The paper's distributions: normalised, cdf consistent, samplers drawing from them."""
import numpy as np
import pytest
from scipy import stats
from scipy.integrate import quad

from homogenize import distributions as D
from homogenize.geometry import wrap_half

ONE_D = [D.ThetaUniform(), D.ThetaEq3(0.5), D.ThetaEq3(-0.3), D.OrientationUniform(),
         D.OrientationEq2(1.0), D.OrientationEq2(1.56), D.OrientationEq2(3.0)]


def interval(d):
    return (0.0, 2 * np.pi) if d.__class__.__name__.startswith("Theta") else (-np.pi / 2, np.pi / 2)


@pytest.mark.parametrize("d", ONE_D, ids=repr)
def test_normalised_cdf_consistent_and_sampler(d):
    lo, hi = interval(d)
    assert quad(d.pdf, lo, hi, epsrel=1e-13, limit=200)[0] == pytest.approx(1.0, rel=1e-11)
    assert d.cdf(hi) - d.cdf(lo) == pytest.approx(1.0, rel=1e-12)
    x = np.linspace(lo + 0.01, hi - 0.01, 17)
    np.testing.assert_allclose((d.cdf(x + 1e-6) - d.cdf(x - 1e-6)) / 2e-6, d.pdf(x), rtol=1e-6)
    period = hi - lo
    np.testing.assert_allclose(d.pdf(x + 3 * period), d.pdf(x), rtol=1e-12)   # periodic
    s = d.sample(np.random.default_rng(11), 20_000)
    assert s.shape == (20_000,) and np.all((s >= lo) & (s < hi))
    assert stats.kstest(s, lambda v: d.cdf(v) - d.cdf(lo)).pvalue > 1e-3


def test_eq2_peaks_on_the_flat_side_by_a2_cubed():
    for a2 in (1.21, 3.0):
        q = D.OrientationEq2(a2)
        assert q.pdf(0.0) / q.pdf(-np.pi / 2) == pytest.approx(a2 ** 3, rel=1e-12)


def test_case_distributions_normalised_and_conditioned():
    th = 2 * np.pi * np.arange(64) / 64
    ta = -np.pi / 2 + np.pi * np.arange(64) / 64
    T, A, B = np.meshgrid(th, ta, ta, indexing="ij")
    w = (2 * np.pi / 64) * (np.pi / 64) ** 2
    for case in D.CASES:
        d = D.case_distribution(case, 2.25)
        assert np.sum(d.pdf(T, A, B)) * w == pytest.approx(1.0, rel=1e-9)
    d2, d3 = D.case_distribution(2, 2.25), D.case_distribution(3, 2.25)
    assert d2.theta.phi == pytest.approx(0.3125) and d3.theta.phi == pytest.approx(-0.3125)
    np.testing.assert_allclose(d2.theta_a_max(th), wrap_half(np.pi / 2 - th), atol=1e-15)   # Eq. 5
    np.testing.assert_allclose(d3.theta_a_max(th), wrap_half(np.pi - th), atol=1e-15)
    # sampled offsets theta_a - theta_a_max follow Eq. 2
    t, a, b = d2.sample(np.random.default_rng(5), 20_000)
    q = D.OrientationEq2(2.25)
    for x in (a, b):
        off = wrap_half(x - d2.theta_a_max(t))
        assert stats.kstest(off, lambda v: q.cdf(v)).pvalue > 1e-3


def test_bad_parameters_are_refused():
    with pytest.raises(D.DistributionError, match="a2"):
        D.OrientationEq2(0.9)
    with pytest.raises(D.DistributionError, match="phi"):
        D.ThetaEq3(1.0)
    with pytest.raises(D.DistributionError, match="case"):
        D.case_distribution(4, 2.0)
    with pytest.raises(D.DistributionError, match="a2 must be < 5"):
        D.case_distribution(2, 5.0)
