//! Integrators: estimate the radiance arriving along a camera ray. Called once
//! per sample, so a plain enum is enough for dispatch.

mod direct;
mod mis;
mod path;

pub use direct::DirectIntegrator;
pub use mis::power_heuristic;
pub use path::PathIntegrator;

use crate::math::{Ray, Rgb};
use crate::sampling::Sampler;
use crate::scene::Scene;

/// The integrators penumbra offers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Mitsuba's `path`.
    Path(PathIntegrator),
    /// Mitsuba's `direct`.
    Direct(DirectIntegrator),
}

impl Integrator {
    /// Radiance along `ray`; counts every ray traced into `rays`.
    #[inline]
    pub fn li<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb {
        match self {
            Integrator::Path(i) => i.li(scene, ray, sampler, rays),
            Integrator::Direct(i) => i.li(scene, ray, sampler, rays),
        }
    }

    /// The Mitsuba plugin name.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Path(_) => "path",
            Integrator::Direct(_) => "direct",
        }
    }
}
