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

mod aov;
mod direct;
mod mis;
mod moment;
mod opengl;
mod path;
mod path_reuse;
mod radiosity;

pub use aov::{AovIntegrator, AovKind, PreparedAov};
pub use direct::DirectIntegrator;
pub use mis::power_heuristic;
pub use moment::{srgb_to_xyz, MomentIntegrator, PreparedMoment};
pub use opengl::{gl_light_model, GlMaterial, OpenGlIntegrator, PreparedOpenGl, Shading};
use path::NoSplit;
pub use path::{estimate_ambient, AdaptiveSampling, PathIntegrator, PilotWeights};
pub use path_reuse::{PathReuse, TilePlace, TileRect};
pub use radiosity::{PreparedRadiosity, RadiosityDisplay, RadiosityIntegrator};

use crate::diagnostic::Result;
use crate::light::GlLight;
use crate::math::{Ray, Rgb};
use crate::sampling::Sampler;
use crate::scene::{GeneralKernel, RenderColor, Scene, SelectionMode};

/// The contract of every prepared integrator.
pub trait RadianceEstimator {
    /// The radiance L(x, −d) arriving at the ray's origin x along the ray
    /// (direction d), one Monte Carlo estimate drawing its random numbers
    /// from `sampler` (deterministic integrators draw none); every ray
    /// traced, camera ray included, is counted into `rays`.
    fn li<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb;
}

/// The contract of the integrators that give extra film channels
/// (arbitrary output variables, AOVs) beside the radiance: `moment`, `aov`.
pub trait AovEstimator {
    /// The channels a sample gives after R, G, B, named and ordered as
    /// Mitsuba 3.9.1's film names them.
    fn aov_names(&self) -> Vec<String>;

    /// One sample, as [`RadianceEstimator::li`] (the R, G, B), that also
    /// writes its [`aov_names`](Self::aov_names) channels into `aovs` (of that length).
    fn sample<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64, aovs: &mut [f32]) -> Rgb;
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
            Self::Moment(_) => "moment",
            Self::Aov(_) => "aov",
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
    /// Mitsuba's `moment`: nested integrators and their second moments.
    Moment(MomentIntegrator),
    /// Mitsuba's `aov`: surface data of the first hit, and nested integrators.
    Aov(AovIntegrator),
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

    /// How the integrator's light sampling picks an emitter (`path`'s and
    /// `direct`'s `emitter_selection`; nested integrators: the first one's;
    /// the others: the default).
    pub fn emitter_selection(&self) -> SelectionMode {
        match self {
            Self::Path(p) => p.emitter_selection,
            Self::Direct(d) => d.emitter_selection,
            Self::Moment(MomentIntegrator { nested, .. }) | Self::Aov(AovIntegrator { nested, .. }) => {
                nested.first().map_or_else(SelectionMode::default, |n| n.integrator.emitter_selection())
            }
            Self::OpenGl(_) | Self::Radiosity(_) => SelectionMode::default(),
        }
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
            Self::Path(i) => (Integrator::Path(*i), path_reuse::reuse_warnings(i, scene)),
            Self::Direct(i) => (Integrator::Direct(*i), Vec::new()),
            Self::OpenGl(i) => {
                refuse_emitter_textures(scene, self.name())?;
                (Integrator::OpenGl(i.prepare(scene, gl_lights)), Vec::new())
            }
            Self::Radiosity(i) => {
                refuse_emitter_textures(scene, self.name())?;
                let (view, warnings) = i.prepare(scene)?;
                (Integrator::Radiosity(view), warnings)
            }
            Self::Moment(i) => {
                let (nested, warnings) = prepare_nested(&i.nested, scene, gl_lights)?;
                (Integrator::Moment(PreparedMoment { nested }), warnings)
            }
            Self::Aov(i) => {
                let (nested, warnings) = prepare_nested(&i.nested, scene, gl_lights)?;
                (Integrator::Aov(i.prepare(scene, nested)), warnings)
            }
        })
    }
}

/// The `opengl` and `radiosity` integrators take an emitter's radiance as
/// one constant: a textured emitter (an `area` radiance or a `spot`
/// projection given as a `<texture>`) is an error at its texture.
fn refuse_emitter_textures(scene: &Scene, integrator: &str) -> Result<()> {
    match scene.emitters.iter().find_map(|e| e.texture()) {
        Some(t) => Err(crate::diagnostic::Diagnostic::at(
            t.location.clone(),
            format!(
                "the '{integrator}' integrator does not support textured emitters (an 'area' radiance or a 'spot' \
                 texture given as a <texture>); the 'path' and 'direct' integrators do"
            ),
        )),
        None => Ok(()),
    }
}

/// An integrator nested in `moment` or `aov`, with the name its channels
/// carry: its `name` attribute, or Mitsuba's `_arg_N` for the N-th unnamed
/// object nested in the parent (N counting from 0).
#[derive(Clone, Debug, PartialEq)]
pub struct NestedIntegrator<I> {
    /// The channels' prefix.
    pub name: String,
    /// The integrator.
    pub integrator: I,
}

/// Reads the `<integrator>`s nested in `props` with `build` (the loader's
/// table of integrator plugins), named as [`NestedIntegrator`] says.
pub fn nested_integrators(
    props: &crate::properties::Props,
    build: &dyn Fn(&crate::properties::SceneObject) -> Result<IntegratorSettings>,
) -> Result<Vec<NestedIntegrator<IntegratorSettings>>> {
    let mut unnamed = 0;
    let mut nested = Vec::new();
    for child in props.nested("integrator") {
        let name = child.name.clone().unwrap_or_else(|| {
            unnamed += 1;
            format!("_arg_{}", unnamed - 1)
        });
        nested.push(NestedIntegrator { name, integrator: build(&child.object)? });
    }
    Ok(nested)
}

/// Prepares nested integrators (their warnings collected).
fn prepare_nested(
    nested: &[NestedIntegrator<IntegratorSettings>],
    scene: &Scene,
    gl_lights: &[GlLight],
) -> Result<(Vec<NestedIntegrator<Integrator>>, Vec<String>)> {
    let mut warnings = Vec::new();
    let mut prepared = Vec::new();
    for n in nested {
        let (integrator, w) = n.integrator.prepare(scene, gl_lights)?;
        warnings.extend(w);
        prepared.push(NestedIntegrator { name: n.name.clone(), integrator });
    }
    Ok((prepared, warnings))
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
    /// Mitsuba's `moment`.
    Moment(PreparedMoment),
    /// Mitsuba's `aov`.
    Aov(PreparedAov),
}

impl Integrator {
    /// The Mitsuba plugin name.
    pub fn name(&self) -> &'static str {
        plugin_name!(self)
    }
}

impl AovEstimator for Integrator {
    /// Empty for the integrators that give radiance only.
    fn aov_names(&self) -> Vec<String> {
        match self {
            Integrator::Moment(i) => i.aov_names(),
            Integrator::Aov(i) => i.aov_names(),
            _ => Vec::new(),
        }
    }

    fn sample<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64, aovs: &mut [f32]) -> Rgb {
        match self {
            Integrator::Moment(i) => i.sample(scene, ray, sampler, rays, aovs),
            Integrator::Aov(i) => i.sample(scene, ray, sampler, rays, aovs),
            _ => self.li(scene, ray, sampler, rays),
        }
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
            Integrator::Moment(_) | Integrator::Aov(_) => self.radiance_without_aovs(scene, ray, sampler, rays),
        }
    }
}

impl Integrator {
    /// [`RadianceEstimator::li`] in kernel `K` ([`crate::scene::Kernel`]):
    /// the path tracer runs in a specialized kernel, the other integrators
    /// (and every integrator in the general kernel) as [`Self::li`].
    #[inline]
    pub fn li_in<K: crate::scene::Kernel, S: Sampler>(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut S,
        rays: &mut u64,
    ) -> Rgb {
        match self {
            Integrator::Path(i) if K::LAMBERT_PHONG => i.li_in::<K, S>(scene, ray, sampler, rays),
            _ => self.li(scene, ray, sampler, rays),
        }
    }

    /// The film's value of one sample in spectral mode (colour type `C`,
    /// [`crate::scene::RenderColor`]): the path's wavelengths drawn, the
    /// radiance estimated at them (the general kernel) and converted to
    /// linear sRGB ([`crate::scene::RenderColor::to_film`]).
    #[inline]
    pub fn li_spectral<S: Sampler, C>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb
    where
        C: RenderColor,
    {
        self.sample_spectral::<S, C>(scene, ray, sampler, rays, &mut [])
    }

    /// [`Self::li_spectral`] with the AOVs of `moment` and `aov` written
    /// into `aovs` ([`AovEstimator::sample`] in spectral mode).
    #[inline]
    pub fn sample_spectral<S: Sampler, C>(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut S,
        rays: &mut u64,
        aovs: &mut [f32],
    ) -> Rgb
    where
        C: RenderColor,
    {
        let wl = C::sample_wavelengths(sampler);
        self.sample_color::<S, C>(&wl, scene, ray, sampler, rays, aovs).to_film(&wl)
    }

    /// [`AovEstimator::sample`] in colour type `C` at the wavelengths `wl`
    /// (for `Rgb` the same floats as [`AovEstimator::sample`]; `path` and
    /// `direct` write no AOVs): what the `moment` and `aov` integrators
    /// nest. The RGB-only integrators go through [`RenderColor::rgb_only`].
    pub fn sample_color<S: Sampler, C: RenderColor>(
        &self,
        wl: &C::Wavelengths,
        scene: &Scene,
        ray: Ray,
        sampler: &mut S,
        rays: &mut u64,
        aovs: &mut [f32],
    ) -> C {
        match self {
            Integrator::Moment(i) => {
                i.sample_color(aovs, wl, |n, out| n.sample_color::<S, C>(wl, scene, ray, sampler, rays, out))
            }
            Integrator::Aov(i) => {
                *rays += 1;
                let hit = scene.intersect(&ray);
                let mut nested =
                    |n: &Integrator, out: &mut [f32]| n.sample_color::<S, C>(wl, scene, ray, sampler, rays, out);
                i.sample_color(scene, &ray, hit.as_ref(), aovs, wl, &mut nested)
            }
            Integrator::Path(i) if i.sample_emitters => {
                i.trace::<GeneralKernel, S, C, true, NoSplit>(scene, ray, sampler, rays, wl, &mut NoSplit)
            }
            Integrator::Path(i) => {
                i.trace::<GeneralKernel, S, C, false, NoSplit>(scene, ray, sampler, rays, wl, &mut NoSplit)
            }
            Integrator::Direct(i) => i.li_color::<S, C>(scene, ray, sampler, rays, wl),
            _ => C::rgb_only(|| self.li(scene, ray, sampler, rays)),
        }
    }

    /// True when the integrator runs per wavelength in spectral mode:
    /// `path`, `direct`, and `moment`/`aov` of them.
    pub fn runs_per_wavelength(&self) -> bool {
        match self {
            Integrator::Path(_) | Integrator::Direct(_) => true,
            Integrator::Moment(m) => m.nested.iter().all(|n| n.integrator.runs_per_wavelength()),
            Integrator::Aov(a) => a.nested_integrators().all(Integrator::runs_per_wavelength),
            Integrator::OpenGl(_) | Integrator::Radiosity(_) => false,
        }
    }

    /// The radiance of an integrator that also gives AOVs, its AOVs dropped.
    /// Out of line, so the dispatch above stays small enough to inline into
    /// the render loop (it allocates; renders take the AOVs through
    /// [`AovEstimator::sample`] instead).
    #[cold]
    #[inline(never)]
    fn radiance_without_aovs<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb {
        let mut aovs = vec![0.0; self.aov_names().len()];
        self.sample(scene, ray, sampler, rays, &mut aovs)
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::properties::Props;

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
