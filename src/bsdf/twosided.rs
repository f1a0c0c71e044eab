//! Mitsuba's `twosided`: a one-sided BSDF made to reflect on both sides.
//!
//! In the local shading frame (z the shading normal) a query from below the
//! surface (cos θi = wi.z < 0) is mirrored to the upper hemisphere:
//!
//! f₂(wi, wo) = f(M wi, M wo) with M(x, y, z) = (x, y, −z),
//!
//! and so are `pdf` (per steradian of `wo`; M preserves solid angle),
//! `eval_pdf`, `albedo` and `sample` (which mirrors the sampled direction
//! back). From above, the wrapped BSDF is used as it is. penumbra keeps this
//! as [`Material::two_sided`], a flag beside the closed [`super::Bsdf`]
//! enum, so the inner loop has no extra indirection.
//!
//! | Parameter | Type         | Default | Meaning                                   |
//! |-----------|--------------|---------|-------------------------------------------|
//! | (nested)  | `<bsdf>`     | —       | exactly one BSDF, not itself `twosided`   |
//! | `allow_transmission` | boolean | false | accept a nested BSDF that transmits (a dielectric) |
//!
//! As in Mitsuba, a transmissive BSDF (the dielectrics) may be nested only
//! with `allow_transmission`: it is then mirrored like any other, so light
//! arriving from below meets the interface as if from outside.
//!
//! Different front and back BSDFs (two nested ones) are not supported.

use glam::{Vec2, Vec3};

use crate::diagnostic::{Diagnostic, Location, Result};
use crate::math::Rgb;
use crate::params::PluginParams;

use super::{BsdfModel, BsdfSample, Material};

/// Checks a `twosided`'s nested BSDFs, given as (plugin name, location):
/// exactly one, and not itself `twosided`. Its parameters, and
/// `ambient_reflectance`, are those of the nested BSDF.
pub fn check_twosided_nesting(params: &dyn PluginParams, nested: &[(&str, &Location)]) -> Result<()> {
    match nested {
        [(plugin, location)] if *plugin == "twosided" => {
            Err(Diagnostic::at((*location).clone(), "<bsdf type=\"twosided\"> cannot be nested in another twosided"))
        }
        [_] => Ok(()),
        _ => Err(params.error(&format!(
            "expected exactly one nested <bsdf>, got {} (different front and back BSDFs are not supported)",
            nested.len()
        ))),
    }
}

/// Mitsuba's rule for a transmissive nested BSDF: an error unless the
/// `twosided`'s `allow_transmission` (default false) is true.
pub fn check_twosided_transmission(params: &dyn PluginParams, nested: &super::Bsdf) -> Result<()> {
    let allowed = params.boolean("allow_transmission", false)?;
    if nested.transmits() && !allowed {
        return Err(params.error("only materials without a transmission component can be nested (Mitsuba's rule; set allow_transmission to override)"));
    }
    Ok(())
}

/// M(x, y, z) = (x, y, −z).
#[inline]
pub(crate) fn flip_z(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl Material {
    /// True when a query from `wi` is mirrored (two-sided, from below).
    #[inline]
    pub(crate) fn mirrored(&self, wi: Vec3) -> bool {
        self.two_sided && wi.z < 0.0
    }

    /// `f(wi, wo)` of the inner BSDF, on the mirrored pair when mirrored.
    #[inline]
    fn query<T>(&self, wi: Vec3, wo: Vec3, f: impl FnOnce(Vec3, Vec3) -> T) -> T {
        if self.mirrored(wi) {
            f(flip_z(wi), flip_z(wo))
        } else {
            f(wi, wo)
        }
    }
}

/// The perturbation (a `normalmap` or `bumpmap` frame) is matched once,
/// outside the mirroring, so a material without one runs the plain two-sided
/// code; the perturbed queries are out of line ([`super::perturbed`]).
impl BsdfModel for Material {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        match &self.perturbation {
            None => self.query(wi, wo, |wi, wo| self.bsdf.eval(wi, wo)),
            Some(p) => self.query(wi, wo, |wi, wo| p.eval(&self.bsdf, wi, wo)),
        }
    }
    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        match &self.perturbation {
            None => self.query(wi, wo, |wi, wo| self.bsdf.pdf(wi, wo)),
            Some(p) => self.query(wi, wo, |wi, wo| p.pdf(&self.bsdf, wi, wo)),
        }
    }
    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        match &self.perturbation {
            None => self.query(wi, wo, |wi, wo| self.bsdf.eval_pdf(wi, wo)),
            Some(p) => self.query(wi, wo, |wi, wo| p.eval_pdf(&self.bsdf, wi, wo)),
        }
    }
    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        match &self.perturbation {
            None => self.sample_mirrored(wi, |wi| self.bsdf.sample(wi, u_lobe, u)),
            Some(p) => self.sample_mirrored(wi, |wi| p.sample(&self.bsdf, wi, u_lobe, u)),
        }
    }
    #[inline]
    fn albedo(&self, wi: Vec3) -> Rgb {
        let wi = if self.mirrored(wi) { flip_z(wi) } else { wi };
        match &self.perturbation {
            None => self.bsdf.albedo(wi),
            Some(p) => p.albedo(&self.bsdf, wi),
        }
    }
    #[inline]
    fn has_smooth_lobe(&self) -> bool {
        self.smooth_lobe()
    }
}

impl Material {
    /// `sample(wi)` of the inner BSDF, on the mirrored `wi` when mirrored
    /// (and the sampled direction mirrored back).
    #[inline]
    fn sample_mirrored(&self, wi: Vec3, sample: impl FnOnce(Vec3) -> Option<BsdfSample>) -> Option<BsdfSample> {
        if self.mirrored(wi) {
            sample(flip_z(wi)).map(|s| BsdfSample { wo: flip_z(s.wo), ..s })
        } else {
            sample(wi)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::local_direction as local;
    use super::*;
    use crate::bsdf::{Bsdf, Diffuse};

    #[test]
    fn diffuse_is_one_sided_and_twosided_mirrors() {
        let d = Diffuse { reflectance: Rgb::splat(0.7) };
        let one = Material::new(Bsdf::Diffuse(d), false);
        let two = Material::new(Bsdf::Diffuse(d), true);
        let below = local(150.0, 10.0);
        let below_out = local(120.0, 200.0);
        assert_eq!(one.eval(below, below_out), Rgb::ZERO);
        assert!(one.sample(below, 0.5, Vec2::splat(0.3)).is_none());
        let f = two.eval(below, below_out);
        assert!((f.x - 0.7 / std::f32::consts::PI * below_out.z.abs()).abs() < 1e-6);
        let s = two.sample(below, 0.5, Vec2::splat(0.3)).unwrap();
        assert!(s.wo.z < 0.0, "two-sided sampling from below stays below");
        assert_eq!(two.albedo(below), Rgb::splat(0.7));
        // Reciprocity: f(wi, wo)/cos θo = f(wo, wi)/cos θi.
        let (a, b) = (local(20.0, 0.0), local(70.0, 100.0));
        assert!((one.eval(a, b) / b.z - one.eval(b, a) / a.z).abs().max_element() < 1e-6);
    }
}
