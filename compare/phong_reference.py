"""An independent float64 reference for the Phong lobe of compare/phong.py (and
src/bsdf/phong.rs), without Mitsuba: compare/test_phong.py integrates the
plugin's pdf() and eval() with these samplers; tests/python/test_phong_reference.py
checks the samplers themselves.

R(wi) = (-wi.x, -wi.y, wi.z) is the mirror direction; the normalised lobe
is (n+1)/(2 pi) cos^n(a) on the sphere around R, a = angle to R.
"""
import numpy as np


def frame(nz):
    """Orthonormal basis around unit vector nz (float64)."""
    a = np.array([1.0, 0.0, 0.0]) if abs(nz[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t = np.cross(nz, a)
    t /= np.linalg.norm(t)
    b = np.cross(nz, t)
    return t, b


def mixture_samples(wi, n, count, rng):
    """Independent importance sampler: 1/2 uniform upper hemisphere,
    1/2 normalized cos^n lobe around R on the full sphere. float64."""
    R = np.array([-wi[0], -wi[1], wi[2]])
    u = rng.random((count, 3))
    pick = u[:, 0] < 0.5
    # uniform hemisphere
    z = u[:, 1]
    r = np.sqrt(np.maximum(0, 1 - z * z))
    ph = 2 * np.pi * u[:, 2]
    d_uni = np.stack([r * np.cos(ph), r * np.sin(ph), z], -1)
    # lobe: cos a = u^(1/(n+1)), sin^2 via expm1
    x = np.log(np.maximum(u[:, 1], 1e-300)) / (n + 1)
    ca = np.exp(x)
    sa = np.sqrt(np.maximum(0, -np.expm1(2 * x)))
    t, b = frame(R)
    d_lobe = (sa * np.cos(ph))[:, None] * t + (sa * np.sin(ph))[:, None] * b + ca[:, None] * R
    d = np.where(pick[:, None], d_uni, d_lobe)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    # density of the mixture
    q_uni = np.where(d[:, 2] > 0, 1 / (2 * np.pi), 0.0)
    one_minus_cos = 0.5 * np.sum((d - R) ** 2, axis=1)
    with np.errstate(divide="ignore"):
        q_lobe = np.where(one_minus_cos < 1, (n + 1) / (2 * np.pi)
                          * np.exp(n * np.log1p(-np.minimum(one_minus_cos, 1 - 1e-300))), 0.0)
    q = 0.5 * q_uni + 0.5 * q_lobe
    return d, q


def lobe_energy_above_horizon(wi, n, count=2_000_000, seed=7):
    """Fraction of int (n+2)/(2pi) cos^n(a) cos_o dw that lies above the
    horizon, float64 MC with the exact lobe sampler (cos_o weight)."""
    rng = np.random.default_rng(seed)
    R = np.array([-wi[0], -wi[1], wi[2]])
    u = rng.random((count, 2))
    x = np.log(np.maximum(u[:, 0], 1e-300)) / (n + 1)
    ca, sa = np.exp(x), np.sqrt(np.maximum(0, -np.expm1(2 * x)))
    ph = 2 * np.pi * u[:, 1]
    t, b = frame(R)
    d = (sa * np.cos(ph))[:, None] * t + (sa * np.sin(ph))[:, None] * b + ca[:, None] * R
    # int (n+2)/(2pi) cos^n cos_o dw = E_lobe[(n+2)/(n+1) max(0,cos_o)]
    return np.mean((n + 2) / (n + 1) * np.maximum(d[:, 2], 0.0))


def lobe_mass_below_horizon(R, n, count=2_000_000, seed=3):
    rng = np.random.default_rng(seed)
    u = rng.random((count, 2))
    x = np.log(np.maximum(u[:, 0], 1e-300)) / (n + 1)
    ca, sa = np.exp(x), np.sqrt(np.maximum(0, -np.expm1(2 * x)))
    ph = 2 * np.pi * u[:, 1]
    t, b = frame(R)
    z = sa * np.cos(ph) * t[2] + sa * np.sin(ph) * b[2] + ca * R[2]
    return np.mean(z <= 0)
