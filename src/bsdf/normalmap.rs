//! Mitsuba's `normalmap` (`src/bsdfs/normalmap.cpp`): a nested BSDF in a
//! shading frame whose normal is read from a texture.
//!
//! At a hit with texture value c (linear RGB, usually a `bitmap` with `raw`
//! set) the perturbed normal, in the surface's shading frame (Mitsuba's:
//! s along dp/du, see [`crate::math::Frame::from_normal_tangent`]), is
//!
//! n = 2c − 1,
//!
//! mirrored to (−n_x, −n_y, n_z) when `flip_invalid_normals` is set and it
//! faces away from the incident direction (cos θi · (wi·n) ≤ 0), then
//! normalized; the perturbed frame is
//!
//! n′ = n/|n|, s′ = normalize(x − n′ n′_x), t′ = n′ × s′
//!
//! (x = (1, 0, 0), the unperturbed tangent). The nested BSDF is evaluated
//! in that frame as [`super::perturbed`] describes (side condition,
//! optional shadowing term G; the pdf and flags are the nested BSDF's). The
//! map (0.5, 0.5, 1) gives the unperturbed frame exactly.
//!
//! | Parameter                | Type     | Default | Meaning                                         |
//! |--------------------------|----------|---------|-------------------------------------------------|
//! | `normalmap`              | texture  | —       | required: the normals, as (n + 1)/2             |
//! | (nested)                 | `<bsdf>` | —       | exactly one: the BSDF in the perturbed frame    |
//! | `flip_invalid_normals`   | boolean  | true    | mirror normals facing away from wi              |
//! | `use_shadowing_function` | boolean  | true    | Estevez et al.'s shadowing term G               |
//!
//! A `twosided` around a `normalmap` mirrors queries from below before the
//! perturbation, as Mitsuba's does; a `twosided` nested inside one is
//! treated the same way.

use glam::Vec3;

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::PluginParams;

use super::perturbed::{PerturbationOptions, PerturbedFrame};

/// A `normalmap` (its nested BSDF is the material it belongs to).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalMap {
    /// The `normalmap` texture (index into the scene's textures).
    pub texture: u32,
    /// `flip_invalid_normals` and `use_shadowing_function`.
    pub options: PerturbationOptions,
}

impl NormalMap {
    /// Reads the table above; `nested` is the number of nested BSDFs.
    /// The loader then checks the texture's kind ([`Self::check_texture`]).
    pub fn from_props(params: &mut dyn PluginParams, nested: usize) -> Result<Self> {
        if nested != 1 {
            return Err(params.error(&format!("expected exactly one nested <bsdf>, got {nested}")));
        }
        let texture = params
            .texture("normalmap")?
            .ok_or_else(|| params.error("missing required parameter 'normalmap' (<texture>)"))?
            .index;
        Ok(Self { texture, options: PerturbationOptions::from_props(params)? })
    }

    /// Refuses a texture without Mitsuba's 3-channel `eval_3`
    /// (`has_color_value` false: a checkerboard, on which Mitsuba fails);
    /// a bitmap and a rawconstant have one.
    pub fn check_texture(&self, params: &dyn PluginParams, has_color_value: bool) -> Result<()> {
        if has_color_value {
            return Ok(());
        }
        Err(params.error(
            "the 'normalmap' texture must be a 'bitmap' or a 'rawconstant' (Mitsuba has no 3-channel value for others)",
        ))
    }

    /// The perturbed frame for texture value `value` and the incident
    /// direction `wi` (both in the unperturbed shading frame).
    #[inline]
    pub fn frame(&self, value: Rgb, wi: Vec3) -> PerturbedFrame {
        self.options.frame(value * 2.0 - Vec3::ONE, wi, true, Vec3::X)
    }
}

#[cfg(test)]
mod tests {
    use super::super::local_direction as local;
    use super::*;
    use crate::bsdf::microfacet::{MicrofacetDistribution, MicrofacetType};
    use crate::bsdf::{BsdfModel, Diffuse, RoughConductor, RoughPlastic};
    use crate::params::TestParams;

    fn map(flip: bool, shadowing: bool) -> NormalMap {
        NormalMap {
            texture: 0,
            options: PerturbationOptions { flip_invalid_normals: flip, use_shadowing_function: shadowing },
        }
    }

    fn anisotropic() -> RoughConductor {
        RoughConductor {
            distribution: MicrofacetDistribution::new(MicrofacetType::Ggx, 0.25, 0.05, true),
            ..RoughConductor::default()
        }
    }

    #[test]
    fn the_identity_map_is_the_nested_bsdf_exactly() {
        let p = map(true, true).frame(Rgb::new(0.5, 0.5, 1.0), local(40.0, 30.0));
        assert_eq!(p.frame, crate::math::Frame { s: Vec3::X, t: Vec3::Y, n: Vec3::Z });
        let b = anisotropic();
        for (wi, wo) in [(local(40.0, 30.0), local(55.0, 200.0)), (local(5.0, 0.0), local(80.0, 95.0))] {
            assert_eq!(p.eval(&b, wi, wo), b.eval(wi, wo));
            assert_eq!(p.pdf(&b, wi, wo), b.pdf(wi, wo));
            assert_eq!(p.eval_pdf(&b, wi, wo), b.eval_pdf(wi, wo));
            let (s, t) =
                (p.sample(&b, wi, 0.3, glam::Vec2::new(0.2, 0.7)), b.sample(wi, 0.3, glam::Vec2::new(0.2, 0.7)));
            assert_eq!(s.map(|s| (s.wo, s.pdf, s.weight)), t.map(|s| (s.wo, s.pdf, s.weight)));
        }
    }

    /// Mitsuba 3.9.1 (scalar_rgb): `normalmap` with a `rawconstant` value
    /// (0.7, 0.4, 0.9) around `diffuse` (reflectance 0.5), si.sh_frame the
    /// identity (compare/probe_shading.py), `bsdf.eval` and `bsdf.pdf` at these directions (the value
    /// is black where wo is below the perturbed frame).
    #[test]
    fn eval_and_pdf_match_mitsuba() {
        let value = Rgb::new(0.7, 0.4, 0.9);
        let diffuse = Diffuse { reflectance: Rgb::splat(0.5) };
        let cases: [(Vec3, Vec3, f32, f32); 5] = [
            (Vec3::new(0.3, 0.2, 0.9327379), Vec3::new(-0.4, 0.1, 0.9110434), 0.09511651, 0.19061278),
            (
                Vec3::new(-0.6, 0.3, 0.7416198),
                Vec3::new(0.5, -0.5, std::f32::consts::FRAC_1_SQRT_2),
                0.14888817,
                0.3006565,
            ),
            (Vec3::new(0.1, 0.1, 0.9899495), Vec3::new(-0.95, 0.0, 0.3122499), 0.0, 0.0),
            (Vec3::new(0.9, 0.0, 0.435_889_9), Vec3::new(-0.3, 0.0, 0.9539392), 0.11157703, 0.22336937),
            // wi·n < 0: the normal is flipped to (−n_x, −n_y, n_z).
            (Vec3::new(-0.9, 0.0, 0.435_889_9), Vec3::new(0.3, 0.2, 0.9327379), 0.11551713, 0.2313709),
        ];
        for (wi, wo, f_mitsuba, pdf_mitsuba) in cases {
            let p = map(true, true).frame(value, wi);
            let (f, pdf) = p.eval_pdf(&diffuse, wi, wo);
            assert!((f.x - f_mitsuba).abs() < 2e-6 * (1.0 + f_mitsuba), "{wi} {wo}: {} vs {f_mitsuba}", f.x);
            assert!((pdf - pdf_mitsuba).abs() < 2e-6 * (1.0 + pdf_mitsuba), "{wi} {wo}: {pdf} vs {pdf_mitsuba}");
        }
    }

    /// The sampled weight is eval/pdf (with G) at the sampled direction, and
    /// the sample's pdf is `pdf`, for tilted normals and several wi.
    #[test]
    fn sampled_weight_is_eval_over_pdf() {
        let plastic = RoughPlastic::default();
        let mut rng = crate::sampling::Pcg32::new(7, 3);
        for value in [Rgb::new(0.8, 0.3, 0.9), Rgb::new(0.2, 0.6, 0.7), Rgb::new(0.5, 0.5, 1.0)] {
            for theta in [10.0, 45.0, 75.0] {
                let wi = local(theta, 120.0);
                let p = map(true, true).frame(value, wi);
                crate::bsdf::perturbed::assert_weight_is_eval_over_pdf(&p, &plastic, wi, &mut rng);
            }
        }
    }

    #[test]
    fn parameters_and_errors() {
        let mut params = TestParams::default();
        let err = NormalMap::from_props(&mut params, 1).unwrap_err().to_string();
        assert!(err.contains("missing required parameter 'normalmap'"), "{err}");
        assert!(NormalMap::from_props(&mut params, 2).unwrap_err().to_string().contains("exactly one nested"));
        assert!(map(true, true).check_texture(&params, true).is_ok());
        let err = map(true, true).check_texture(&params, false).unwrap_err().to_string();
        assert!(err.contains("must be a 'bitmap' or a 'rawconstant'"), "{err}");
    }
}
