//! Mitsuba's `path` integrator: unidirectional path tracing with next-event
//! estimation, BSDF sampling and multiple importance sampling (power
//! heuristic) between them, and Russian roulette.
//!
//! The estimator for a path x₀…x_k: each vertex adds
//! β·f·L_e·w_light/p_light (light sampling) and, when the BSDF-sampled ray
//! hits an emitter, β·L_e·w_bsdf, with β the throughput Π f·cos/p.
//!
//! | Parameter       | Type    | Default | Meaning                                   |
//! |-----------------|---------|---------|-------------------------------------------|
//! | `max_depth`     | integer | −1      | longest path: 1 = emitters seen directly, 2 = direct light, −1 = unlimited |
//! | `rr_depth`      | integer | 5       | depth from which Russian roulette may end paths |
//! | `hide_emitters` | boolean | false   | directly visible emitters appear black     |

use crate::bsdf::BsdfModel;
use crate::math::{Ray, Rgb};
use crate::sampling::Sampler;
use crate::scene::Scene;

use super::mis::power_heuristic;

/// Path tracer settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathIntegrator {
    /// Maximum number of path segments; `u32::MAX` for unlimited.
    pub max_depth: u32,
    /// Depth at which Russian roulette starts.
    pub rr_depth: u32,
    /// Hide directly visible emitters.
    pub hide_emitters: bool,
}

impl Default for PathIntegrator {
    fn default() -> Self {
        Self { max_depth: u32::MAX, rr_depth: 5, hide_emitters: false }
    }
}

/// Russian roulette never keeps a path with probability above this (Mitsuba).
const RR_MAX_PROBABILITY: f32 = 0.95;

impl PathIntegrator {
    /// Radiance along `ray`.
    pub fn li<S: Sampler>(&self, scene: &Scene, mut ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb {
        if self.max_depth == 0 {
            return Rgb::ZERO;
        }
        let mut radiance = Rgb::ZERO;
        let mut throughput = Rgb::ONE;
        // The previous vertex and the BSDF density of the direction leaving it;
        // None for the camera vertex (no MIS for emitters seen directly).
        let mut previous: Option<(glam::Vec3, f32)> = None;
        let mut depth: u32 = 0;
        let has_emitters = scene.emitter_count() > 0;
        loop {
            *rays += 1;
            let Some(si) = scene.intersect(&ray) else {
                if !(self.hide_emitters && depth == 0) {
                    let le = scene.environment_radiance(ray.d);
                    if le != Rgb::ZERO {
                        let weight = match previous {
                            Some((p, bsdf_pdf)) => power_heuristic(bsdf_pdf, scene.environment_pdf(p, ray.d)),
                            None => 1.0,
                        };
                        radiance += throughput * le * weight;
                    }
                }
                break;
            };

            if !(self.hide_emitters && depth == 0) {
                if let Some((le, emitter)) = scene.surface_emission(&si) {
                    if le != Rgb::ZERO {
                        let weight = match previous {
                            Some((p, bsdf_pdf)) => power_heuristic(bsdf_pdf, scene.emitter_pdf(emitter, p, &si)),
                            None => 1.0,
                        };
                        radiance += throughput * le * weight;
                    }
                }
            }

            if depth + 1 >= self.max_depth {
                break;
            }

            let material = scene.material(&si);
            let wi = si.shading.to_local(si.wi);

            // Next-event estimation.
            if has_emitters {
                if let Some(light) = scene.sample_emitter(&si, sampler.next_2d()) {
                    let ls = light.sample;
                    let wo = si.shading.to_local(ls.wi);
                    let (f, bsdf_pdf) = material.eval_pdf(wi, wo);
                    if f != Rgb::ZERO {
                        *rays += 1;
                        if !scene.occluded(&ls.shadow_ray) {
                            let weight = if ls.delta { 1.0 } else { power_heuristic(ls.pdf, bsdf_pdf) };
                            radiance += throughput * f * ls.radiance * (weight / ls.pdf);
                        }
                    }
                }
            }

            // BSDF sampling.
            let u_lobe = sampler.next_1d();
            let Some(bs) = material.sample(wi, u_lobe, sampler.next_2d()) else {
                break;
            };
            throughput *= bs.weight;
            let d = si.shading.to_world(bs.wo);
            ray = si.spawn_ray(d);
            previous = Some((si.p, bs.pdf));
            depth += 1;

            let throughput_max = throughput.max_element();
            if !(throughput_max > 0.0) || !throughput_max.is_finite() {
                break;
            }
            if depth >= self.rr_depth {
                let q = throughput_max.min(RR_MAX_PROBABILITY);
                if sampler.next_1d() >= q {
                    break;
                }
                throughput /= q;
            }
        }
        radiance
    }
}
