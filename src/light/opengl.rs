//! Light sources of the OpenGL local lighting model (fixed-function
//! `glLight`), derived from the scene's emitters for the `opengl` integrator.
//!
//! Each light contributes, at a point with unit normal n and unit eye vector v,
//!
//! att·spot·[ambient_l·ambient_m + max(l·n, 0)·diffuse_l·diffuse_m
//!           + max(h·n, 0)^shininess·specular_l·specular_m]
//!
//! with l the unit vector to the light, h = normalize(l + v),
//! att = 1/(k0 + k1·d + k2·d²) for positional lights (1 for directional), and
//! the spot factor below. The specular term is 0 where l·n ≤ 0 (as in OpenGL).
//!
//! Mapping from Mitsuba emitters (extension parameters on the emitter:
//! `constant_attenuation` k0, `linear_attenuation` k1, `quadratic_attenuation`
//! k2, default (0, 0, 1), the physical inverse-square law; `spot_exponent`;
//! `ambient` = ambient_l, default 0):
//! * `point` (intensity I): positional, diffuse_l = specular_l = I.
//! * `spot`: positional with a cone: with `spot_exponent` e, OpenGL's
//!   spot = max(−l·axis, 0)^e inside `cutoff_angle`, 0 outside (cutoff 180 =
//!   no cone); without it, Mitsuba's own falloff, so the physical mapping holds.
//! * `directional` (irradiance E): directional, diffuse_l = specular_l = E.
//! * `area` on a flat shape: its far field, a cosine spot (e = 1, cutoff 90°)
//!   at the centroid with I = L·A along the normal; on a sphere: a point light
//!   at the centre with I = L·πr². The area emitter also gives emission_m.
//! * `constant`: the global ambient, added to the integrator's `ambient`;
//!   `envmap`: its mean radiance, likewise.
//!
//! # Extension parameters ([`GlParams`]; on `area`, `point`, `spot`, `directional`)
//!
//! | Parameter               | Type        | Default | Meaning                                  |
//! |-------------------------|-------------|---------|------------------------------------------|
//! | `ambient`               | rgb / float | 0       | ambient_l                                |
//! | `constant_attenuation`  | float       | 0       | k0 (≥ 0)                                 |
//! | `linear_attenuation`    | float       | 0       | k1 (≥ 0)                                 |
//! | `quadratic_attenuation` | float       | 1       | k2 (≥ 0); k0, k1, k2 not all 0           |
//! | `spot_exponent`         | float       | —       | `spot` only: OpenGL's cone exponent e ≥ 0 (absent: Mitsuba's falloff) |

use glam::Vec3;

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::properties::Props;

use super::SpotCone;

/// Where a light is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GlPosition {
    /// A positional light (w = 1).
    Point(Vec3),
    /// A directional light (w = 0): the unit vector *toward* the light.
    Direction(Vec3),
}

/// A light's cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GlSpot {
    /// No cone (OpenGL cutoff 180°).
    None,
    /// OpenGL's cone: max(−l·axis, 0)^exponent inside the cutoff, else 0.
    Cone {
        /// Unit axis.
        axis: Vec3,
        /// cos(cutoff).
        cos_cutoff: f32,
        /// Spot exponent.
        exponent: f32,
    },
    /// Mitsuba's spot falloff (linear in angle between beam width and cutoff).
    Mitsuba(SpotCone),
}

/// One OpenGL light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlLight {
    /// Position or direction.
    pub position: GlPosition,
    /// ambient_l.
    pub ambient: Rgb,
    /// diffuse_l.
    pub diffuse: Rgb,
    /// specular_l.
    pub specular: Rgb,
    /// (k0, k1, k2).
    pub attenuation: [f32; 3],
    /// Cone.
    pub spot: GlSpot,
}

impl GlLight {
    /// Unit vector from `p` to the light and the distance (∞ for directional).
    #[inline]
    pub fn direction_from(&self, p: Vec3) -> (Vec3, f32) {
        match self.position {
            GlPosition::Point(q) => {
                let d = q - p;
                let dist = d.length();
                (if dist > 0.0 { d / dist } else { Vec3::Z }, dist)
            }
            GlPosition::Direction(d) => (d, f32::INFINITY),
        }
    }

    /// att = 1/(k0 + k1·d + k2·d²) for positional lights, 1 for directional
    /// ones (and 0 where the denominator is not positive).
    #[inline]
    pub fn attenuation_at(&self, dist: f32) -> f32 {
        match self.position {
            GlPosition::Direction(_) => 1.0,
            GlPosition::Point(_) => {
                let [k0, k1, k2] = self.attenuation;
                let denom = k0 + k1 * dist + k2 * dist * dist;
                if denom > 0.0 && denom.is_finite() {
                    1.0 / denom
                } else {
                    0.0
                }
            }
        }
    }

    /// The spot factor for the unit vector `l` from the point to the light.
    #[inline]
    pub fn spot_at(&self, l: Vec3) -> f32 {
        match self.spot {
            GlSpot::None => 1.0,
            GlSpot::Cone { axis, cos_cutoff, exponent } => {
                let c = (-l).dot(axis);
                if c < cos_cutoff {
                    0.0
                } else if exponent == 0.0 {
                    1.0
                } else {
                    c.max(0.0).powf(exponent)
                }
            }
            GlSpot::Mitsuba(s) => s.falloff((-l).dot(s.axis)),
        }
    }
}

/// The OpenGL extension parameters of an emitter (table above).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlParams {
    /// ambient_l.
    pub ambient: Rgb,
    /// (k0, k1, k2).
    pub attenuation: [f32; 3],
    /// OpenGL's spot exponent (`spot` only); None: Mitsuba's falloff.
    pub spot_exponent: Option<f32>,
}

impl Default for GlParams {
    /// No ambient, the inverse-square law, no OpenGL cone.
    fn default() -> Self {
        Self { ambient: Rgb::ZERO, attenuation: [0.0, 0.0, 1.0], spot_exponent: None }
    }
}

impl GlParams {
    /// Reads the parameters (`spot_exponent` only when `spot`).
    pub fn from_props(props: &Props, spot: bool) -> Result<Self> {
        let defaults = Self::default();
        let ambient = props.emission("ambient", defaults.ambient)?;
        let mut attenuation = [0.0f32; 3];
        for (k, name) in ["constant_attenuation", "linear_attenuation", "quadratic_attenuation"].iter().enumerate() {
            let v = props.float(name, defaults.attenuation[k] as f64)?;
            if v < 0.0 {
                return Err(props.error(format!("'{name}' must be non-negative, got {v}")));
            }
            attenuation[k] = v as f32;
        }
        if attenuation == [0.0; 3] {
            return Err(props.error("the attenuation coefficients cannot all be 0"));
        }
        let spot_exponent = if spot {
            match props.float_opt("spot_exponent")? {
                Some(e) if e < 0.0 => return Err(props.error(format!("'spot_exponent' must be ≥ 0, got {e}"))),
                e => e.map(|e| e as f32),
            }
        } else {
            defaults.spot_exponent
        };
        Ok(Self { ambient, attenuation, spot_exponent })
    }

    /// The OpenGL light at `position` with diffuse_l = specular_l = `intensity`.
    pub fn light(&self, position: GlPosition, intensity: Rgb, spot: GlSpot) -> GlLight {
        GlLight {
            position,
            ambient: self.ambient,
            diffuse: intensity,
            specular: intensity,
            attenuation: self.attenuation,
            spot,
        }
    }
}
