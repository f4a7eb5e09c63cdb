"""Contact statistics recover what synthetic tables were drawn from."""
import numpy as np
import pytest

from homogenize import case_distribution, contact_statistics, fit_phi, phi_eq3, synthetic_table
from homogenize.distributions import ThetaEq3
from homogenize.geometry import wrap_half

R, KN, KT, DENSITY = 1e-3, 1.5e7, 1.0e7, 6.0e5


def table(case, a2, n, seed):
    return synthetic_table(case_distribution(case, a2), n, R, DENSITY, KN, KT, np.random.default_rng(seed))


def test_phi_of_a_case2_table_is_recovered_within_its_stated_uncertainty():
    a2 = 2.25
    s = contact_statistics(table(2, a2, 20_000, 7))
    fit = s["phi_fit"]
    assert fit["phi_expected"] == pytest.approx(phi_eq3(a2, 2)) == pytest.approx(0.3125)
    assert abs(fit["phi"] - 0.3125) < 3 * fit["stderr"]
    assert abs(fit["chi"]) < 3 * fit["chi_stderr"]
    # the stated standard error is the spread of the estimate over repeated tables
    rng = np.random.default_rng(9)
    d = ThetaEq3(0.3125)
    est = [fit_phi(d.sample(rng, 2000)) for _ in range(400)]
    spread = np.std([e["phi"] for e in est], ddof=1)
    assert np.mean([e["stderr"] for e in est]) == pytest.approx(spread, rel=0.15)
    s3 = contact_statistics(table(3, a2, 20_000, 8))["phi_fit"]
    assert abs(s3["phi"] + 0.3125) < 3 * s3["stderr"]


def test_independence_case1_versus_dependence_case2():
    s1 = contact_statistics(table(1, 3.0, 20_000, 3))["independence"]
    s2 = contact_statistics(table(2, 3.0, 20_000, 3))["independence"]
    for pair in ("theta_theta_a", "theta_theta_b", "theta_a_theta_b"):
        assert s1[pair]["p_value"] > 1e-3 and abs(s1[pair]["mutual_information"]) < 2e-3
    assert abs(s1["total_correlation"]) < 3e-3
    for pair in ("theta_theta_a", "theta_theta_b"):
        assert s2[pair]["p_value"] < 1e-12 and s2[pair]["mutual_information"] > 0.1
    assert s2["theta_a_theta_b"]["mutual_information"] > 0.05   # linked through theta (Eq. 4)
    assert s2["total_correlation"] > 0.1


def test_distance_to_eq2_and_conditional_offsets():
    s1 = contact_statistics(table(1, 3.0, 20_000, 5))
    for v in ("theta_a", "theta_b"):
        d = s1["theta_a_vs_eq2"][v]
        assert d["eq2"]["ks_p_value"] > 1e-3 and d["uniform"]["ks_p_value"] < 1e-12
        assert d["eq2"]["tv"] < 0.03 < 0.2 < d["uniform"]["tv"]
    s2 = contact_statistics(table(2, 3.0, 20_000, 5))
    for v in ("theta_a", "theta_b"):
        assert s2["theta_a_offset_vs_eq2"][v]["eq2"]["ks_p_value"] > 1e-3
    c = s2["theta_a_given_theta"]
    off = wrap_half(np.array(c["axial_mean"]) - np.array(c["theta_a_max"]))
    np.testing.assert_allclose(off, 0.0, atol=0.05)        # Eq. 5: theta_a peaks at pi/2 - theta
    assert min(c["resultant_length"]) > 0.5
    dens = np.array(c["density"])
    np.testing.assert_allclose(dens.sum(1) * np.pi / len(c["theta_a_edges"][:-1]), 1.0)


def test_histograms_are_densities_and_branch_length_is_normalised():
    s = contact_statistics(table(1, 1.56, 5000, 6), bins=12)
    h = s["histograms"]
    for k, width in (("theta", 2 * np.pi / 24), ("theta_a", np.pi / 12), ("theta_b", np.pi / 12)):
        assert np.sum(h[k]["density"]) * width == pytest.approx(1.0)
        assert sum(h[k]["counts"]) == 5000
    b = h["branch_length_normalised"]
    assert b["edges"][0] == 0.0 and b["edges"][-1] == 1.0 and sum(b["counts"]) == 5000
    A, B = np.sqrt(1.56) * R, R / np.sqrt(1.56)
    assert b["l_min"] == pytest.approx(2 * B) and b["l_max"] == pytest.approx(2 * A)
