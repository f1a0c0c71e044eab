"""compare.metrics: the error metrics on small arrays with known values, and
the block-mean z-test on synthetic renders (unbiased ones pass, a 3% bias
is found). Moved from the self-test that `python3 compare/metrics.py` ran."""

import math

import numpy as np
import pytest

from compare.metrics import block_ztest, mse, relmse, smape, summary, z_crit

X = np.array([[[1.0, 2.0, 0.0]]])
R = np.array([[[1.0, 1.0, 0.0]]])


def test_mse():
    assert mse(X, R) == pytest.approx(1 / 3, abs=1e-12)


def test_relmse_divides_by_r_squared_plus_eps():
    assert relmse(X, R) == pytest.approx((1 / 1.01) / 3, abs=1e-12)
    assert relmse(X, R, eps=1.0) == pytest.approx((1 / 2) / 3, abs=1e-12)


def test_smape_counts_zero_over_zero_as_zero():
    assert smape(X, R) == pytest.approx((2 / 3) / 3, abs=1e-12)
    assert smape(np.zeros((2, 2, 3)), np.zeros((2, 2, 3))) == 0.0


def test_metrics_of_identical_images_are_zero_and_summary_has_all_three():
    a = np.arange(12.0).reshape(2, 2, 3)
    assert summary(a, a) == {"mse": 0.0, "relmse": 0.0, "smape": 0.0}
    assert summary(X, R) == {"mse": mse(X, R), "relmse": relmse(X, R), "smape": smape(X, R)}


def test_z_crit_is_the_sidak_threshold():
    # one z: the two-sided 1e-3 quantile of N(0, 1)
    assert z_crit(1) == pytest.approx(3.2905, abs=1e-4)
    # m z's: P(max |z| > z_crit) = alpha
    m, zc = 64, z_crit(64)
    p_one = math.erfc(zc / math.sqrt(2))
    assert 1 - (1 - p_one) ** m == pytest.approx(1e-3, rel=1e-6)


def test_block_ztest_known_value_on_one_block():
    # 2 x 2 pixels, one 8 x 8 block: A = 1, B = 0.9, variances 0.4 and 0.36 per
    # sample, 10 and 20 spp: z = 0.1 / sqrt(0.4 / 40 + 0.36 / 80)
    a, b = np.full((2, 2, 1), 1.0), np.full((2, 2, 1), 0.9)
    res = block_ztest(a, np.full((2, 2, 1), 0.4), 10, b, np.full((2, 2, 1), 0.36), 20)
    assert res["m"] == 1
    assert res["z"].shape == (1, 1, 1)
    assert res["max_abs_z"] == pytest.approx(0.1 / math.sqrt(0.4 / 40 + 0.36 / 80), rel=1e-12)
    assert res["passed"]


def test_block_ztest_two_dimensional_images_and_shape_mismatch():
    res = block_ztest(np.ones((4, 4)), np.ones((4, 4)), 4, np.ones((4, 4)), np.ones((4, 4)), 4, block=2)
    assert res["z"].shape == (2, 2, 1) and res["max_abs_z"] == 0
    with pytest.raises(ValueError, match="shape mismatch"):
        block_ztest(np.ones((4, 4, 3)), np.ones((4, 4, 3)), 4, np.ones((4, 3, 3)), np.ones((4, 3, 3)), 4)


def test_zero_variance_equal_means_partial_blocks():
    a = np.zeros((10, 13, 3))
    res = block_ztest(a, a, 16, a, a, 16)
    assert res["max_abs_z"] == 0 and res["z"].shape == (2, 2, 3)


@pytest.mark.filterwarnings("ignore:invalid value encountered in subtract:RuntimeWarning")  # var of infinite z's
def test_zero_variance_different_means_is_infinite_z_and_fails():
    a, b = np.zeros((8, 8, 1)), np.full((8, 8, 1), 0.5)
    res = block_ztest(a, a, 16, b, a, 16)
    assert math.isinf(res["max_abs_z"]) and res["p_sidak"] == 0.0 and not res["passed"]


# ---------------------------------------------------------------- synthetic renders
H, W, SPP_A, SPP_B = 64, 64, 4096, 256


@pytest.fixture
def synthetic():
    """A noisy `render(spp, bias)` of a smooth truth image, with per-pixel
    sample-variance estimates (chi-square with spp - 1 degrees of freedom)."""
    rng = np.random.default_rng(42)
    yy, xx = np.mgrid[0:H, 0:W]
    truth = np.stack([0.2 + 0.5 * (xx / W), 0.1 + 0.3 * (yy / H), 0.5 + 0 * xx], -1)
    sigma2 = (0.5 * truth) ** 2 + 0.01  # per-sample variance

    def render(spp, bias=0.0):
        mean = truth * (1 + bias) + rng.normal(size=truth.shape) * np.sqrt(sigma2 / spp)
        var = sigma2 * rng.chisquare(spp - 1, size=truth.shape) / (spp - 1)
        return mean, var

    return render


def test_unbiased_renders_pass_and_var_z_is_one(synthetic):
    ref, ref_v = synthetic(SPP_A)
    results = [block_ztest(*synthetic(SPP_B), SPP_B, ref, ref_v, SPP_A) for _ in range(20)]
    assert all(r["passed"] for r in results), max(r["max_abs_z"] for r in results)
    assert abs(np.mean([r["var_z"] for r in results]) - 1) < 0.1


def test_a_three_percent_bias_is_detected(synthetic):
    ref, ref_v = synthetic(SPP_A)
    t, t_v = synthetic(SPP_B, bias=0.03)
    assert not block_ztest(t, t_v, SPP_B, ref, ref_v, SPP_A)["passed"]


def test_self_estimated_variance_passes_unbiased_and_detects_bias(synthetic):
    ref, ref_v = synthetic(SPP_A)
    t, _ = synthetic(SPP_B)
    res = block_ztest(ref, ref_v, SPP_A, t, None, None)
    assert res["passed"] and abs(res["var_z"] - 1) < 0.25, (res["max_abs_z"], res["var_z"])
    t, _ = synthetic(SPP_B, bias=0.03)
    assert not block_ztest(ref, ref_v, SPP_A, t, None, None)["passed"]
