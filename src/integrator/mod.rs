//! Integrators: estimate the radiance arriving along a camera ray. Called once
//! per sample, so a plain enum is enough for dispatch.

mod direct;
mod mis;
mod opengl;
mod path;

pub use direct::DirectIntegrator;
pub use mis::power_heuristic;
pub use opengl::{gl_light_model, GlMaterial, OpenGlIntegrator, Shading};
pub use path::{estimate_ambient, PathIntegrator};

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
    /// The OpenGL local lighting model.
    OpenGl(OpenGlIntegrator),
}

impl Integrator {
    /// Radiance along `ray`; counts every ray traced into `rays`.
    #[inline]
    pub fn li<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb {
        match self {
            Integrator::Path(i) => i.li(scene, ray, sampler, rays),
            Integrator::Direct(i) => i.li(scene, ray, sampler, rays),
            Integrator::OpenGl(i) => i.li(scene, ray, rays),
        }
    }

    /// The integrator `name` with its default parameters (for `--integrator`).
    pub fn with_defaults(name: &str) -> Option<Self> {
        match name {
            "path" => Some(Integrator::Path(PathIntegrator::default())),
            "direct" => Some(Integrator::Direct(DirectIntegrator::default())),
            "opengl" => Some(Integrator::OpenGl(OpenGlIntegrator::default())),
            _ => None,
        }
    }

    /// The Mitsuba plugin name.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Path(_) => "path",
            Integrator::Direct(_) => "direct",
            Integrator::OpenGl(_) => "opengl",
        }
    }
}
