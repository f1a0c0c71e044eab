"""Modified Phong BSDF (Lafortune & Willems 1994) as a Mitsuba 3 Python plugin.

Same model and parameter names as Mitsuba 0.6's ``phong`` plugin; penumbra's
``src/bsdf/phong.rs`` implements exactly the same formulas, so the two must
agree.

Parameters (XML / dict):
    diffuse_reflectance   kd   rgb or float, default 0.5
    specular_reflectance  ks   rgb or float, default 0.2
    exponent              n    float,        default 30
If kd + ks > 1 in a channel, a warning is logged and kd, ks of that channel
are both scaled by 1/(kd + ks).

Local shading frame, z = normal. wi = si.wi (towards the previous vertex),
wo = the other direction, R(wi) = (-wi.x, -wi.y, wi.z):

    f(wi, wo)  = kd/pi + ks (n+2)/(2 pi) max(0, wo.R)^n      (0 unless cos_i > 0 and cos_o > 0)
    eval       = f * cos_o                                      (Mitsuba 3 convention)
    p_s        = lum(ks) / (lum(kd) + lum(ks)),  lum = 0.212671 r + 0.715160 g + 0.072169 b
    pdf(wo)    = p_s (n+1)/(2 pi) max(0, wo.R)^n + (1 - p_s) cos_o/pi   (solid angle; 0 if cos_o <= 0)
    sample     : lobe by sample1 (< p_s: specular). Specular: cos a = u^(1/(n+1)),
                 phi = 2 pi u' (u, u' = sample2), direction around R; else cosine
                 hemisphere. Weight = eval/pdf (0 below the surface).

Numerics (n up to 1e6 must work in float32):
  * u^(1/(n+1)) = exp(log(u)/(n+1)); sin^2 a = -expm1(2 log(u)/(n+1)) so the
    lobe width is not rounded away when cos a rounds to 1.
  * max(0, wo.R)^n = exp(n log1p(-d)) with d = |wo - R|^2 / 2 = 1 - wo.R
    (exact identity for unit vectors, no cancellation near the peak).

Usage:
    import mitsuba as mi; mi.set_variant('llvm_ad_rgb')
    import phong; phong.register()      # registers "phong" for the current variant
"""

import math

import drjit as dr
import mitsuba as mi

INV_PI = 1.0 / math.pi
INV_TWO_PI = 0.5 / math.pi
LUM = (0.212671, 0.715160, 0.072169)

_registered = {}


def _expm1(x):
    """exp(x) - 1, accurate for small |x| (Kahan's trick), for x <= 0."""
    u = dr.exp(x)
    um1 = u - 1.0
    lu = dr.log(dr.maximum(u, 1e-30))
    r = um1 * x / dr.select(u == 1.0, 1.0, lu)  # guarded: scalar mode raises on 0/0
    r = dr.select(u == 1.0, x, r)
    return dr.select(um1 == -1.0, -1.0, r)


def _log1p(x):
    """log(1 + x), accurate for small |x| (Goldberg's trick), for x > -1."""
    u = 1.0 + x
    r = dr.log(u) * x / dr.select(u == 1.0, 1.0, u - 1.0)
    return dr.select(u == 1.0, x, r)


def _as_rgb(props, name, default):
    if not props.has_property(name):
        return [float(default)] * 3
    v = props.get(name)
    if isinstance(v, (int, float)):
        return [float(v)] * 3
    try:
        c = [float(v[i]) for i in range(3)]
    except Exception as e:  # textures are not supported (the model needs constants)
        raise ValueError(f"phong: '{name}' must be an rgb or float constant, got {v!r}") from e
    return c


def normalize_params(kd, ks):
    """Energy conservation rule: scale kd, ks per channel where kd + ks > 1.
    Returns (kd, ks, list of scaled channel indices)."""
    kd, ks, scaled = list(kd), list(ks), []
    for c in range(3):
        s = kd[c] + ks[c]
        if s > 1.0:
            kd[c] /= s
            ks[c] /= s
            scaled.append(c)
    return kd, ks, scaled


def make_phong_class():
    """Builds the Phong class for the currently selected Mitsuba variant."""

    class Phong(mi.BSDF):
        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            kd = _as_rgb(props, "diffuse_reflectance", 0.5)
            ks = _as_rgb(props, "specular_reflectance", 0.2)
            n = float(props.get("exponent", 30.0)) if props.has_property("exponent") else 30.0
            kd, ks, scaled = normalize_params(kd, ks)
            if scaled:
                msg = (f"phong: diffuse_reflectance + specular_reflectance > 1 in channel(s) "
                       f"{scaled}; scaled both to sum 1 there (kd={kd}, ks={ks})")
                mi.Log(mi.LogLevel.Warn, msg)
            self.kd_list, self.ks_list, self.n_float = kd, ks, n
            lum_d = sum(a * b for a, b in zip(LUM, kd))
            lum_s = sum(a * b for a, b in zip(LUM, ks))
            self.p_s = lum_s / (lum_d + lum_s) if lum_d + lum_s > 0 else 0.0
            self.kd = mi.Color3f(*kd)
            self.ks = mi.Color3f(*ks)
            self.n = n
            glossy = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
            diffuse = mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.FrontSide
            self.m_components = [glossy, diffuse]
            self.m_flags = glossy | diffuse

        # ---- helpers -------------------------------------------------
        def _lobes(self, ctx):
            has_s = ctx.is_enabled(mi.BSDFFlags.GlossyReflection, 0)
            has_d = ctx.is_enabled(mi.BSDFFlags.DiffuseReflection, 1)
            if has_s and has_d:
                p_s = self.p_s
            else:
                p_s = 1.0 if has_s else 0.0
            return has_s, has_d, p_s

        def _pow_lobe(self, wi, wo):
            """max(0, dot(wo, R(wi)))^n, safe for huge n."""
            r = mi.reflect(wi)
            diff = wo - r
            d = 0.5 * dr.squared_norm(diff)  # = 1 - dot(wo, R)
            ok = d < 1.0
            lg = _log1p(-dr.minimum(d, 0.999999))
            return dr.select(ok, dr.exp(self.n * lg), 0.0)

        def _eval_pdf(self, ctx, si, wo, active):
            has_s, has_d, p_s = self._lobes(ctx)
            cos_i = mi.Frame3f.cos_theta(si.wi)
            cos_o = mi.Frame3f.cos_theta(wo)
            active = active & (cos_i > 0.0) & (cos_o > 0.0)
            pw = self._pow_lobe(si.wi, wo)
            value = mi.Color3f(0.0)
            pdf = mi.Float(0.0)
            if has_s:
                value += self.ks * ((self.n + 2.0) * INV_TWO_PI * pw)
                pdf += p_s * (self.n + 1.0) * INV_TWO_PI * pw
            if has_d:
                value += self.kd * INV_PI
                pdf += (1.0 - p_s) * INV_PI * cos_o
            value = dr.select(active, value * cos_o, 0.0)
            pdf = dr.select(active, pdf, 0.0)
            return value, pdf

        # ---- BSDF interface -----------------------------------------
        def sample(self, ctx, si, sample1, sample2, active=True):
            has_s, has_d, p_s = self._lobes(ctx)
            cos_i = mi.Frame3f.cos_theta(si.wi)
            active = active & (cos_i > 0.0)
            bs = mi.BSDFSample3f()
            if not (has_s or has_d):
                return bs, mi.Color3f(0.0)

            choose_s = sample1 < p_s

            # specular lobe around R: cos a = u^(1/(n+1)), phi = 2 pi u'
            x = dr.log(sample2.x) / (self.n + 1.0)
            cos_a = dr.exp(x)
            sin_a = dr.safe_sqrt(-_expm1(2.0 * x))
            sin_p, cos_p = dr.sincos(2.0 * math.pi * sample2.y)
            local = mi.Vector3f(sin_a * cos_p, sin_a * sin_p, cos_a)
            wo_s = mi.Frame3f(mi.reflect(si.wi)).to_world(local)

            # diffuse lobe
            wo_d = mi.warp.square_to_cosine_hemisphere(sample2)

            bs.wo = dr.select(choose_s, wo_s, wo_d)
            bs.eta = 1.0
            bs.sampled_component = dr.select(choose_s, mi.UInt32(0), mi.UInt32(1))
            bs.sampled_type = dr.select(choose_s,
                                        mi.UInt32(+mi.BSDFFlags.GlossyReflection),
                                        mi.UInt32(+mi.BSDFFlags.DiffuseReflection))
            value, pdf = self._eval_pdf(ctx, si, bs.wo, active)
            ok = active & (pdf > 0.0)
            bs.pdf = dr.select(ok, pdf, 0.0)
            weight = dr.select(ok, value / dr.select(ok, pdf, 1.0), 0.0)
            return bs, weight

        def eval(self, ctx, si, wo, active=True):
            return self._eval_pdf(ctx, si, wo, active)[0]

        def pdf(self, ctx, si, wo, active=True):
            return self._eval_pdf(ctx, si, wo, active)[1]

        def eval_pdf(self, ctx, si, wo, active=True):
            return self._eval_pdf(ctx, si, wo, active)

        def eval_diffuse_reflectance(self, si, active=True):
            return mi.Color3f(self.kd)

        def to_string(self):
            return (f"Phong[diffuse_reflectance={self.kd_list}, "
                    f"specular_reflectance={self.ks_list}, exponent={self.n_float}, "
                    f"specular_sampling_weight={self.p_s:.6f}]")

    return Phong


def register():
    """Registers "phong" for the current variant (idempotent). Returns the class."""
    v = mi.variant()
    if v is None:
        raise RuntimeError("phong.register(): call mi.set_variant() first")
    if v not in _registered:
        cls = make_phong_class()
        mi.register_bsdf("phong", lambda props: cls(props))
        _registered[v] = cls
    return _registered[v]
