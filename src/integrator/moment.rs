//! Mitsuba's `moment` integrator: renders with one or more nested
//! integrators and records, per nested integrator, the mean of its samples'
//! CIE XYZ values and their second moment, as extra film channels (AOVs).
//!
//! For the samples L₁…L_n of a pixel (RGB radiance of the nested integrator
//! i, all drawn for the same camera ray, one after the other from the same
//! sampler), with (X, Y, Z) = M·(R, G, B) the sRGB → XYZ matrix of Mitsuba's
//! `srgb_to_xyz` (D65, Rec. 709 primaries), the channels are
//!
//! - `<name>.X/Y/Z`: the mean of M·L, the image in XYZ;
//! - `m2_<name>.X/Y/Z`: the mean of (M·L)², per channel, the second moment;
//!
//! so that m2 − mean² is the variance of one sample's X, Y or Z. A nested
//! integrator's own AOVs come before its X/Y/Z (`<name>.<aov>`) and get
//! second moments too. The R, G, B channels are the first nested
//! integrator's radiance. Channel order (Mitsuba 3.9.1's film): R, G, B,
//! then the means of every nested integrator, then `m2_` of each of them in
//! the same order. An unnamed nested integrator is called `_arg_0`, `_arg_1`,
//! … (`m2__arg_0.X`), as Mitsuba's parser names it.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | (nested) | integrator | — | the integrators whose moments are recorded (one or more) |

use glam::Mat3;

use crate::diagnostic::Result;
use crate::math::{Ray, Rgb};
use crate::properties::{Props, SceneObject};
use crate::sampling::Sampler;
use crate::scene::{RenderColor, Scene};

use super::{nested_integrators, AovEstimator, Integrator, IntegratorSettings, NestedIntegrator};

/// `moment` as parsed.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MomentIntegrator {
    /// The nested integrators.
    pub nested: Vec<NestedIntegrator<IntegratorSettings>>,
}

impl MomentIntegrator {
    /// Reads `<integrator type="moment">` (table above); `build` reads a
    /// nested integrator.
    pub fn from_props(props: &Props, build: &dyn Fn(&SceneObject) -> Result<IntegratorSettings>) -> Result<Self> {
        let nested = nested_integrators(props, build)?;
        if nested.is_empty() {
            return Err(props.error("needs at least one nested <integrator>"));
        }
        Ok(Self { nested })
    }
}

/// Mitsuba's `srgb_to_xyz`: linear Rec. 709 RGB → CIE XYZ (D65 white).
pub fn srgb_to_xyz(rgb: Rgb) -> Rgb {
    // Columns of the row-major matrix in Mitsuba's include/mitsuba/core/spectrum.h.
    let m = Mat3::from_cols_array(&[
        0.412453, 0.212671, 0.019334, //
        0.357580, 0.715160, 0.119193, //
        0.180423, 0.072169, 0.950227,
    ]);
    m * rgb
}

/// `moment` prepared for a scene.
#[derive(Clone, Debug)]
pub struct PreparedMoment {
    /// The nested integrators, prepared.
    pub nested: Vec<NestedIntegrator<Integrator>>,
}

impl AovEstimator for PreparedMoment {
    /// The channel names after R, G, B (see the module doc).
    fn aov_names(&self) -> Vec<String> {
        let mut means = Vec::new();
        for n in &self.nested {
            means.extend(n.integrator.aov_names().into_iter().map(|aov| format!("{}.{aov}", n.name)));
            means.extend(["X", "Y", "Z"].map(|c| format!("{}.{c}", n.name)));
        }
        let squares: Vec<String> = means.iter().map(|m| format!("m2_{m}")).collect();
        means.extend(squares);
        means
    }

    /// One sample of every nested integrator: the first one's radiance;
    /// `aovs` gets the channels of [`aov_names`](Self::aov_names).
    fn sample<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64, aovs: &mut [f32]) -> Rgb {
        self.sample_color(aovs, &(), |n, out| n.sample_color::<S, Rgb>(&(), scene, ray, sampler, rays, out))
    }
}

impl PreparedMoment {
    /// [`AovEstimator::sample`] in colour type `C` at the wavelengths `wl`,
    /// `sample(n, out)` one sample of the nested integrator `n` writing its
    /// AOVs into `out` (spectral mode: X, Y, Z are each sample's CIE XYZ
    /// estimate, as Mitsuba's spectral variants record them).
    pub fn sample_color<C: RenderColor>(
        &self,
        aovs: &mut [f32],
        wl: &C::Wavelengths,
        mut sample: impl FnMut(&Integrator, &mut [f32]) -> C,
    ) -> C {
        let (means, squares) = aovs.split_at_mut(aovs.len() / 2);
        let mut result = C::ZERO;
        let mut offset = 0;
        for (i, n) in self.nested.iter().enumerate() {
            let own = n.integrator.aov_names().len();
            let value = sample(&n.integrator, &mut means[offset..offset + own]);
            let xyz = value.film_xyz(wl).unwrap_or_else(|| srgb_to_xyz(value.to_film(wl)));
            means[offset + own..offset + own + 3].copy_from_slice(&xyz.to_array());
            for j in offset..offset + own + 3 {
                squares[j] = means[j] * means[j];
            }
            offset += own + 3;
            if i == 0 {
                result = value;
            }
        }
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::tests::scene_with;
    use crate::integrator::RadianceEstimator;

    /// `<integrator type="moment">` around `nested`, prepared for the test scene.
    fn prepared(nested: &str) -> (crate::loader::LoadedScene, PreparedMoment) {
        let loaded = scene_with(&format!(r#"<integrator type="moment">{nested}</integrator>"#));
        match &loaded.integrator {
            Integrator::Moment(m) => {
                let m = m.clone();
                (loaded, m)
            }
            other => panic!("not a moment integrator: {other:?}"),
        }
    }

    #[test]
    fn channel_names_are_mitsubas() {
        // Checked against Mitsuba 3.9.1's film (scalar_rgb, these nestings).
        let (_, m) = prepared(r#"<integrator type="path"/>"#);
        assert_eq!(m.aov_names(), ["_arg_0.X", "_arg_0.Y", "_arg_0.Z", "m2__arg_0.X", "m2__arg_0.Y", "m2__arg_0.Z"]);
        let (_, m) = prepared(r#"<integrator type="path" name="a"/><integrator type="direct" name="b"/>"#);
        let expected =
            ["a.X", "a.Y", "a.Z", "b.X", "b.Y", "b.Z", "m2_a.X", "m2_a.Y", "m2_a.Z", "m2_b.X", "m2_b.Y", "m2_b.Z"];
        assert_eq!(m.aov_names(), expected);
        let (_, m) = prepared(r#"<integrator type="aov"><string name="aovs" value="dd:depth"/></integrator>"#);
        let expected = ["_arg_0.dd.T", "_arg_0.X", "_arg_0.Y", "_arg_0.Z", "m2__arg_0.dd.T", "m2__arg_0.X"];
        assert_eq!(m.aov_names()[..6], expected);
    }

    #[test]
    fn a_sample_is_the_nested_sample_with_its_xyz_and_squares() {
        let (loaded, m) = prepared(r#"<integrator type="path" name="a"/><integrator type="direct" name="b"/>"#);
        let ray = Ray::new(glam::Vec3::new(0.0, 0.0, 4.0), glam::Vec3::new(0.05, 0.02, -1.0).normalize());
        let mut sampler = crate::sampling::IndependentSampler::new(3);
        sampler.start_sample(glam::UVec2::ZERO, 0);
        let mut aovs = vec![0.0; 12];
        let mut rays = 0;
        let value = m.sample(&loaded.scene, ray, &mut sampler, &mut rays, &mut aovs);
        // The same sampler stream with the nested integrators alone.
        let mut alone = crate::sampling::IndependentSampler::new(3);
        alone.start_sample(glam::UVec2::ZERO, 0);
        let a = m.nested[0].integrator.li(&loaded.scene, ray, &mut alone, &mut rays);
        let b = m.nested[1].integrator.li(&loaded.scene, ray, &mut alone, &mut rays);
        assert_eq!(value, a);
        assert_eq!(aovs[0..3], srgb_to_xyz(a).to_array());
        assert_eq!(aovs[3..6], srgb_to_xyz(b).to_array());
        for j in 0..6 {
            assert_eq!(aovs[6 + j], aovs[j] * aovs[j]);
        }
        assert!(a.max_element() > 0.0 && b.max_element() > 0.0);
    }

    #[test]
    fn xyz_of_white_is_d65_and_y_is_luminance() {
        let white = srgb_to_xyz(Rgb::ONE);
        assert!((white - Rgb::new(0.950456, 1.0, 1.088754)).abs().max_element() < 1e-5, "{white}");
        assert!((srgb_to_xyz(Rgb::new(0.0, 1.0, 0.0)).y - 0.715160).abs() < 1e-7);
    }

    #[test]
    fn moment_needs_a_nested_integrator() {
        let xml = r#"<scene version="3.0.0"><integrator type="moment"/></scene>"#;
        let e = crate::loader::load_str(xml, std::path::Path::new("m.xml"), &[]).err().expect("an error");
        assert!(e.to_string().contains("m.xml:1") && e.to_string().contains("at least one nested"), "{e}");
    }
}
