//! Mitsuba's `directional` emitter: light from infinitely far away along one
//! direction; a surface facing it receives irradiance E. A delta emitter:
//! its sample has pdf 1 and the radiance-equivalent E; no ray can hit it.
//!
//! | Parameter    | Type        | Default  | Meaning                                   |
//! |--------------|-------------|----------|-------------------------------------------|
//! | `irradiance` | rgb / float / spectrum | 1 | E (W/m²) on a surface facing the light; not a texture (as in Mitsuba) |
//! | `direction`  | vector      | (0,0,1)  | direction the light travels               |
//! | `to_world`   | transform   | identity | or: its +z is the direction               |
//! | `ambient`, `constant_attenuation`, `linear_attenuation`, `quadratic_attenuation` | | | OpenGL-model extensions ([`super::GlParams`]; the attenuation is read and checked, a directional light has none) |
//!
//! Irradiance proxy (for light selection): E, on a surface facing it.

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::geometry::{EmitterPoint, Shape, SurfaceInteraction};
use crate::math::Rgb;
use crate::properties::Props;

use super::{
    channel_mean, delta_emitter_cannot_be_hit, refuse_texture, EmitterHit, EmitterModel, EmitterSample, GlLight,
    GlParams, GlPosition, GlSpot, IrradianceProxy,
};

/// A directional light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionalLight {
    /// Unit direction in which the light travels.
    pub direction: Vec3,
    /// Irradiance E.
    pub irradiance: Rgb,
}

impl Default for DirectionalLight {
    /// Irradiance 1 travelling along +z.
    fn default() -> Self {
        Self { direction: Vec3::Z, irradiance: Rgb::ONE }
    }
}

impl DirectionalLight {
    /// Reads the parameters, and returns the light's OpenGL stand-in (a
    /// directional light toward −direction).
    pub fn from_props(props: &Props) -> Result<(Self, GlLight)> {
        let defaults = Self::default();
        refuse_texture(props, "irradiance")?;
        let irradiance = props.emission("irradiance", defaults.irradiance)?;
        let direction = match (props.vector_opt("direction")?, props.transform_opt("to_world")?) {
            (Some(_), Some(_)) => return Err(props.error("give either 'direction' or 'to_world', not both")),
            (Some(d), None) => d,
            (None, Some(m)) => m.transform_vector3(defaults.direction.as_dvec3()),
            (None, None) => defaults.direction.as_dvec3(),
        };
        if !(direction.length() > 0.0) {
            return Err(props.error("the light direction is zero"));
        }
        let direction = direction.normalize().as_vec3();
        let gl = GlParams::from_props(props, false)?.light(GlPosition::Direction(-direction), irradiance, GlSpot::None);
        Ok((Self { direction, irradiance }, gl))
    }
}

impl EmitterModel for DirectionalLight {
    const DELTA: bool = true;
    const ENVIRONMENT: bool = false;

    /// The delta sample: wi = −direction, arriving E.
    #[inline]
    fn sample(&self, _shapes: &[Shape], si: &SurfaceInteraction, _u: Vec2) -> Option<EmitterSample> {
        let wi = -self.direction;
        Some(EmitterSample {
            wi,
            radiance: self.irradiance,
            pdf: 1.0,
            delta: true,
            shadow_ray: si.spawn_ray_infinite(wi),
        })
    }

    fn scale(&mut self, k: f32) {
        self.irradiance *= k;
    }

    delta_emitter_cannot_be_hit!();

    fn irradiance_proxy(&self, _shapes: &[Shape]) -> IrradianceProxy {
        IrradianceProxy::Infinite { irradiance: channel_mean(self.irradiance), direction: Some(-self.direction) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::tests::interaction_at;
    use crate::properties::with_props;

    #[test]
    fn sample_arrives_against_the_direction() {
        let light = DirectionalLight { direction: Vec3::new(0.0, -1.0, 0.0), irradiance: Rgb::splat(3.0) };
        let s = light.sample(&[], &interaction_at(Vec3::ZERO, Vec3::Y), Vec2::ZERO).unwrap();
        assert_eq!(s.wi, Vec3::Y);
        assert_eq!(s.radiance, Rgb::splat(3.0));
        assert!(s.delta && s.shadow_ray.tmax == f32::INFINITY);
    }

    #[test]
    fn parameters_and_their_errors() {
        let (light, gl) = with_props(r#"<emitter type="directional"/>"#, DirectionalLight::from_props).unwrap();
        assert_eq!(light, DirectionalLight::default());
        assert_eq!(gl.position, GlPosition::Direction(-Vec3::Z));
        let xml = r#"<emitter type="directional"><vector name="direction" x="0" y="0" z="-2"/></emitter>"#;
        assert_eq!(with_props(xml, DirectionalLight::from_props).unwrap().0.direction, -Vec3::Z);
        let zero = r#"<emitter type="directional"><vector name="direction" x="0" y="0" z="0"/></emitter>"#;
        let e = with_props(zero, DirectionalLight::from_props).unwrap_err();
        assert!(e.to_string().contains("the light direction is zero"), "{e}");
    }
}
