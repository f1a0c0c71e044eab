//! Mitsuba's `constant` emitter: uniform radiance L_e from every direction at
//! infinity. Sampled uniformly over the sphere, pdf 1/(4π) per steradian,
//! like Mitsuba. In the OpenGL model it is the global ambient.
//!
//! | Parameter  | Type        | Default | Meaning     |
//! |------------|-------------|---------|-------------|
//! | `radiance` | rgb / float / spectrum | 1 | L_e; not a texture (as in Mitsuba) |
//!
//! Irradiance proxy (for light selection): π·L_e, the irradiance on any surface.

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::geometry::{EmitterPoint, Shape, SurfaceInteraction};
use crate::math::{Rgb, PI};
use crate::properties::Props;
use crate::sampling::warp;

use super::{channel_mean, refuse_texture, EmitterHit, EmitterModel, EmitterSample, IrradianceProxy};

/// A uniform environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantLight {
    /// L_e.
    pub radiance: Rgb,
}

impl Default for ConstantLight {
    /// Radiance 1.
    fn default() -> Self {
        Self { radiance: Rgb::ONE }
    }
}

impl ConstantLight {
    /// Reads the parameters.
    pub fn from_props(props: &Props) -> Result<Self> {
        refuse_texture(props, "radiance")?;
        Ok(Self { radiance: props.emission("radiance", Self::default().radiance)? })
    }
}

impl EmitterModel for ConstantLight {
    const DELTA: bool = false;
    const ENVIRONMENT: bool = true;

    /// A uniformly distributed direction.
    #[inline]
    fn sample(&self, _shapes: &[Shape], si: &SurfaceInteraction, u: Vec2) -> Option<EmitterSample> {
        let wi = warp::sample_uniform_sphere(u);
        Some(EmitterSample {
            wi,
            radiance: self.radiance,
            pdf: warp::uniform_sphere_pdf(),
            delta: false,
            shadow_ray: si.spawn_ray_infinite(wi),
        })
    }

    fn scale(&mut self, k: f32) {
        self.radiance *= k;
    }

    /// 1/(4π) in every direction.
    #[inline]
    fn pdf(&self, _shapes: &[Shape], _reference: Vec3, _point: &EmitterPoint) -> f32 {
        warp::uniform_sphere_pdf()
    }

    /// L_e along every escaping ray.
    #[inline]
    fn eval(&self, _shapes: &[Shape], hit: &EmitterHit) -> Rgb {
        match hit {
            EmitterHit::Escaped(_) => self.radiance,
            EmitterHit::Surface(_) => Rgb::ZERO,
        }
    }

    fn irradiance_proxy(&self, _shapes: &[Shape]) -> IrradianceProxy {
        IrradianceProxy::Infinite { irradiance: PI * channel_mean(self.radiance), direction: None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::properties::with_props;

    #[test]
    fn parameters_and_their_errors() {
        assert_eq!(with_props(r#"<emitter type="constant"/>"#, ConstantLight::from_props).unwrap().radiance, Rgb::ONE);
        let xml = r#"<emitter type="constant"><rgb name="radiance" value="1, -1, 0"/></emitter>"#;
        let e = with_props(xml, ConstantLight::from_props).unwrap_err();
        assert!(e.to_string().contains("parameter 'radiance' must be non-negative"), "{e}");
    }
}
