#!/usr/bin/env python3
"""Image error metrics and the block-mean z-test (see /work/shared/TESTING.md).

All functions take H x W x C float arrays (numpy); means are over all pixels
and channels.

    mse(x, r)      = mean((x - r)^2)
    relmse(x, r)   = mean((x - r)^2 / (r^2 + 0.01))
    smape(x, r)    = mean(2 |x - r| / (|x| + |r|)), terms with x = r = 0 count 0
    block_ztest(mean_a, var_a, n_a, mean_b, var_b, n_b, block=8)
        mean_*: per-pixel mean images; var_*: per-pixel *sample* variance (the
        variance of one sample's value, e.g. reference/NAME.var.exr); n_*:
        samples per pixel. For each block of block x block pixels and each
        channel: z = (A - B) / sqrt(vA/NA + vB/NB), A, B = block means,
        vA, vB = block means of the per-pixel sample variances, NA, NB =
        samples in the block (pixels * spp). Partial blocks at the right and
        bottom edges are kept with their own pixel counts.
        var_b=None estimates the second image's block variance from its own
        residuals against the first within the block (needs a nearly
        noise-free first image and a bias that is constant across the block).
        Returns a dict: z (blocks_y x blocks_x x C), max_abs_z, var_z, mean_z,
        m (number of z's), p_min (two-sided), p_sidak (Sidak-adjusted over the
        m z's), z_crit(alpha) for alpha = 1e-3 after Sidak, passed.

Tests: tests/python/test_metrics.py (python3 -m pytest tests/python/test_metrics.py).
"""
import math
from statistics import NormalDist

import numpy as np

_N = NormalDist()


def _f64(a):
    return np.asarray(a, dtype=np.float64)


def mse(x, r):
    x, r = _f64(x), _f64(r)
    return float(np.mean((x - r) ** 2))


def relmse(x, r, eps=0.01):
    x, r = _f64(x), _f64(r)
    return float(np.mean((x - r) ** 2 / (r * r + eps)))


def smape(x, r):
    x, r = _f64(x), _f64(r)
    den = np.abs(x) + np.abs(r)
    num = 2.0 * np.abs(x - r)
    return float(np.mean(np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)))


def _block_sum(a, block):
    """Sums over block x block tiles (partial edge tiles kept)."""
    h, w = a.shape[:2]
    ys = np.arange(0, h, block)
    xs = np.arange(0, w, block)
    s = np.add.reduceat(a, ys, axis=0)
    s = np.add.reduceat(s, xs, axis=1)
    return s


def _block_count(h, w, block):
    return _block_sum(np.ones((h, w, 1)), block)


def z_crit(m, alpha=1e-3):
    """|z| threshold so that max over m independent N(0,1) z's exceeds it with
    probability alpha (two-sided, Sidak)."""
    a1 = 1.0 - (1.0 - alpha) ** (1.0 / m)
    return _N.inv_cdf(1.0 - a1 / 2.0)


def block_ztest(mean_a, var_a, n_a, mean_b, var_b=None, n_b=None, block=8, alpha=1e-3):
    mean_a, mean_b = _f64(mean_a), _f64(mean_b)
    if mean_a.ndim == 2:
        mean_a, mean_b = mean_a[..., None], mean_b[..., None]
        var_a = None if var_a is None else _f64(var_a)[..., None]
        var_b = None if var_b is None else _f64(var_b)[..., None]
    if mean_a.shape != mean_b.shape:
        raise ValueError(f"shape mismatch {mean_a.shape} vs {mean_b.shape}")
    h, w = mean_a.shape[:2]
    P = _block_count(h, w, block)  # pixels per block
    A = _block_sum(mean_a, block) / P
    B = _block_sum(mean_b, block) / P
    va = _block_sum(np.maximum(_f64(var_a), 0.0), block) / P / (P * n_a)
    if var_b is not None:
        vb = _block_sum(np.maximum(_f64(var_b), 0.0), block) / P / (P * n_b)
    else:
        d = mean_b - mean_a
        dm = _block_sum(d, block) / P
        # unbiased sample variance of the residual pixels, / P for the mean
        ss = _block_sum(d * d, block) - P * dm * dm
        vb = np.maximum(ss, 0.0) / np.maximum(P - 1, 1) / P
    den = np.sqrt(va + vb)
    diff = A - B
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(den > 0, diff / np.where(den > 0, den, 1.0),
                     np.where(diff == 0, 0.0, np.copysign(np.inf, diff)))
    m = z.size
    max_abs = float(np.max(np.abs(z)))
    if math.isfinite(max_abs):
        p_min = 2.0 * (1.0 - _N.cdf(max_abs))
        # 1 - (1 - p)^m, computed stably for tiny p
        p_sidak = -math.expm1(m * math.log1p(-min(p_min, 1.0 - 1e-16)))
    else:
        p_min = p_sidak = 0.0
    zc = z_crit(m, alpha)
    return {
        "z": z, "max_abs_z": max_abs, "var_z": float(np.var(z)), "mean_z": float(np.mean(z)),
        "m": m, "p_min": p_min, "p_sidak": p_sidak, "z_crit": zc, "alpha": alpha,
        "passed": bool(max_abs <= zc),
    }


def summary(x, r):
    return {"mse": mse(x, r), "relmse": relmse(x, r), "smape": smape(x, r)}
