//! Emitters: the closed set of light sources, each sampled from a reference
//! point with a density per steradian (or as a delta), and evaluated where a
//! ray finds it.
//!
//! One file per Mitsuba plugin (`area`, `point`, `spot`, `directional`,
//! `constant`, `envmap`), each with its parameter table, `from_props` (the
//! one place that reads its parameters), its [`EmitterModel`] methods and its
//! tests; [`opengl`](GlLight) holds the OpenGL-model extension parameters
//! every finite emitter accepts. [`Emitter`] is the closed enum the
//! integrators call: a `match` per call, no virtual dispatch.

mod area;
mod constant;
mod directional;
mod envmap;
mod opengl;
mod point;
mod spot;

pub use area::AreaLight;
pub use constant::ConstantLight;
pub use directional::DirectionalLight;
pub use envmap::{EnvMap, EnvMapError, EnvMapLight};
pub use opengl::{GlLight, GlParams, GlPosition, GlSpot};
pub use point::PointLight;
pub use spot::{SpotCone, SpotLight, SpotProjection};

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::diagnostic::{Diagnostic, Location, Result};
use crate::geometry::{EmitterPoint, Shape, SurfaceInteraction};
use crate::math::{Ray, Rgb};
use crate::properties::{Props, SceneObject};
use crate::texture::Texture;

/// The loader's builder of a `<texture>` object (nested or referenced), for
/// an emitter's `from_props`.
pub type BuildTexture<'a> = &'a mut dyn FnMut(&Arc<SceneObject>) -> Result<Texture>;

/// A texture on an emitter (Mitsuba's spatially varying `area` radiance and
/// `spot` projection), shared by the emitter's copies, with where the scene
/// gives it (for the integrators that refuse it).
#[derive(Clone, Debug)]
pub struct EmitterTexture {
    /// The texture, evaluated at uv as [`Texture::eval`] does.
    pub texture: Arc<Texture>,
    /// Where the scene gives it.
    pub location: Location,
}

impl PartialEq for EmitterTexture {
    /// The same texture object at the same place.
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.texture, &other.texture) && self.location == other.location
    }
}

impl EmitterTexture {
    /// The `<texture>` (nested or `<ref>`) in the slot `name` of an emitter,
    /// built by `build`; None when the slot holds anything else (a value, a
    /// `<spectrum>`), which the emitter reads as a constant.
    pub fn from_props(props: &Props, name: &'static str, build: BuildTexture) -> Result<Option<Self>> {
        let Some(child) = props.texture_child(name) else { return Ok(None) };
        let texture = build(&child.object)?;
        // Emitters look textures up by uv alone, and meshes load only the
        // attributes their materials ask for: refused rather than black.
        if texture.mesh_attribute().is_some() {
            return Err(Diagnostic::at(
                child.location.clone(),
                format!(
                    "a 'mesh_attribute' texture as '{name}' of an emitter is not supported (only in BSDF parameters)"
                ),
            ));
        }
        Ok(Some(Self { texture: Arc::new(texture), location: child.location.clone() }))
    }
}

/// Mitsuba's refusal of a texture where an emitter takes a constant
/// spectrum (`point`'s and `spot`'s `intensity`, `constant`'s `radiance`,
/// `directional`'s `irradiance`): an error at the texture.
pub fn refuse_texture(props: &Props, name: &'static str) -> Result<()> {
    match props.texture_child(name) {
        Some(child) => Err(Diagnostic::at(
            child.location.clone(),
            format!(
                "{}: '{name}' cannot be spatially varying (a <texture>), as in Mitsuba: give an <rgb>, a <float> \
                 or a <spectrum>",
                props.describe()
            ),
        )),
        None => Ok(()),
    }
}

/// A light sample as seen from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct EmitterSample {
    /// Unit direction from the reference point toward the emitter (world).
    pub wi: Vec3,
    /// Radiance arriving along `wi` (for delta emitters: the arriving
    /// intensity-equivalent, e.g. I/d², so that `radiance / pdf` with pdf = 1
    /// is the estimate).
    pub radiance: Rgb,
    /// Density per steradian of `wi` (1 for delta emitters).
    pub pdf: f32,
    /// A point or direction light: no BSDF sampling can find it.
    pub delta: bool,
    /// The shadow ray to test for visibility.
    pub shadow_ray: Ray,
}

/// What a ray found of an emitter: a point on its surface (area emitters)
/// or nothing, leaving the scene in a unit direction (environments).
#[derive(Clone, Copy, Debug)]
pub enum EmitterHit<'a> {
    /// The ray hit an emitting surface at `si`; the radiance sought leaves
    /// it toward `si.wi`.
    Surface(&'a SurfaceInteraction),
    /// The ray escaped the scene in this unit (world) direction.
    Escaped(Vec3),
}

/// The contract of every emitter, with the same arguments for all of them.
///
/// Measures: `sample` returns a direction with a density **per steradian**
/// at the reference point, and `pdf` is that density for a given point on the
/// emitter. A delta emitter (point, spot, directional: [`Self::DELTA`]) has
/// no density: its sample carries pdf 1 and the arriving radiance-equivalent
/// (e.g. I/d²), so that `radiance / pdf` is the estimate either way, and its
/// `pdf` is 0 (no ray can find it). Areas are converted to solid angle once,
/// in [`crate::geometry::area_to_solid_angle`].
pub trait EmitterModel {
    /// True when no ray can hit the emitter (only light sampling finds it).
    const DELTA: bool;
    /// True for emitters at infinity that an escaping ray sees.
    const ENVIRONMENT: bool;

    /// Samples light arriving at `si` from two random numbers `u` (the
    /// emitter's shape, if any, is `shapes[..]`). None when no light arrives
    /// (behind the emitter, outside a cone, a black map).
    fn sample(&self, shapes: &[Shape], si: &SurfaceInteraction, u: Vec2) -> Option<EmitterSample>;

    /// Density per steradian with which [`Self::sample`] from `reference`
    /// produces the direction toward `point` on the emitter (for environment
    /// emitters only `point.direction` matters); 0 for delta emitters.
    fn pdf(&self, shapes: &[Shape], reference: Vec3, point: &EmitterPoint) -> f32;

    /// Radiance that a ray finds: L_e leaving the surface point (of
    /// `shapes[..]`) toward the ray's origin, or arriving along the escaped
    /// direction; 0 where the emitter cannot be seen this way (always for
    /// delta emitters).
    fn eval(&self, shapes: &[Shape], hit: &EmitterHit) -> Rgb;

    /// A rough model of the irradiance the emitter gives a point, for
    /// choosing among emitters ([`crate::scene::EmitterSelection`]).
    fn irradiance_proxy(&self, shapes: &[Shape]) -> IrradianceProxy;

    /// Multiplies the emitted radiance (or intensity, irradiance) by `k`.
    fn scale(&mut self, k: f32);
}

/// How much light an emitter gives a point p, roughly: the irradiance on a
/// surface facing it, ignoring occlusion and what the surface does with it.
/// Light selection only uses the ratios between emitters, so this needs to be
/// cheap and of the right order, never exact; it must be > 0 wherever the
/// emitter can light p.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IrradianceProxy {
    /// An emitter around `center` within `radius`: E(p) ≈ I(ω)/max(d², radius²),
    /// d = |p − center|, ω = (p − center)/d, with I(ω) = `intensity` (W/sr
    /// per channel, averaged over the channels) when `axis` is None, and
    /// `intensity`·max(0, ω·axis) for a flat one-sided emitter facing `axis`
    /// (its far field: a cosine lobe, 0 behind its plane, where it cannot
    /// light p).
    Finite {
        /// Centre.
        center: Vec3,
        /// Distance from `center` within which the emitter lies.
        radius: f32,
        /// Intensity I (on `axis` for a flat emitter).
        intensity: f32,
        /// Unit normal of a flat one-sided emitter.
        axis: Option<Vec3>,
    },
    /// An emitter at infinity: the same irradiance E everywhere.
    Infinite {
        /// E, averaged over the channels.
        irradiance: f32,
        /// The unit direction toward it, for a directional light.
        direction: Option<Vec3>,
    },
}

impl IrradianceProxy {
    /// An isotropic point of intensity `intensity` at `position`: E = I/d².
    pub fn point(position: Vec3, intensity: Rgb) -> Self {
        IrradianceProxy::Finite { center: position, radius: 0.0, intensity: channel_mean(intensity), axis: None }
    }

    /// E(p) (the variants' formulas), in [0, f32::MAX]: 0 where the model
    /// says the emitter cannot light p, never NaN or ∞.
    #[inline]
    pub fn at(&self, p: Vec3) -> f32 {
        let e = match *self {
            IrradianceProxy::Finite { center, radius, intensity, axis } => {
                let to_p = p - center;
                let d2 = to_p.length_squared();
                let lobe = match axis {
                    // max(0, ω·axis) = max(0, (p − c)·axis)/d.
                    Some(axis) => (to_p.dot(axis) / d2.sqrt()).max(0.0),
                    None => 1.0,
                };
                intensity * lobe / d2.max(radius * radius).max(f32::MIN_POSITIVE)
            }
            IrradianceProxy::Infinite { irradiance, .. } => irradiance,
        };
        if e > 0.0 {
            e.min(f32::MAX)
        } else {
            0.0
        }
    }
}

/// The mean of a colour's channels, clamped at 0: > 0 whenever some channel
/// is (the proxies' scalar).
pub fn channel_mean(c: Rgb) -> f32 {
    (c.element_sum() / 3.0).max(0.0)
}

/// The closed set of emitters.
#[derive(Clone, Debug)]
pub enum Emitter {
    /// `area`, attached to a shape.
    Area(AreaLight),
    /// `point`.
    Point(PointLight),
    /// `spot`.
    Spot(SpotLight),
    /// `directional`.
    Directional(DirectionalLight),
    /// `constant`: uniform environment.
    Constant(ConstantLight),
    /// `envmap`: environment from a latitude-longitude image.
    EnvMap(EnvMapLight),
}

/// `$body` with `$l` bound to the variant's light and `$T` to its type, for
/// each variant of [`Emitter`]: one `match`, no virtual call.
macro_rules! dispatch {
    ($self:expr, $l:ident, $T:ident => $body:expr) => {
        dispatch!(@arms $self, $l, $T, $body; Area AreaLight, Point PointLight, Spot SpotLight,
            Directional DirectionalLight, Constant ConstantLight, EnvMap EnvMapLight)
    };
    (@arms $self:expr, $l:ident, $T:ident, $body:expr; $($variant:ident $light:ident),*) => {
        match $self {
            $(Emitter::$variant($l) => {
                type $T = $light;
                $body
            })*
        }
    };
}

/// [`EmitterModel::pdf`] and [`EmitterModel::eval`] of a delta emitter: no
/// ray can find it, so both are 0.
macro_rules! delta_emitter_cannot_be_hit {
    () => {
        #[inline]
        fn pdf(&self, _shapes: &[Shape], _reference: Vec3, _point: &EmitterPoint) -> f32 {
            0.0
        }

        #[inline]
        fn eval(&self, _shapes: &[Shape], _hit: &EmitterHit) -> Rgb {
            Rgb::ZERO
        }
    };
}
use delta_emitter_cannot_be_hit;

impl Emitter {
    /// Samples light arriving at `si` using two random numbers
    /// ([`EmitterModel::sample`]).
    #[inline]
    pub fn sample(&self, shapes: &[Shape], si: &SurfaceInteraction, u: Vec2) -> Option<EmitterSample> {
        dispatch!(self, l, _T => l.sample(shapes, si, u))
    }

    /// Multiplies the emitted radiance (or intensity, irradiance) by `k`.
    pub fn scale(&mut self, k: f32) {
        dispatch!(self, l, _T => l.scale(k))
    }

    /// True for point, spot and directional lights (found only by light
    /// sampling).
    #[inline]
    pub fn is_delta(&self) -> bool {
        dispatch!(self, _l, T => T::DELTA)
    }

    /// True for emitters at infinity that a missed ray sees.
    #[inline]
    pub fn is_environment(&self) -> bool {
        dispatch!(self, _l, T => T::ENVIRONMENT)
    }

    /// Radiance seen along a ray that escapes the scene in direction `d`
    /// (environment emitters only, else 0).
    #[inline]
    pub fn eval_environment(&self, d: Vec3) -> Rgb {
        self.eval(&[], &EmitterHit::Escaped(d))
    }

    /// Radiance a ray finds ([`EmitterModel::eval`]).
    #[inline]
    pub fn eval(&self, shapes: &[Shape], hit: &EmitterHit) -> Rgb {
        dispatch!(self, l, _T => l.eval(shapes, hit))
    }

    /// The emitter's texture, if it has one (an `area` radiance, a `spot`
    /// projection).
    pub fn texture(&self) -> Option<&EmitterTexture> {
        match self {
            Emitter::Area(l) => l.texture.as_ref(),
            Emitter::Spot(l) => l.projection.as_ref().map(|p| &p.texture),
            _ => None,
        }
    }

    /// Density per steradian with which [`Self::sample`] from `reference`
    /// produces the direction toward `point` on the emitter
    /// ([`EmitterModel::pdf`]).
    #[inline]
    pub fn pdf_direction(&self, shapes: &[Shape], reference: Vec3, point: &EmitterPoint) -> f32 {
        dispatch!(self, l, _T => l.pdf(shapes, reference, point))
    }

    /// A rough model of its irradiance, for light selection
    /// ([`EmitterModel::irradiance_proxy`]).
    pub fn irradiance_proxy(&self, shapes: &[Shape]) -> IrradianceProxy {
        dispatch!(self, l, _T => l.irradiance_proxy(shapes))
    }
}

/// The delta sample of a light at `position` seen from `si`: the unit
/// direction wi toward it and the squared distance d² (None at d = 0).
#[inline]
fn toward_position(position: Vec3, si: &SurfaceInteraction) -> Option<(Vec3, f32)> {
    let to_light = position - si.p;
    let dist2 = to_light.length_squared();
    if !(dist2 > 0.0) {
        return None;
    }
    Some((to_light / dist2.sqrt(), dist2))
}

/// A delta sample arriving at `si` from `position` along `wi` with
/// radiance-equivalent `radiance`.
#[inline]
fn positional_delta_sample(si: &SurfaceInteraction, position: Vec3, wi: Vec3, radiance: Rgb) -> EmitterSample {
    EmitterSample { wi, radiance, pdf: 1.0, delta: true, shadow_ray: si.spawn_ray_to(position, Vec3::ZERO, wi) }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::math::Frame;

    /// A surface point `p` with normal `n` (tight error bounds).
    pub(crate) fn interaction_at(p: Vec3, n: Vec3) -> SurfaceInteraction {
        SurfaceInteraction {
            t: 1.0,
            p,
            p_error: Vec3::splat(1e-7),
            n,
            shading: Frame::from_normal(n),
            wi: n,
            shape: 0,
            triangle: 0,
            barycentric: Vec2::ZERO,
        }
    }

    /// A texture builder for emitters that must not ask for one.
    pub(crate) fn no_textures(object: &Arc<SceneObject>) -> Result<Texture> {
        Err(Diagnostic::new(format!("unexpected texture {}", object.plugin_type)))
    }

    /// The enum's dispatch answers what each plugin answers, and the kinds
    /// agree with the samples' `delta` flags.
    #[test]
    fn dispatch_agrees_with_the_plugins() {
        let si = interaction_at(Vec3::ZERO, Vec3::Z);
        let emitters = [
            Emitter::Point(PointLight { position: Vec3::new(0.0, 0.0, 1.0), intensity: Rgb::ONE }),
            Emitter::Spot(SpotLight { position: Vec3::new(0.0, 0.0, 1.0), axis: -Vec3::Z, ..SpotLight::default() }),
            Emitter::Directional(DirectionalLight { direction: -Vec3::Z, irradiance: Rgb::ONE }),
            Emitter::Constant(ConstantLight::default()),
        ];
        for e in &emitters {
            let s = e.sample(&[], &si, Vec2::new(0.3, 0.6)).unwrap();
            assert_eq!(s.delta, e.is_delta(), "{e:?}");
            let point = EmitterPoint::escaped(s.wi);
            let pdf = e.pdf_direction(&[], Vec3::ZERO, &point);
            if e.is_delta() {
                assert_eq!(pdf, 0.0);
                assert_eq!(e.eval_environment(s.wi), Rgb::ZERO);
            } else {
                assert!((pdf - s.pdf).abs() < 1e-6, "{e:?}: {pdf} vs {}", s.pdf);
                assert_eq!(e.eval_environment(s.wi), s.radiance);
            }
            assert_eq!(e.is_environment(), matches!(e, Emitter::Constant(_)));
            let mut scaled = e.clone();
            scaled.scale(2.0);
            let s2 = scaled.sample(&[], &si, Vec2::new(0.3, 0.6)).unwrap();
            assert_eq!(s2.radiance, s.radiance * 2.0);
            let p = Vec3::new(0.1, 0.2, 0.3);
            let (e1, e2) = (e.irradiance_proxy(&[]).at(p), scaled.irradiance_proxy(&[]).at(p));
            assert!(e1 > 0.0 && e2 == 2.0 * e1, "{e:?}: {e1} {e2}");
        }
    }
}
