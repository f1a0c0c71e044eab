//! Mitsuba's `bumpmap` (`src/bsdfs/bumpmap.cpp`): a nested BSDF in a
//! shading frame tilted by the gradient of a height texture.
//!
//! At a hit with shading normal n_s (Mitsuba's shading frame, s along
//! dp/du: [`crate::math::Frame::from_normal_tangent`]), geometric normal n_g
//! and surface derivatives dp/du, dp/dv (world space), with
//! (h_u, h_v) = `scale` · ∇h the height texture's uv gradient (Mitsuba's
//! `eval_1_grad`, [`crate::texture::Bitmap::eval_1_grad`]):
//!
//! dp′/du = dp/du + n_s (h_u − n_s·dp/du),  dp′/dv = dp/dv + n_s (h_v − n_s·dp/dv),
//!
//! n′ = normalize(dp′/du × dp′/dv), negated if n′·n_g < 0, then expressed in
//! the shading frame; with `flip_invalid_normals`, mirrored to
//! (−n′_x, −n′_y, n′_z) when it faces away from wi (cos θi · (wi·n′) ≤ 0).
//! The perturbed frame is n′ with s′ = normalize(dp/du − n′(n′·dp/du)),
//! t′ = n′ × s′. (Mitsuba subtracts the local n′ from the world-space dp/du
//! here; the frame is orthonormal all the same and isotropic nested BSDFs
//! do not see s′, and penumbra does as Mitsuba does.) The nested BSDF is
//! evaluated in that frame as [`super::perturbed`] describes (side
//! condition, optional shadowing term G; the pdf and flags are the nested
//! BSDF's). A constant height gives the unperturbed normal.
//!
//! | Parameter                | Type      | Default | Meaning                                     |
//! |--------------------------|-----------|---------|---------------------------------------------|
//! | (nested)                 | `<texture>` | —     | exactly one, any name: the height (`bitmap`)|
//! | (nested)                 | `<bsdf>`  | —       | exactly one: the BSDF in the perturbed frame|
//! | `scale`                  | float     | 1       | height multiplier                           |
//! | `flip_invalid_normals`   | boolean   | true    | mirror normals facing away from wi          |
//! | `use_shadowing_function` | boolean   | true    | Estevez et al.'s shadowing term G           |
//!
//! Only a `bitmap` has a gradient in Mitsuba (other textures raise an error
//! when the gradient is asked for); penumbra refuses others at load time.

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::Frame;
use crate::params::PluginParams;

use super::perturbed::{PerturbationOptions, PerturbedFrame};

/// Mitsuba's default (the others: [`PerturbationOptions`]).
const SCALE: f64 = 1.0;

/// A `bumpmap` (its nested BSDF is the material it belongs to).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BumpMap {
    /// The height texture (index into the scene's textures; a bitmap).
    pub texture: u32,
    /// `scale`.
    pub scale: f32,
    /// `flip_invalid_normals` and `use_shadowing_function`.
    pub options: PerturbationOptions,
}

/// The differential geometry of a hit that a bump map tilts (world space).
#[derive(Clone, Copy, Debug)]
pub struct SurfaceDifferentials {
    /// Geometric normal n_g.
    pub n: Vec3,
    /// The shading frame (Mitsuba's, s along dp/du).
    pub shading: Frame,
    /// dp/du.
    pub dp_du: Vec3,
    /// dp/dv.
    pub dp_dv: Vec3,
}

impl BumpMap {
    /// Reads the table above, given the nested BSDF count and the nested
    /// textures as (index, is a bitmap).
    pub fn from_props(params: &mut dyn PluginParams, nested: usize, textures: &[(u32, bool)]) -> Result<Self> {
        if nested != 1 {
            return Err(params.error(&format!("expected exactly one nested <bsdf>, got {nested}")));
        }
        let texture = match textures {
            [(index, true)] => *index,
            [(_, false)] => {
                return Err(params.error("the height texture must be a 'bitmap' (only a bitmap has a uv gradient)"))
            }
            _ => return Err(params.error(&format!("expected exactly one nested <texture>, got {}", textures.len()))),
        };
        Ok(Self {
            texture,
            scale: params.float("scale", SCALE)? as f32,
            options: PerturbationOptions::from_props(params)?,
        })
    }

    /// The perturbed frame for the texture's uv gradient `gradient` (before
    /// `scale`) at a hit with differentials `geometry` and incident
    /// direction `wi` (in the shading frame).
    #[inline]
    pub fn frame(&self, gradient: Vec2, geometry: &SurfaceDifferentials, wi: Vec3) -> PerturbedFrame {
        let grad = gradient * self.scale;
        let ns = geometry.shading.n;
        let dp_du = geometry.dp_du + ns * (grad.x - ns.dot(geometry.dp_du));
        let dp_dv = geometry.dp_dv + ns * (grad.y - ns.dot(geometry.dp_dv));
        let mut n = dp_du.cross(dp_dv).normalize();
        if geometry.n.dot(n) < 0.0 {
            n = -n;
        }
        self.options.frame(geometry.shading.to_local(n), wi, false, geometry.dp_du)
    }
}

#[cfg(test)]
mod tests {
    use super::super::local_direction as local;
    use super::*;
    use crate::bsdf::{BsdfModel, Diffuse, RoughPlastic};
    use crate::math::Rgb;
    use crate::params::TestParams;

    fn bump(scale: f32) -> BumpMap {
        BumpMap { texture: 0, scale, options: PerturbationOptions::default() }
    }

    /// A tilted patch: shading frame from dp/du (not along a world axis).
    fn patch() -> SurfaceDifferentials {
        let n = Vec3::new(0.2, -0.3, 0.9).normalize();
        let dp_du = Vec3::new(1.5, 0.4, 0.1);
        let shading = Frame::from_normal_tangent(n, dp_du);
        SurfaceDifferentials { n, shading, dp_du, dp_dv: n.cross(dp_du) * 0.7 + Vec3::new(0.0, 0.0, 0.05) }
    }

    #[test]
    fn a_constant_height_is_the_nested_bsdf() {
        let geometry = patch();
        let p = bump(3.0).frame(Vec2::ZERO, &geometry, local(30.0, 10.0));
        assert!((p.frame.n - Vec3::Z).length() < 1e-6, "{}", p.frame.n);
        let b = Diffuse { reflectance: Rgb::splat(0.6) };
        for (wi, wo) in [(local(30.0, 10.0), local(50.0, 170.0)), (local(70.0, 250.0), local(20.0, 40.0))] {
            let (f, pdf) = p.eval_pdf(&b, wi, wo);
            let (g, q) = b.eval_pdf(wi, wo);
            assert!((f - g).abs().max_element() < 1e-6 && (pdf - q).abs() < 1e-6);
        }
    }

    #[test]
    fn perturbed_frames_are_orthonormal_and_tilt_against_the_gradient() {
        let geometry = patch();
        for gradient in [Vec2::new(0.5, 0.0), Vec2::new(-2.0, 1.0), Vec2::new(30.0, -40.0)] {
            let f = bump(1.0).frame(gradient, &geometry, Vec3::Z).frame;
            for v in [f.s, f.t, f.n] {
                assert!((v.length() - 1.0).abs() < 1e-5);
            }
            assert!(f.s.dot(f.t).abs() < 1e-5 && f.s.dot(f.n).abs() < 1e-5 && f.t.dot(f.n).abs() < 1e-5);
            assert!((f.s.cross(f.t) - f.n).length() < 1e-5, "right-handed");
            assert!(f.n.z > 0.0);
        }
        // Height rising along u tilts the normal toward −u (local −x: s is along dp/du).
        let f = bump(1.0).frame(Vec2::new(0.5, 0.0), &geometry, Vec3::Z).frame;
        assert!(f.n.x < 0.0 && f.n.y.abs() < 0.5 * f.n.x.abs(), "{}", f.n);
    }

    /// Mitsuba 3.9.1 (scalar_rgb): `bumpmap` (scale 0.3) of the 4×3 height
    /// bitmap of compare/probe_bumpmap.py around `diffuse` (0.5), with
    /// si.n = z, si.sh_frame the identity, dp/du = (2, 0, 0),
    /// dp/dv = (0.3, 1.5, 0), uv = (0.3, 0.4): `bsdf.eval` and `bsdf.pdf`.
    #[test]
    fn eval_and_pdf_match_mitsuba() {
        let texture = crate::texture::Texture::Bitmap(crate::texture::Bitmap::probe_heights());
        let geometry = SurfaceDifferentials {
            n: Vec3::Z,
            shading: Frame { s: Vec3::X, t: Vec3::Y, n: Vec3::Z },
            dp_du: Vec3::new(2.0, 0.0, 0.0),
            dp_dv: Vec3::new(0.3, 1.5, 0.0),
        };
        let diffuse = Diffuse { reflectance: Rgb::splat(0.5) };
        let gradient = texture.eval_1_grad(Vec2::new(0.3, 0.4));
        for (wi, wo, f_mitsuba, pdf_mitsuba) in [
            (Vec3::new(0.3, 0.2, 0.9327379), Vec3::new(-0.4, 0.1, 0.9110434), 0.14204602, 0.28414574),
            (
                Vec3::new(-0.6, 0.3, 0.7416198),
                Vec3::new(0.5, -0.5, std::f32::consts::FRAC_1_SQRT_2),
                0.10225415,
                0.20469698,
            ),
            (Vec3::new(0.9, 0.0, 0.435_889_9), Vec3::new(-0.3, 0.0, 0.9539392), 0.14707498, 0.29417682),
        ] {
            let (f, pdf) = bump(0.3).frame(gradient, &geometry, wi).eval_pdf(&diffuse, wi, wo);
            assert!((f.x - f_mitsuba).abs() < 2e-6, "{wi} {wo}: {} vs {f_mitsuba}", f.x);
            assert!((pdf - pdf_mitsuba).abs() < 2e-6, "{wi} {wo}: {pdf} vs {pdf_mitsuba}");
        }
    }

    /// The sampled weight is eval/pdf (with G) at the sampled direction.
    #[test]
    fn sampled_weight_is_eval_over_pdf() {
        let plastic = RoughPlastic::default();
        let geometry = patch();
        let mut rng = crate::sampling::Pcg32::new(11, 5);
        for gradient in [Vec2::new(0.8, -0.3), Vec2::new(0.0, 2.0)] {
            for theta in [15.0, 60.0, 80.0] {
                let wi = local(theta, 300.0);
                let p = bump(1.0).frame(gradient, &geometry, wi);
                crate::bsdf::perturbed::assert_weight_is_eval_over_pdf(&p, &plastic, wi, &mut rng);
            }
        }
    }

    #[test]
    fn parameters_and_errors() {
        let mut params = TestParams::default();
        assert_eq!(BumpMap::from_props(&mut params, 1, &[(4, true)]).unwrap(), BumpMap { texture: 4, ..bump(1.0) });
        let err = BumpMap::from_props(&mut params, 1, &[(4, false)]).unwrap_err().to_string();
        assert!(err.contains("must be a 'bitmap'"), "{err}");
        assert!(BumpMap::from_props(&mut params, 1, &[])
            .unwrap_err()
            .to_string()
            .contains("exactly one nested <texture>"));
        assert!(BumpMap::from_props(&mut params, 0, &[(4, true)])
            .unwrap_err()
            .to_string()
            .contains("exactly one nested <bsdf>"));
        params.floats.push(("scale", 0.02));
        assert_eq!(BumpMap::from_props(&mut params, 1, &[(4, true)]).unwrap().scale, 0.02);
    }
}
