"""compare.phong_reference, the float64 samplers that compare/test_phong.py
checks the Mitsuba Phong plugin against: without Mitsuba, their densities
and lobe integrals against values known in closed form."""

import math

import numpy as np
import pytest

from compare.phong_reference import frame, lobe_energy_above_horizon, lobe_mass_below_horizon, mixture_samples


def wi_of(theta_deg):
    t = math.radians(theta_deg)
    return np.array([math.sin(t), 0.0, math.cos(t)])


@pytest.mark.parametrize("nz", [np.array([0.0, 0.0, 1.0]), np.array([0.95, 0.0, math.sqrt(1 - 0.95 ** 2)])])
def test_frame_is_orthonormal(nz):
    t, b = frame(nz)
    basis = np.stack([t, b, nz])
    assert np.allclose(basis @ basis.T, np.eye(3), atol=1e-12)


@pytest.mark.parametrize("theta", (0, 45))
@pytest.mark.parametrize("n", (30.0, 1e4))
def test_mixture_density_is_the_density_of_its_samples(n, theta):
    """E_q[g/q] = int g for the uniform upper-hemisphere density g = 1/(2 pi):
    exactly 1 if q is the density the directions were drawn from."""
    d, q = mixture_samples(wi_of(theta), n, 400_000, np.random.default_rng(11))
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    assert (q > 0).all()
    g = np.where(d[:, 2] > 0, 1 / (2 * math.pi), 0.0)
    ratio = g / q
    assert ratio.mean() == pytest.approx(1.0, abs=4 * ratio.std() / math.sqrt(len(q)) + 1e-12)


def test_mixture_support_at_normal_incidence_is_the_upper_hemisphere():
    """At theta_i = 0 the lobe is around the normal: E_q[1/q] = 2 pi, all samples above."""
    d, q = mixture_samples(wi_of(0), 30.0, 400_000, np.random.default_rng(5))
    assert (d[:, 2] > -1e-12).all()
    inv = 1 / q
    assert inv.mean() == pytest.approx(2 * math.pi, abs=4 * inv.std() / math.sqrt(len(q)))


@pytest.mark.parametrize("n", (30.0, 1e6))
def test_the_whole_lobe_is_above_the_horizon_at_normal_incidence(n):
    assert lobe_mass_below_horizon(np.array([0.0, 0.0, 1.0]), n, count=200_000) == 0.0
    assert lobe_energy_above_horizon(wi_of(0), n, count=200_000) == pytest.approx(1.0, abs=5e-3)


def test_half_of_a_horizontal_lobe_is_below_the_horizon():
    assert lobe_mass_below_horizon(np.array([1.0, 0.0, 0.0]), 30.0, count=400_000) == pytest.approx(0.5, abs=5e-3)


@pytest.mark.parametrize("theta", (45, 80))
def test_a_narrow_lobe_carries_the_cosine_of_its_mirror_direction(theta):
    """int (n+2)/(2 pi) cos^n(a) cos_o dw -> cos(theta_o of R) = cos(theta_i) as n grows."""
    assert lobe_energy_above_horizon(wi_of(theta), 1e4, count=400_000) == pytest.approx(
        math.cos(math.radians(theta)), abs=2e-3)
