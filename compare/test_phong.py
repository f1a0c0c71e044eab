"""Checks of the Python Phong plugin (compare/phong.py), under pytest; they
need Mitsuba with its llvm_ad_rgb variant and are skipped without it.

    python3 -m pytest compare/test_phong.py                  # all checks, both variants
    python3 -m pytest compare/test_phong.py -k "not veach"   # skip the veach-mis renders

Checks, in llvm_ad_rgb (vectorized), using an *independent* float64 numpy
importance sampler (compare/phong_reference.py: half uniform hemisphere, half
a cos^n lobe around R) to integrate the plugin's pdf() and eval() numerically:
  1. int pdf dw = 1 at theta_i = 0 and 45 deg (n = 30, 200, 1e4, 1e6);
  2. int eval dw = kd + ks at theta_i = 0 (directional albedo, exact);
     at 45 deg it equals kd + ks * (energy fraction of the lobe above the
     horizon), computed independently in float64;
  3. sample(): weight == eval/pdf, bs.pdf == pdf(bs.wo), wo in the upper
     hemisphere or weight 0, mean weight == albedo within MC error;
  4. Mitsuba's chi-square test (mitsuba.chi2) of sample() against pdf();
  5. no NaN/Inf anywhere, including n = 1e6 and grazing 89.9 deg;
  6. the kd + ks > 1 rule (scaling per channel);
then scalar_rgb agrees with llvm_ad_rgb on a set of directions, and
../shared/scenes/veach-mis.xml renders at low spp in both variants.
"""
import os
import time

import numpy as np
import pytest

from compare.common import SHARED_SCENES
from compare.phong_reference import lobe_energy_above_horizon, lobe_mass_below_horizon, mixture_samples

mi = pytest.importorskip("mitsuba", exc_type=ImportError)  # also a broken install: skip, do not fail
dr = pytest.importorskip("drjit", exc_type=ImportError)

from compare import mitsuba_run  # noqa: E402  (needs Mitsuba)
from compare import phong  # noqa: E402

if mitsuba_run.default_variant() != "llvm_ad_rgb":
    pytest.skip("Mitsuba's llvm_ad_rgb variant cannot load libLLVM (see compare/setup.sh)", allow_module_level=True)


@pytest.fixture(autouse=True)
def llvm_variant():
    """Every check starts in llvm_ad_rgb with the plugin registered (some switch to scalar_rgb)."""
    mi.set_variant("llvm_ad_rgb")
    phong.register()


def check(name, ok, detail=""):
    assert ok, f"{name} {detail}"


KD = [0.07, 0.09, 0.13]
KS = [0.8, 0.8, 0.8]


def load(kd, ks, n):
    return mi.load_dict({"type": "phong",
                         "diffuse_reflectance": {"type": "rgb", "value": kd},
                         "specular_reflectance": {"type": "rgb", "value": ks},
                         "exponent": float(n)})


def wi_of(theta_deg):
    t = np.radians(theta_deg)
    return np.array([np.sin(t), 0.0, np.cos(t)])


def make_si(wi, count):
    si = dr.zeros(mi.SurfaceInteraction3f, count)
    si.wi = mi.Vector3f(*[float(c) for c in wi])
    return si


def vec_np(v):
    return np.stack([np.array(v.x, dtype=np.float64), np.array(v.y, dtype=np.float64),
                     np.array(v.z, dtype=np.float64)], axis=-1)


def col_np(c):
    return np.stack([np.array(c[i], dtype=np.float64) for i in range(3)], axis=-1)


@pytest.mark.parametrize("theta", (0, 45))
@pytest.mark.parametrize("n", (30.0, 200.0, 1e4, 1e6))
def test_integrals(n, theta):
    rng = np.random.default_rng(1234 + int(theta) + int(np.log10(n) * 100))
    count = 1_000_000
    wi = wi_of(theta)
    d, q = mixture_samples(wi, n, count, rng)
    bsdf = load(KD, KS, n)
    si = make_si(wi, count)
    ctx = mi.BSDFContext()
    wo = mi.Vector3f(d[:, 0].astype(np.float32), d[:, 1].astype(np.float32), d[:, 2].astype(np.float32))
    value, pdf = bsdf.eval_pdf(ctx, si, wo, True)
    pdf_np = np.array(pdf, dtype=np.float64)
    val_np = col_np(value)
    pdf2 = np.array(bsdf.pdf(ctx, si, wo, True), dtype=np.float64)
    val2 = col_np(bsdf.eval(ctx, si, wo, True))
    finite = np.isfinite(pdf_np).all() and np.isfinite(val_np).all()
    check(f"finite eval/pdf n={n:g} theta={theta}", finite)
    check(f"eval_pdf == (eval, pdf) n={n:g} theta={theta}",
          np.allclose(pdf_np, pdf2, rtol=1e-6, atol=0) and np.allclose(val_np, val2, rtol=1e-6, atol=0))
    ratio = pdf_np / q
    I = ratio.mean()
    se = ratio.std() / np.sqrt(count)
    # expected: 1 - p_s * (lobe mass below horizon)
    bsdf_ps = phong_ps(KD, KS)
    R = np.array([-wi[0], -wi[1], wi[2]])
    below = lobe_mass_below_horizon(R, n)
    expect = 1.0 - bsdf_ps * below
    check(f"int pdf dw n={n:g} theta={theta}",
          abs(I - expect) < max(4 * se, 2e-3),
          f"= {I:.5f} +- {se:.5f} (expect {expect:.5f}; below-horizon lobe mass {below:.2e})")
    alb = (val_np / q[:, None]).mean(axis=0)
    alb_se = (val_np / q[:, None]).std(axis=0) / np.sqrt(count)
    frac = 1.0 if theta == 0 else lobe_energy_above_horizon(wi, n)
    expect_alb = np.array(KD) + np.array(KS) * frac
    check(f"int eval dw n={n:g} theta={theta}",
          np.all(np.abs(alb - expect_alb) < np.maximum(4 * alb_se, 2e-3)),
          f"= {np.round(alb, 5)} +- {np.round(alb_se, 5)} (expect {np.round(expect_alb, 5)})")


def phong_ps(kd, ks):
    ld = sum(a * b for a, b in zip(phong.LUM, kd))
    ls = sum(a * b for a, b in zip(phong.LUM, ks))
    return ls / (ld + ls)


@pytest.mark.parametrize("theta", (0, 45))
@pytest.mark.parametrize("n", (30.0, 1e4, 1e6))
def test_sample(n, theta, count=1_000_000):
    wi = wi_of(theta)
    bsdf = load(KD, KS, n)
    si = make_si(wi, count)
    ctx = mi.BSDFContext()
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(17, count)
    bs, w = bsdf.sample(ctx, si, sampler.next_1d(), sampler.next_2d(), True)
    wo = vec_np(bs.wo)
    w_np = col_np(w)
    pdf_s = np.array(bs.pdf, dtype=np.float64)
    value, pdf = bsdf.eval_pdf(ctx, si, bs.wo, True)
    val_np, pdf_np = col_np(value), np.array(pdf, dtype=np.float64)
    ok_fin = np.isfinite(w_np).all() and np.isfinite(pdf_s).all()
    check(f"sample finite n={n:g} theta={theta}", ok_fin)
    up = wo[:, 2] > 0
    check(f"sample: below-horizon samples have weight 0 n={n:g} theta={theta}",
          np.all(w_np[~up] == 0), f"({(~up).mean():.2e} below)")
    m = up & (pdf_np > 0)
    rel = np.abs(w_np[m] - val_np[m] / pdf_np[m][:, None]) / np.maximum(1e-6, np.abs(w_np[m]))
    check(f"sample: weight == eval/pdf n={n:g} theta={theta}", rel.max() < 1e-4, f"(max rel {rel.max():.1e})")
    relp = np.abs(pdf_s[m] - pdf_np[m]) / pdf_np[m]
    check(f"sample: bs.pdf == pdf(wo) n={n:g} theta={theta}", relp.max() < 1e-4, f"(max rel {relp.max():.1e})")
    alb = w_np.mean(axis=0)
    se = w_np.std(axis=0) / np.sqrt(count)
    frac = 1.0 if theta == 0 else lobe_energy_above_horizon(wi, n)
    expect = np.array(KD) + np.array(KS) * frac
    check(f"sample: mean weight == albedo n={n:g} theta={theta}",
          np.all(np.abs(alb - expect) < np.maximum(4 * se, 1e-3)),
          f"= {np.round(alb, 5)} (expect {np.round(expect, 5)})")


@pytest.mark.parametrize("n, theta", ((30.0, 0), (30.0, 45), (200.0, 60)))
def test_chi2(n, theta):
    from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain
    wi = [float(c) for c in wi_of(theta)]
    sample_func, pdf_func = BSDFAdapter("phong", {
        "type": "phong", "diffuse_reflectance": {"type": "rgb", "value": KD},
        "specular_reflectance": {"type": "rgb", "value": KS}, "exponent": float(n)}, wi=wi)
    chi2 = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func, pdf_func=pdf_func,
                         sample_dim=3, sample_count=1_000_000, res=101, ires=32, seed=5)
    ok = chi2.run(0.01, test_count=8)
    check(f"chi2 sample vs pdf n={n:g} theta={theta}", ok, f"p={chi2.p_value}")
    assert ok, chi2.messages


def test_normalization():
    b = load([0.7, 0.5, 0.2], [0.6, 0.5, 0.2], 30)
    kd2, ks2, scaled = phong.normalize_params([0.7, 0.5, 0.2], [0.6, 0.5, 0.2])
    ok = scaled == [0] and abs(kd2[0] + ks2[0] - 1) < 1e-12 and kd2[1:] == [0.5, 0.2]
    # and the loaded plugin uses the scaled values: albedo at normal incidence
    count = 400_000
    si = make_si(wi_of(0), count)
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(3, count)
    _, w = b.sample(mi.BSDFContext(), si, sampler.next_1d(), sampler.next_2d(), True)
    alb = col_np(w).mean(axis=0)
    ok2 = np.all(np.abs(alb - np.array([1.0, 1.0, 0.4])) < 5e-3)
    check("kd+ks>1: scaled per channel", ok and ok2, f"(albedo {np.round(alb, 4)})")


def test_grazing():
    for n in (30.0, 1e6):
        for theta in (89.9,):
            count = 100_000
            bsdf = load(KD, KS, n)
            si = make_si(wi_of(theta), count)
            sampler = mi.load_dict({"type": "independent"})
            sampler.seed(9, count)
            bs, w = bsdf.sample(mi.BSDFContext(), si, sampler.next_1d(), sampler.next_2d(), True)
            v, p = bsdf.eval_pdf(mi.BSDFContext(), si, bs.wo, True)
            ok = all(np.isfinite(np.array(a)).all() for a in (w, bs.pdf, v, p))
            alb = col_np(w).mean(axis=0)
            check(f"grazing {theta} deg n={n:g}: finite, albedo <= 1", ok and np.all(alb <= 1.0 + 1e-3),
                  f"(albedo {np.round(alb, 4)})")


def directions_grid():
    out = []
    for th_i in (0.0, 30.0, 60.0, 85.0):
        for th_o in (0.0, 20.0, 45.0, 80.0):
            for ph in (0.0, 1.0, 3.14159):
                t = np.radians(th_o)
                out.append((wi_of(th_i), np.array([np.sin(t) * np.cos(ph), np.sin(t) * np.sin(ph), np.cos(t)])))
    # exact mirror pairs
    for th_i in (10.0, 45.0):
        wi = wi_of(th_i)
        out.append((wi, np.array([-wi[0], -wi[1], wi[2]])))
    return out


def eval_dirs(variant):
    mi.set_variant(variant)
    phong.register()
    res = []
    for n in (30.0, 1000.0):
        bsdf = load(KD, KS, n)
        ctx = mi.BSDFContext()
        for wi, wo in directions_grid():
            si = mi.SurfaceInteraction3f()
            si.wi = mi.Vector3f(*map(float, wi))
            v, p = bsdf.eval_pdf(ctx, si, mi.Vector3f(*map(float, wo)), True)
            res.append([float(dr.ravel(v)[0]) if variant.startswith("llvm") else float(v[0]),
                        float(dr.ravel(p)[0]) if variant.startswith("llvm") else float(p)])
    return np.array(res)


def render_veach(variant, spp=4):
    mi.set_variant(variant)
    phong.register()
    path = os.path.join(SHARED_SCENES, "veach-mis.xml")
    t0 = time.time()
    scene = mi.load_file(path, spp=spp)
    img = np.array(mi.render(scene, spp=spp))
    dt = time.time() - t0
    ok = img.shape == (256, 384, 3) and np.isfinite(img).all() and img.mean() > 0
    check(f"render veach-mis {variant} spp={spp}", ok, f"(mean {img.mean():.4f}, {dt:.1f} s)")
    return img


def test_scalar_rgb_matches_llvm_ad_rgb():
    a = eval_dirs("llvm_ad_rgb")
    b = eval_dirs("scalar_rgb")
    check("scalar_rgb == llvm_ad_rgb eval/pdf", np.allclose(a, b, rtol=1e-4, atol=1e-6),
          f"(max abs diff {np.abs(a - b).max():.2e})")


@pytest.mark.skipif(not (SHARED_SCENES / "veach-mis.xml").is_file(), reason="needs ../shared/scenes/veach-mis.xml")
def test_veach_mis_renders_in_both_variants():
    img_s = render_veach("scalar_rgb", spp=2)
    img_l = render_veach("llvm_ad_rgb", spp=2)
    check("veach-mis scalar and llvm means agree within 10%",
          abs(img_s.mean() / img_l.mean() - 1) < 0.1, f"({img_s.mean():.4f} vs {img_l.mean():.4f})")
