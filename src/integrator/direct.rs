//! Mitsuba's `direct` integrator: direct illumination only, from
//! `emitter_samples` light samples and `bsdf_samples` BSDF samples per hit,
//! combined with the power heuristic over the sample counts (Veach's
//! multi-sample MIS).
//!
//! | Parameter         | Type    | Default | Meaning                              |
//! |-------------------|---------|---------|--------------------------------------|
//! | `shading_samples` | integer | 1       | sets both counts below               |
//! | `emitter_samples` | integer | shading_samples | light samples per hit        |
//! | `bsdf_samples`    | integer | shading_samples | BSDF samples per hit         |
//! | `hide_emitters`   | boolean | false   | directly visible emitters appear black |
//! | `emitter_selection` | string | `spatial` | how light samples pick an emitter (extension, as `path`'s) |
//!
//! The defaults are [`DirectIntegrator::default`]'s.
//!
//! Each of the `emitter_samples` light samples is weighted by
//! 1/`emitter_samples`, delta emitters (point, spot, directional) included,
//! so the estimate is unbiased for every count. Mitsuba 3.9.1 differs here:
//! its `direct.cpp` weights a delta emitter's sample by 1
//! (`select(ds.delta, 1, mis_weight(..) * m_weight_lum)`), so its images of
//! point, spot and directional lights are `emitter_samples` times too bright
//! (its `scenes/hello.xml`, `emitter_samples` = 4, comes out 4× the analytic
//! value; with `emitter_samples` = 1 the two renderers agree).

use crate::bsdf::{BsdfModel, BsdfSample};
use crate::diagnostic::Result;
use crate::math::{Ray, Rgb};
use crate::properties::Props;
use crate::sampling::Sampler;
use crate::scene::{GeneralKernel, RenderColor, Scene, SelectionMode};

use super::mis::power_heuristic;
use super::RadianceEstimator;

/// `shading_samples`' default: the default of both sample counts.
const DEFAULT_SHADING_SAMPLES: u32 = 1;

/// Direct illumination settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectIntegrator {
    /// Light samples per hit.
    pub emitter_samples: u32,
    /// BSDF samples per hit.
    pub bsdf_samples: u32,
    /// Hide directly visible emitters.
    pub hide_emitters: bool,
    /// How light sampling picks an emitter (read by the loader into the scene).
    pub emitter_selection: SelectionMode,
}

impl Default for DirectIntegrator {
    fn default() -> Self {
        Self {
            emitter_samples: DEFAULT_SHADING_SAMPLES,
            bsdf_samples: DEFAULT_SHADING_SAMPLES,
            hide_emitters: false,
            emitter_selection: SelectionMode::default(),
        }
    }
}

impl DirectIntegrator {
    /// Reads `<integrator type="direct">`'s parameters (table above).
    pub fn from_props(props: &Props) -> Result<Self> {
        let defaults = Self::default();
        let shading = props.integer_in("shading_samples", DEFAULT_SHADING_SAMPLES as i64, 0, 1 << 16)?;
        let emitter_samples = props.integer_in("emitter_samples", shading, 0, 1 << 16)? as u32;
        let bsdf_samples = props.integer_in("bsdf_samples", shading, 0, 1 << 16)? as u32;
        let hide_emitters = props.boolean("hide_emitters", defaults.hide_emitters)?;
        let emitter_selection = SelectionMode::from_props(props)?;
        Ok(Self { emitter_samples, bsdf_samples, hide_emitters, emitter_selection })
    }
}

impl RadianceEstimator for DirectIntegrator {
    /// Radiance along `ray`.
    fn li<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb {
        self.li_color::<S, Rgb>(scene, ray, sampler, rays, &())
    }
}

impl DirectIntegrator {
    /// [`RadianceEstimator::li`] in colour type `C` at the path's
    /// wavelengths `wl` (spectral mode: [`crate::scene::RenderColor`]).
    #[inline]
    pub fn li_color<S: Sampler, C: RenderColor>(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut S,
        rays: &mut u64,
        wl: &C::Wavelengths,
    ) -> C {
        *rays += 1;
        let Some(si) = scene.intersect(&ray) else {
            return if self.hide_emitters {
                C::ZERO
            } else {
                C::emission(scene, scene.environment.unwrap_or(0), scene.environment_radiance(ray.d), wl)
            };
        };
        let mut radiance = C::ZERO;
        if !self.hide_emitters {
            if let Some((le, emitter)) = scene.surface_emission(&si) {
                radiance += C::emission(scene, emitter, le, wl);
            }
        }
        let u_mix = if scene.has_material_mixes() { sampler.next_1d() } else { 0.0 };
        let mut resolved = None;
        let material = scene.material_at(&si, u_mix, &mut resolved);
        let wi = si.shading.to_local(si.wi);
        let bsdf = C::hit_bsdf(scene, &si, material, u_mix, wl);
        let total = (self.emitter_samples + self.bsdf_samples) as f32;
        let frac_light = self.emitter_samples as f32 / total;
        let frac_bsdf = self.bsdf_samples as f32 / total;

        let selection = scene.emitter_selection_at(si.p, |d| {
            C::eval_pdf::<GeneralKernel>(material, &bsdf, wi, si.shading.to_local(d)).1
        });
        if scene.emitter_count() > 0 && material.has_smooth_lobe() {
            let weight_light = 1.0 / self.emitter_samples.max(1) as f32;
            for _ in 0..self.emitter_samples {
                let Some(light) = scene.sample_emitter(&si, &selection, sampler.next_2d()) else { continue };
                let ls = light.sample;
                let (f, bsdf_pdf) = C::eval_pdf::<GeneralKernel>(material, &bsdf, wi, si.shading.to_local(ls.wi));
                if f == C::ZERO {
                    continue;
                }
                *rays += 1;
                if scene.occluded(&ls.shadow_ray) {
                    continue;
                }
                let mis = if ls.delta { 1.0 } else { power_heuristic(ls.pdf * frac_light, bsdf_pdf * frac_bsdf) };
                radiance += f * C::emission(scene, light.emitter, ls.radiance, wl) * (mis * weight_light / ls.pdf);
            }
        }

        let weight_bsdf = 1.0 / self.bsdf_samples.max(1) as f32;
        // A Dirac lobe's direction is found by BSDF sampling alone: weight 1.
        let bsdf_mis = |bs: &BsdfSample<C>, light_pdf: f32| {
            if bs.delta {
                1.0
            } else {
                power_heuristic(bs.pdf * frac_bsdf, light_pdf * frac_light)
            }
        };
        for _ in 0..self.bsdf_samples {
            let u_lobe = sampler.next_1d();
            // Each sample is its own estimate: none has terminated wavelengths before.
            let Some(bs) = C::sample::<GeneralKernel>(material, &bsdf, wi, u_lobe, sampler.next_2d(), &mut { *wl })
            else {
                continue;
            };
            let d = si.shading.to_world(bs.wo);
            let next = si.spawn_ray(d);
            *rays += 1;
            match scene.intersect(&next) {
                Some(hit) => {
                    if let Some((le, emitter)) = scene.surface_emission(&hit) {
                        let light_pdf = scene.emitter_pdf(emitter, si.p, &hit, &selection);
                        let mis = bsdf_mis(&bs, light_pdf);
                        radiance += bs.weight * C::emission(scene, emitter, le, wl) * (mis * weight_bsdf);
                    }
                }
                None => {
                    let le = scene.environment_radiance(d);
                    if le != Rgb::ZERO {
                        let light_pdf = scene.environment_pdf(si.p, d, &selection);
                        let mis = bsdf_mis(&bs, light_pdf);
                        let le = C::emission(scene, scene.environment.unwrap_or(0), le, wl);
                        radiance += bs.weight * le * (mis * weight_bsdf);
                    }
                }
            }
        }
        radiance
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::read;
    use super::*;

    #[test]
    fn parameters_are_read() {
        let shading = read("direct", r#"<integer name="shading_samples" value="4"/>"#, DirectIntegrator::from_props);
        let defaults = DirectIntegrator::default();
        assert_eq!(shading.unwrap(), DirectIntegrator { emitter_samples: 4, bsdf_samples: 4, ..defaults });
        let split = read(
            "direct",
            r#"<integer name="shading_samples" value="4"/><integer name="bsdf_samples" value="0"/><boolean name="hide_emitters" value="true"/>"#,
            DirectIntegrator::from_props,
        );
        assert_eq!(
            split.unwrap(),
            DirectIntegrator { emitter_samples: 4, bsdf_samples: 0, hide_emitters: true, ..defaults }
        );
        let uniform =
            read("direct", r#"<string name="emitter_selection" value="uniform"/>"#, DirectIntegrator::from_props);
        assert_eq!(uniform.unwrap(), DirectIntegrator { emitter_selection: SelectionMode::Uniform, ..defaults });
        let e = read("direct", r#"<string name="emitter_selection" value="power"/>"#, DirectIntegrator::from_props);
        let message = e.unwrap_err().to_string();
        assert!(message.contains("'emitter_selection' must be one of spatial, uniform, got 'power'"), "{message}");
        let e = read("direct", r#"<integer name="emitter_samples" value="-1"/>"#, DirectIntegrator::from_props);
        assert!(e.unwrap_err().to_string().contains("'emitter_samples' must be in [0, 65536]"));
    }

    /// A point light at height d = 2 above a diffuse plane (ρ = 0.5), seen
    /// straight down: L = ρ/π · I/d² exactly, whatever `emitter_samples` is
    /// (each delta sample is the same; Mitsuba 3.9.1 would give
    /// `emitter_samples` times this, see the module comment).
    #[test]
    fn point_light_radiance_does_not_scale_with_emitter_samples() {
        let xml = r#"<scene version="3.0.0">
            <emitter type="point"><point name="position" x="0" y="0" z="2"/><float name="intensity" value="5"/></emitter>
            <shape type="rectangle"><bsdf type="diffuse"/></shape></scene>"#;
        let loaded = crate::loader::load_str(xml, std::path::Path::new("direct-test.xml"), &[]).unwrap();
        let expected = 0.5 / std::f32::consts::PI * 5.0 / 4.0;
        for emitter_samples in [1, 4, 7] {
            let integrator = DirectIntegrator { emitter_samples, bsdf_samples: 0, ..DirectIntegrator::default() };
            let mut sampler = crate::sampling::IndependentSampler::new(3);
            sampler.start_sample(glam::UVec2::ZERO, 0);
            let ray = Ray::new(glam::Vec3::new(0.0, 0.0, 4.0), glam::Vec3::NEG_Z);
            let li = integrator.li(&loaded.scene, ray, &mut sampler, &mut 0);
            for c in li.to_array() {
                assert!((c - expected).abs() <= 1e-6 * expected, "{emitter_samples} samples: {li:?} != {expected}");
            }
        }
    }
}
