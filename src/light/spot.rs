//! Mitsuba's `spot` emitter: a point light emitting into a cone around the
//! local +z axis of `to_world`, with Mitsuba's linear angular falloff:
//!
//! falloff(θ) = 1 for θ ≤ beam_width, (cutoff − θ)/(cutoff − beam_width) for
//! beam_width < θ < cutoff, 0 beyond. Arriving irradiance:
//! I·T(uv)·falloff(θ)/d², with T an optional projected texture (1 without).
//! A delta emitter: its sample has pdf 1 and that radiance-equivalent; no
//! ray can hit it.
//!
//! The projection (Mitsuba's `direction_to_uv`): the direction ω leaving the
//! light, taken to the local frame by the inverse of `to_world` (x, y, z),
//! lands at uv = (½ + ½·x/(z·tan cutoff), ½ + ½·y/(z·tan cutoff)): the cone's
//! axis at the texture's centre, its edge at distance ½ from it in u or v
//! (the texture's square is inscribed around the cone's circle; its corners
//! lie outside the cone). The texture is looked up as on a surface
//! ([`crate::texture::Texture::eval`]: `to_uv`, Mitsuba's bitmap v flip).
//!
//! | Parameter      | Type        | Default         | Meaning                    |
//! |----------------|-------------|-----------------|----------------------------|
//! | `intensity`    | rgb / float / spectrum | 1    | intensity on the axis (W/sr); not a texture |
//! | `texture`      | texture     | none            | projected texture T (must be spatially varying: a `<texture>`) |
//! | `cutoff_angle` | float       | 20              | cone half-angle (degrees), in (0, 180] |
//! | `beam_width`   | float       | ¾·cutoff_angle  | full-intensity half-angle (degrees), in [0, cutoff_angle] |
//! | `to_world`     | transform   | identity        | position and orientation   |
//! | `spot_exponent` | float      | —               | OpenGL model: cone max(cos θ, 0)^e inside `cutoff_angle` instead of the falloff ([`super::GlParams`]) |
//! | `ambient`, `constant_attenuation`, `linear_attenuation`, `quadratic_attenuation` | | | OpenGL-model extensions ([`super::GlParams`]) |
//!
//! Irradiance proxy (for light selection): I/d², the axis's intensity in
//! every direction (the cone is not modelled: the proxy may count light
//! outside it, never miss light inside it).

use glam::{DMat3, DMat4, DVec3, Mat3, Vec2, Vec3};

use crate::diagnostic::Result;
use crate::geometry::{EmitterPoint, Shape, SurfaceInteraction};
use crate::math::Rgb;
use crate::properties::Props;

use super::{
    delta_emitter_cannot_be_hit, positional_delta_sample, refuse_texture, toward_position, BuildTexture, EmitterHit,
    EmitterModel, EmitterSample, EmitterTexture, IrradianceProxy,
};
use super::{GlLight, GlParams, GlPosition, GlSpot};

/// `cutoff_angle`'s default (degrees); `beam_width`'s is ¾ of the cutoff.
const DEFAULT_CUTOFF_DEGREES: f64 = 20.0;
/// `beam_width` = this × `cutoff_angle` unless given.
const DEFAULT_BEAM_FRACTION: f64 = 0.75;

/// A spot light.
#[derive(Clone, Debug, PartialEq)]
pub struct SpotLight {
    /// Position.
    pub position: Vec3,
    /// Unit axis of the cone (world).
    pub axis: Vec3,
    /// Intensity on the axis.
    pub intensity: Rgb,
    /// Cone half-angle (radians).
    pub cutoff: f32,
    /// Full-intensity half-angle (radians), ≤ cutoff.
    pub beam_width: f32,
    /// The projected texture, if any.
    pub projection: Option<SpotProjection>,
}

/// A spot's cone: its axis and Mitsuba's falloff.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotCone {
    /// Unit axis (world).
    pub axis: Vec3,
    /// Cone half-angle (radians).
    pub cutoff: f32,
    /// Full-intensity half-angle (radians), ≤ cutoff.
    pub beam_width: f32,
}

impl SpotCone {
    /// Mitsuba's falloff for a direction at cos θ from the axis.
    #[inline]
    pub fn falloff(&self, cos_theta: f32) -> f32 {
        if cos_theta <= self.cutoff.cos() {
            return 0.0;
        }
        if cos_theta >= self.beam_width.cos() {
            return 1.0;
        }
        let theta = cos_theta.clamp(-1.0, 1.0).acos();
        ((self.cutoff - theta) / (self.cutoff - self.beam_width)).clamp(0.0, 1.0)
    }
}

/// A spot's projected texture and the map from directions to its uv.
#[derive(Clone, Debug, PartialEq)]
pub struct SpotProjection {
    /// The texture.
    pub texture: EmitterTexture,
    /// The inverse of `to_world`'s linear part: world → local directions.
    pub to_local: Mat3,
    /// tan(cutoff): the local x/z (and y/z) of the cone's edge.
    pub uv_factor: f32,
}

impl SpotProjection {
    /// Mitsuba's `direction_to_uv` of the world direction `d` leaving the
    /// light (any length).
    #[inline]
    pub fn uv(&self, d: Vec3) -> Vec2 {
        let l = self.to_local * d;
        let k = 0.5 / (l.z * self.uv_factor);
        Vec2::new(0.5 + l.x * k, 0.5 + l.y * k)
    }
}

impl Default for SpotLight {
    /// Intensity 1 at the origin along +z, cutoff 20°, beam width 15°.
    fn default() -> Self {
        Self {
            position: Vec3::ZERO,
            axis: Vec3::Z,
            intensity: Rgb::ONE,
            cutoff: DEFAULT_CUTOFF_DEGREES.to_radians() as f32,
            beam_width: (DEFAULT_CUTOFF_DEGREES * DEFAULT_BEAM_FRACTION).to_radians() as f32,
            projection: None,
        }
    }
}

impl SpotLight {
    /// Reads the parameters (a texture built by `build`); `offset` is the
    /// world position of the render-space origin. Also returns the light's
    /// OpenGL stand-in: with `spot_exponent`, OpenGL's cone (none for a 180°
    /// cutoff), else Mitsuba's falloff.
    pub fn from_props(props: &Props, offset: DVec3, build: BuildTexture) -> Result<(Self, GlLight)> {
        let defaults = Self::default();
        refuse_texture(props, "intensity")?;
        let intensity = props.emission("intensity", defaults.intensity)?;
        let texture = EmitterTexture::from_props(props, "texture", build)?;
        if texture.is_none() && props.has("texture") {
            return Err(props
                .parameter_error("texture", "must be spatially varying (a <texture>, e.g. a bitmap), as in Mitsuba"));
        }
        let cutoff = props.float("cutoff_angle", DEFAULT_CUTOFF_DEGREES)?;
        if !(cutoff > 0.0 && cutoff <= 180.0) {
            return Err(props.error(format!("'cutoff_angle' must be in (0, 180] degrees, got {cutoff}")));
        }
        let beam = props.float("beam_width", cutoff * DEFAULT_BEAM_FRACTION)?;
        if !(beam >= 0.0 && beam <= cutoff) {
            return Err(props.error(format!("'beam_width' must be in [0, cutoff_angle = {cutoff}], got {beam}")));
        }
        let m = DMat4::from_translation(-offset) * props.transform("to_world")?;
        let axis = m.transform_vector3(defaults.axis.as_dvec3());
        if !(axis.length() > 0.0) {
            return Err(props.error("'to_world' collapses the spot direction"));
        }
        let cutoff = cutoff.to_radians() as f32;
        let projection = texture.map(|texture| SpotProjection {
            texture,
            to_local: DMat3::from_mat4(m).inverse().as_mat3(),
            uv_factor: cutoff.tan(),
        });
        let spot = Self {
            position: m.w_axis.truncate().as_vec3(),
            axis: axis.normalize().as_vec3(),
            intensity,
            cutoff,
            beam_width: beam.to_radians() as f32,
            projection,
        };
        let gl = GlParams::from_props(props, true)?;
        let cone = match gl.spot_exponent {
            Some(_) if cutoff >= 180.0 => GlSpot::None,
            Some(exponent) => GlSpot::Cone { axis: spot.axis, cos_cutoff: spot.cutoff.cos(), exponent },
            None => GlSpot::Mitsuba(spot.cone()),
        };
        let gl = gl.light(GlPosition::Point(spot.position), intensity, cone);
        Ok((spot, gl))
    }

    /// What the OpenGL model keeps of the light: its cone.
    pub fn cone(&self) -> SpotCone {
        SpotCone { axis: self.axis, cutoff: self.cutoff, beam_width: self.beam_width }
    }

    /// Mitsuba's falloff for a direction at cos θ from the axis
    /// ([`SpotCone::falloff`]).
    #[inline]
    pub fn falloff(&self, cos_theta: f32) -> f32 {
        self.cone().falloff(cos_theta)
    }
}

impl EmitterModel for SpotLight {
    const DELTA: bool = true;
    const ENVIRONMENT: bool = false;

    /// The delta sample toward the light: I·T(uv)·falloff(θ)/d², None
    /// outside the cone.
    #[inline]
    fn sample(&self, _shapes: &[Shape], si: &SurfaceInteraction, _u: Vec2) -> Option<EmitterSample> {
        let (wi, dist2) = toward_position(self.position, si)?;
        let falloff = self.falloff(self.axis.dot(-wi));
        if falloff <= 0.0 {
            return None;
        }
        let intensity = match &self.projection {
            None => self.intensity,
            Some(p) => self.intensity * p.texture.texture.eval(p.uv(-wi)),
        };
        Some(positional_delta_sample(si, self.position, wi, intensity * (falloff / dist2)))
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
    use crate::light::tests::{interaction_at, no_textures};
    use crate::properties::with_props;

    #[test]
    fn falloff_is_mitsubas_linear_ramp() {
        let spot = SpotLight { cutoff: 0.4, beam_width: 0.2, ..SpotLight::default() };
        assert_eq!(spot.falloff(1.0), 1.0);
        assert_eq!(spot.falloff(0.19f32.cos()), 1.0);
        assert!((spot.falloff(0.3f32.cos()) - 0.5).abs() < 1e-4);
        assert_eq!(spot.falloff(0.41f32.cos()), 0.0);
        assert_eq!(spot.falloff(-1.0), 0.0);
    }

    #[test]
    fn sample_is_inside_the_cone_only() {
        let spot = SpotLight { position: Vec3::new(0.0, 0.0, 2.0), axis: -Vec3::Z, ..SpotLight::default() };
        let below = spot.sample(&[], &interaction_at(Vec3::ZERO, Vec3::Z), Vec2::ZERO).unwrap();
        assert!((below.radiance - Rgb::splat(0.25)).abs().max_element() < 1e-6);
        assert!(below.delta && below.pdf == 1.0);
        let aside = interaction_at(Vec3::new(2.0, 0.0, 0.0), Vec3::Z);
        assert!(spot.sample(&[], &aside, Vec2::ZERO).is_none(), "45° is outside a 20° cone");
    }

    #[test]
    fn parameters_and_their_errors() {
        let (spot, gl) =
            with_props(r#"<emitter type="spot"/>"#, |p| SpotLight::from_props(p, DVec3::ZERO, &mut no_textures))
                .unwrap();
        assert_eq!(spot, SpotLight::default());
        assert_eq!(gl.spot, GlSpot::Mitsuba(spot.cone()));
        let xml = r#"<emitter type="spot"><float name="cutoff_angle" value="30"/>
            <float name="spot_exponent" value="4"/>
            <transform name="to_world"><translate x="3"/></transform></emitter>"#;
        let (spot, gl) =
            with_props(xml, |p| SpotLight::from_props(p, DVec3::new(1.0, 0.0, 0.0), &mut no_textures)).unwrap();
        assert_eq!(spot.position, Vec3::new(2.0, 0.0, 0.0));
        assert_eq!(spot.beam_width, 22.5f64.to_radians() as f32);
        assert!(matches!(gl.spot, GlSpot::Cone { exponent, .. } if exponent == 4.0));
        for (xml, message) in [
            (r#"<float name="cutoff_angle" value="0"/>"#, "'cutoff_angle' must be in (0, 180] degrees, got 0"),
            (r#"<float name="beam_width" value="25"/>"#, "'beam_width' must be in [0, cutoff_angle = 20], got 25"),
            (r#"<transform name="to_world"><scale value="0"/></transform>"#, "collapses the spot direction"),
            (r#"<float name="spot_exponent" value="-1"/>"#, "'spot_exponent' must be ≥ 0"),
        ] {
            let text = format!(r#"<emitter type="spot">{xml}</emitter>"#);
            let e = with_props(&text, |p| SpotLight::from_props(p, DVec3::ZERO, &mut no_textures)).unwrap_err();
            assert!(e.to_string().contains(message), "{e}");
        }
    }

    /// A 16×16 ramp (R = x/15, G = y/15, B = ¼; bilinear, clamped): its
    /// value gives the uv it is looked up at.
    fn ramp() -> crate::texture::Texture {
        use crate::texture::{Bitmap, FilterType, WrapMode};
        let texels = (0..256).map(|i| Rgb::new((i % 16) as f32 / 15.0, (i / 16) as f32 / 15.0, 0.25)).collect();
        crate::texture::Texture::Bitmap(Bitmap::new(16, 16, texels, FilterType::Bilinear, WrapMode::Clamp))
    }

    /// The projected texture at the axis, near the cone's edge in ±x and +y
    /// (clamped ends of the ramp, and the falloff) and inside: I·T(uv)·
    /// falloff/d² as Mitsuba 3.9.1's `spot.sample_direction` gives it
    /// (scalar_rgb, `mi.load_dict` of the same spot with the same ramp as
    /// an `mi.Bitmap`, `raw`, at points 2.5 from the light).
    #[test]
    fn projection_is_mitsubas() {
        let xml = r#"<emitter type="spot"><rgb name="intensity" value="2"/>
            <float name="cutoff_angle" value="30"/><float name="beam_width" value="20"/>
            <texture type="bitmap" name="texture"><string name="filename" value="ramp.exr"/></texture>
            <transform name="to_world"><lookat origin="0.5, 3, 1" target="0.3, 0, 0.8" up="1, 0, 0"/></transform>
            </emitter>"#;
        let (spot, _) = with_props(xml, |p| SpotLight::from_props(p, DVec3::ZERO, &mut |_| Ok(ramp()))).unwrap();
        #[rustfmt::skip]
        let mitsuba: [(&str, [f64; 3], [f64; 3]); 6] = [
            ("axis", [0.334069192, 0.511037469, 0.834069192], [0.159999982, 0.159999982, 0.0799999908]),
            ("edge +x", [0.355438769, 0.913217604, -0.369102418], [0.0192004796, 0.00960023981, 0.0048001199]),
            ("edge +y", [1.57999206, 0.750305712, 0.850020409], [0.00960012991, 0.019200258, 0.00480006449]),
            ("edge -x", [0.355438769, 0.749945223, 2.0799799], [0.0, 0.00960023794, 0.00480011897]),
            ("mid", [0.755643547, 0.601161242, 0.344089597], [0.220580637, 0.211026385, 0.0800000057]),
            ("ramp", [1.27098727, 0.636838913, 1.26655066], [0.0631384104, 0.16780448, 0.0480000973]),
        ];
        for (name, p, expected) in mitsuba {
            let s = spot.sample(&[], &interaction_at(DVec3::from_array(p).as_vec3(), Vec3::Z), Vec2::ZERO).unwrap();
            let expected = DVec3::from_array(expected).as_vec3();
            let error = (s.radiance - expected).abs().max_element();
            // The edges' falloff, (cutoff − θ)/(cutoff − beam) at 2% of the
            // cutoff, loses digits to cancellation in f32.
            assert!(error < 2e-4 * expected.max_element(), "{name}: {} vs Mitsuba {expected}", s.radiance);
        }
        let projection = spot.projection.as_ref().unwrap();
        assert_eq!(projection.uv(spot.axis), Vec2::splat(0.5));
    }

    /// A texture of one constant value c with intensity I gives the samples
    /// of the untextured spot of intensity I·c bit for bit.
    #[test]
    fn a_constant_texture_is_the_constant_intensity() {
        let c = Rgb::new(0.7, 0.3, 0.2);
        let checkerboard = crate::texture::Checkerboard { color0: c, color1: c, ..Default::default() };
        let xml = |intensity: &str, texture: &str| {
            format!(
                r#"<emitter type="spot"><rgb name="intensity" value="{intensity}"/>{texture}
                <transform name="to_world"><lookat origin="0, 0, 2" target="0.1, 0, 0" up="0, 1, 0"/></transform>
                </emitter>"#
            )
        };
        let texture = r#"<texture type="checkerboard" name="texture"/>"#;
        let build = &mut |_: &std::sync::Arc<crate::properties::SceneObject>| {
            Ok(crate::texture::Texture::Checkerboard(checkerboard))
        };
        let (textured, _) = with_props(&xml("3", texture), |p| SpotLight::from_props(p, DVec3::ZERO, build)).unwrap();
        let intensity = Rgb::splat(3.0) * c;
        let value = format!("{}, {}, {}", intensity.x, intensity.y, intensity.z);
        let (plain, _) =
            with_props(&xml(&value, ""), |p| SpotLight::from_props(p, DVec3::ZERO, &mut no_textures)).unwrap();
        assert!(plain.projection.is_none() && textured.projection.is_some());
        for k in 0..50 {
            let p = Vec3::new((k % 7) as f32 * 0.1 - 0.3, (k / 7) as f32 * 0.1 - 0.3, 0.0);
            let a = plain.sample(&[], &interaction_at(p, Vec3::Z), Vec2::ZERO).map(|s| (s.wi, s.radiance));
            let b = textured.sample(&[], &interaction_at(p, Vec3::Z), Vec2::ZERO).map(|s| (s.wi, s.radiance));
            assert_eq!(a, b, "{p}");
        }
    }

    #[test]
    fn textures_where_mitsuba_refuses_them() {
        for (xml, message) in [
            (r#"<rgb name="texture" value="0.5"/>"#, "'texture' must be spatially varying"),
            (r#"<texture type="checkerboard" name="intensity"/>"#, "'intensity' cannot be spatially varying"),
        ] {
            let text = format!(r#"<emitter type="spot">{xml}</emitter>"#);
            let e = with_props(&text, |p| SpotLight::from_props(p, DVec3::ZERO, &mut no_textures)).unwrap_err();
            assert!(e.to_string().contains(message), "{e}");
        }
    }
}
