//! Mitsuba's `point` emitter: an isotropic point light.
//!
//! Radiant intensity I in every direction; a surface at distance d facing
//! the light receives irradiance I/d². A delta emitter: its sample has pdf 1
//! and the radiance-equivalent I/d²; no ray can hit it.
//!
//! | Parameter   | Type        | Default  | Meaning                                 |
//! |-------------|-------------|----------|-----------------------------------------|
//! | `intensity` | rgb / float / spectrum | 1 | radiant intensity I (W/sr); not a texture (as in Mitsuba) |
//! | `position`  | point       | (0,0,0)  | where the light is                      |
//! | `to_world`  | transform   | identity | or: its translation is the position     |
//! | `ambient`, `constant_attenuation`, `linear_attenuation`, `quadratic_attenuation` | | | OpenGL-model extensions ([`super::GlParams`]) |
//!
//! Irradiance proxy (for light selection): I/d², exact on a surface facing it.

use glam::{DVec3, Vec2, Vec3};

use crate::diagnostic::Result;
use crate::geometry::{EmitterPoint, Shape, SurfaceInteraction};
use crate::math::Rgb;
use crate::properties::Props;

use super::{
    delta_emitter_cannot_be_hit, positional_delta_sample, refuse_texture, toward_position, EmitterHit, EmitterModel,
    EmitterSample, IrradianceProxy,
};
use super::{GlLight, GlParams, GlPosition, GlSpot};

/// An isotropic point light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// Position.
    pub position: Vec3,
    /// Intensity I.
    pub intensity: Rgb,
}

impl Default for PointLight {
    /// Intensity 1 at the origin.
    fn default() -> Self {
        Self { position: Vec3::ZERO, intensity: Rgb::ONE }
    }
}

impl PointLight {
    /// Reads the parameters; `offset` is the world position of the
    /// render-space origin (the light's position is moved by −offset). Also
    /// returns the light's OpenGL stand-in, positional without a cone.
    pub fn from_props(props: &Props, offset: DVec3) -> Result<(Self, GlLight)> {
        let defaults = Self::default();
        refuse_texture(props, "intensity")?;
        let intensity = props.emission("intensity", defaults.intensity)?;
        let position = match (props.point_opt("position")?, props.transform_opt("to_world")?) {
            (Some(_), Some(_)) => return Err(props.error("give either 'position' or 'to_world', not both")),
            (Some(p), None) => p,
            (None, Some(m)) => m.w_axis.truncate(),
            (None, None) => defaults.position.as_dvec3(),
        };
        let position = (position - offset).as_vec3();
        let gl = GlParams::from_props(props, false)?.light(GlPosition::Point(position), intensity, GlSpot::None);
        Ok((Self { position, intensity }, gl))
    }
}

impl EmitterModel for PointLight {
    const DELTA: bool = true;
    const ENVIRONMENT: bool = false;

    /// The delta sample toward the light: radiance-equivalent I/d².
    #[inline]
    fn sample(&self, _shapes: &[Shape], si: &SurfaceInteraction, _u: Vec2) -> Option<EmitterSample> {
        let (wi, dist2) = toward_position(self.position, si)?;
        Some(positional_delta_sample(si, self.position, wi, self.intensity / dist2))
    }

    fn scale(&mut self, k: f32) {
        self.intensity *= k;
    }

    delta_emitter_cannot_be_hit!();

    fn irradiance_proxy(&self, _shapes: &[Shape]) -> IrradianceProxy {
        IrradianceProxy::point(self.position, self.intensity)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::tests::interaction_at;
    use crate::properties::with_props;

    #[test]
    fn irradiance_falls_off_with_the_square_of_the_distance() {
        let light = PointLight { position: Vec3::new(0.0, 0.0, 2.0), intensity: Rgb::splat(8.0) };
        let si = interaction_at(Vec3::ZERO, Vec3::Z);
        let s = light.sample(&[], &si, Vec2::ZERO).unwrap();
        assert!((s.wi - Vec3::Z).length() < 1e-6);
        assert!((s.radiance - Rgb::splat(2.0)).abs().max_element() < 1e-6);
        assert!(s.delta && s.pdf == 1.0 && PointLight::DELTA);
        assert!((s.shadow_ray.at(s.shadow_ray.tmax) - light.position).length() < 1e-3);
        assert!(light.sample(&[], &interaction_at(light.position, Vec3::Z), Vec2::ZERO).is_none());
        // The proxy is the arriving irradiance itself.
        assert_eq!(light.irradiance_proxy(&[]).at(si.p), 2.0);
    }

    #[test]
    fn parameters_and_their_errors() {
        let xml = r#"<emitter type="point"><point name="position" x="1" y="2" z="3"/>
            <rgb name="intensity" value="2, 3, 4"/><float name="linear_attenuation" value="0.5"/></emitter>"#;
        let (light, gl) = with_props(xml, |p| PointLight::from_props(p, DVec3::new(1.0, 0.0, 0.0))).unwrap();
        assert_eq!(light.position, Vec3::new(0.0, 2.0, 3.0), "moved to render space");
        assert_eq!(light.intensity, Rgb::new(2.0, 3.0, 4.0));
        assert_eq!(gl.attenuation, [0.0, 0.5, 1.0]);
        assert_eq!(gl.position, GlPosition::Point(light.position));
        let (light, _) = with_props(r#"<emitter type="point"/>"#, |p| PointLight::from_props(p, DVec3::ZERO)).unwrap();
        assert_eq!(light, PointLight::default());
        let both = r#"<emitter type="point"><point name="position" x="1" y="2" z="3"/>
            <transform name="to_world"><translate x="1"/></transform></emitter>"#;
        let e = with_props(both, |p| PointLight::from_props(p, DVec3::ZERO)).unwrap_err();
        assert!(e.to_string().contains("give either 'position' or 'to_world', not both"), "{e}");
        let negative = r#"<emitter type="point"><float name="quadratic_attenuation" value="-1"/></emitter>"#;
        let e = with_props(negative, |p| PointLight::from_props(p, DVec3::ZERO)).unwrap_err();
        assert!(e.to_string().contains("'quadratic_attenuation' must be non-negative"), "{e}");
    }
}
