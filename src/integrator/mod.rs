//! Integrators: estimate the radiance arriving along a camera ray. One file
//! per integrator (its math, parameter table, `from_props`, defaults, `li`
//! and tests).
//!
//! An integrator exists in two stages:
//!
//! - [`IntegratorSettings`]: as the scene file (or `--integrator`) gives
//!   it, its parameters only;
//! - [`Integrator`]: prepared for one scene by [`IntegratorSettings::prepare`]
//!   (the radiosity solve, the OpenGL lights), and the only stage that
//!   renders. An integrator that needs preparation therefore cannot be
//!   rendered unprepared.
//!
//! Every prepared integrator implements [`RadianceEstimator`]; the closed
//! enum [`Integrator`] dispatches to them by `match`, once per sample (no
//! virtual call).

mod direct;
mod mis;
mod opengl;
mod path;
mod radiosity;

pub use direct::DirectIntegrator;
pub use mis::power_heuristic;
pub use opengl::{gl_light_model, GlMaterial, OpenGlIntegrator, PreparedOpenGl, Shading};
pub use path::{estimate_ambient, PathIntegrator};
pub use radiosity::{PreparedRadiosity, RadiosityDisplay, RadiosityIntegrator};

use crate::diagnostic::Result;
use crate::light::GlLight;
use crate::math::{Ray, Rgb};
use crate::sampling::Sampler;
use crate::scene::Scene;

/// The contract of every prepared integrator.
pub trait RadianceEstimator {
    /// The radiance L(x, −d) arriving at the ray's origin x along the ray
    /// (direction d), one Monte Carlo estimate drawing its random numbers
    /// from `sampler` (deterministic integrators draw none); every ray
    /// traced, camera ray included, is counted into `rays`.
    fn li<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb;
}

/// The Mitsuba plugin name of an [`IntegratorSettings`] or [`Integrator`]
/// (their variants have the same names).
macro_rules! plugin_name {
    ($integrator:expr) => {
        match $integrator {
            Self::Path(_) => "path",
            Self::Direct(_) => "direct",
            Self::OpenGl(_) => "opengl",
            Self::Radiosity(_) => "radiosity",
        }
    };
}

/// The integrators penumbra offers, as parsed (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub enum IntegratorSettings {
    /// Mitsuba's `path`.
    Path(PathIntegrator),
    /// Mitsuba's `direct`.
    Direct(DirectIntegrator),
    /// The OpenGL local lighting model.
    OpenGl(OpenGlIntegrator),
    /// A view of a radiosity solution.
    Radiosity(RadiosityIntegrator),
}

impl IntegratorSettings {
    /// The integrator `name` with its default parameters (for `--integrator`).
    pub fn with_defaults(name: &str) -> Option<Self> {
        let all = [
            Self::Path(PathIntegrator::default()),
            Self::Direct(DirectIntegrator::default()),
            Self::OpenGl(OpenGlIntegrator::default()),
            Self::Radiosity(RadiosityIntegrator::default()),
        ];
        all.into_iter().find(|i| i.name() == name)
    }

    /// The Mitsuba plugin name.
    pub fn name(&self) -> &'static str {
        plugin_name!(self)
    }

    /// The work done once per scene before rendering: the radiosity solve,
    /// the OpenGL model's lights (`gl_lights`, the emitters' OpenGL
    /// parameters the loader read) and global ambient. Returns the
    /// renderable integrator and the warnings; path and direct need nothing.
    pub fn prepare(&self, scene: &Scene, gl_lights: &[GlLight]) -> Result<(Integrator, Vec<String>)> {
        Ok(match self {
            Self::Path(i) => (Integrator::Path(*i), Vec::new()),
            Self::Direct(i) => (Integrator::Direct(*i), Vec::new()),
            Self::OpenGl(i) => (Integrator::OpenGl(i.prepare(scene, gl_lights)), Vec::new()),
            Self::Radiosity(i) => {
                let (view, warnings) = i.prepare(scene)?;
                (Integrator::Radiosity(view), warnings)
            }
        })
    }
}

/// The integrators prepared for a scene: what renders.
#[derive(Clone, Debug)]
pub enum Integrator {
    /// Mitsuba's `path`.
    Path(PathIntegrator),
    /// Mitsuba's `direct`.
    Direct(DirectIntegrator),
    /// The OpenGL local lighting model with the scene's lights.
    OpenGl(PreparedOpenGl),
    /// A view of a radiosity solution.
    Radiosity(PreparedRadiosity),
}

impl Integrator {
    /// The Mitsuba plugin name.
    pub fn name(&self) -> &'static str {
        plugin_name!(self)
    }
}

impl RadianceEstimator for Integrator {
    #[inline]
    fn li<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb {
        match self {
            Integrator::Path(i) => i.li(scene, ray, sampler, rays),
            Integrator::Direct(i) => i.li(scene, ray, sampler, rays),
            Integrator::OpenGl(i) => i.li(scene, ray, sampler, rays),
            Integrator::Radiosity(i) => i.li(scene, ray, sampler, rays),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::loader::Props;

    /// Reads `<integrator type="plugin">body</integrator>` with `from_props`
    /// and checks that every parameter was read ([`Props::finish`]).
    pub(super) fn read<T>(plugin: &str, body: &str, from_props: impl Fn(&Props) -> Result<T>) -> Result<T> {
        let xml = format!(r#"<scene version="3.0.0"><integrator type="{plugin}">{body}</integrator></scene>"#);
        let tree = crate::loader::xml::parse_str(&xml, Path::new("integrator-test.xml"), &[])?;
        let props = Props::new(&tree.root.children[0].object);
        let value = from_props(&props)?;
        props.finish()?;
        Ok(value)
    }

    /// A small lit scene (a diffuse rectangle under a point light, one
    /// constant emitter) with `integrator`.
    pub(super) fn scene_with(integrator: &str) -> crate::loader::LoadedScene {
        let xml = format!(
            r#"<scene version="3.0.0">{integrator}
            <sensor type="perspective"><float name="fov" value="40"/>
                <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
            <emitter type="point"><point name="position" x="0" y="0" z="2"/><float name="intensity" value="5"/></emitter>
            <emitter type="constant"><rgb name="radiance" value="0.25"/></emitter>
            <shape type="rectangle"><bsdf type="diffuse"/></shape>
        </scene>"#
        );
        crate::loader::load_str(&xml, Path::new("integrator-test.xml"), &[]).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn no_parameters_give_the_defaults() {
        assert_eq!(read("path", "", PathIntegrator::from_props).unwrap(), PathIntegrator::default());
        assert_eq!(read("direct", "", DirectIntegrator::from_props).unwrap(), DirectIntegrator::default());
        assert_eq!(read("opengl", "", OpenGlIntegrator::from_props).unwrap(), OpenGlIntegrator::default());
        assert_eq!(read("radiosity", "", RadiosityIntegrator::from_props).unwrap(), RadiosityIntegrator::default());
    }

    #[test]
    fn every_integrator_prepares_to_itself_and_renders() {
        for name in ["path", "direct", "opengl", "radiosity"] {
            let settings = IntegratorSettings::with_defaults(name).unwrap();
            assert_eq!(settings.name(), name);
            let loaded = scene_with("");
            let (integrator, _) = settings.prepare(&loaded.scene, &loaded.gl_lights).unwrap();
            assert_eq!(integrator.name(), name);
            let mut sampler = crate::sampling::IndependentSampler::new(1);
            sampler.start_sample(glam::UVec2::ZERO, 0);
            let mut rays = 0;
            let ray = Ray::new(glam::Vec3::new(0.0, 0.0, 4.0), glam::Vec3::new(0.05, 0.0, -1.0).normalize());
            let li = integrator.li(&loaded.scene, ray, &mut sampler, &mut rays);
            assert!(li.is_finite() && li.max_element() > 0.0, "{name}: {li:?}");
            assert!(rays >= 1, "{name} counted no rays");
        }
        assert_eq!(IntegratorSettings::with_defaults("bdpt"), None);
    }
}
