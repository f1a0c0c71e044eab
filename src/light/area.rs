//! Mitsuba's `area` emitter: a shape's surface emits radiance L_e(uv) from
//! its front side (where the normal points), constant or a texture
//! evaluated at the point's surface uv (Mitsuba's per shape:
//! [`Shape::uv`]). Nested in a `<shape>`.
//!
//! Sampled through the shape ([`Shape::sample_direction`]: by solid angle
//! where the shape can, else by area, converted to a density per steradian
//! once, in [`crate::geometry::area_to_solid_angle`]), for a texture too:
//! its sample's L_e is the texture at the sampled point's uv
//! ([`Shape::uv_of_sample`]), found only for textured emitters. Mitsuba
//! instead samples a spatially varying radiance's uv by the texture
//! (`Texture::sample_position`) and maps it onto the shape; both estimate
//! the same integral ∫ L_e(uv(x))·G dA, with other variances.
//!
//! | Parameter  | Type        | Default | Meaning                 |
//! |------------|-------------|---------|-------------------------|
//! | `radiance` | rgb / float / spectrum / texture | 1 | emitted radiance L_e (a texture: L_e(uv)) |
//! | `ambient`, `constant_attenuation`, `linear_attenuation`, `quadratic_attenuation` | | | OpenGL-model extensions ([`super::GlParams`]) |
//!
//! Irradiance proxy (for light selection) and, in the OpenGL model, the
//! emitter itself: its far field ([`AreaLight::far_field`]), a cosine lobe
//! of intensity L̄_e·A for a flat shape, isotropic L̄_e·A/4 for any other.

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::geometry::{EmitterPoint, Shape, ShapeGeometry, SurfaceInteraction};
use crate::math::Rgb;
use crate::properties::Props;

use super::{channel_mean, BuildTexture, EmitterHit, EmitterModel, EmitterSample, EmitterTexture, IrradianceProxy};
use super::{GlLight, GlParams, GlPosition, GlSpot};

/// A diffuse area light on shape `shape`.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaLight {
    /// Index of the emitting shape.
    pub shape: u32,
    /// L_e, or the factor of `texture` (1 unless scaled).
    pub radiance: Rgb,
    /// A spatially varying radiance: L_e(uv) = radiance · texture(uv).
    pub texture: Option<EmitterTexture>,
}

impl Default for AreaLight {
    /// Radiance 1 on shape 0.
    fn default() -> Self {
        Self { shape: 0, radiance: Rgb::ONE, texture: None }
    }
}

impl AreaLight {
    /// Reads the parameters of the emitter on shape `shape` (a texture built
    /// by `build`), and its OpenGL extension parameters (for
    /// [`Self::far_field`], once the shape exists).
    pub fn from_props(props: &Props, shape: u32, build: BuildTexture) -> Result<(Self, GlParams)> {
        let texture = EmitterTexture::from_props(props, "radiance", build)?;
        let radiance = match texture {
            Some(_) => Rgb::ONE,
            None => props.emission("radiance", Self::default().radiance)?,
        };
        let gl = GlParams::from_props(props, false)?;
        Ok((Self { shape, radiance, texture }, gl))
    }

    /// L_e at a point whose surface uv is `uv()` (called only for a
    /// texture). `textured` false is the caller's guarantee that the
    /// emitter has no texture ([`Self::sample_in`]): no check is made.
    #[inline]
    fn radiance_at(&self, textured: bool, uv: impl FnOnce() -> Vec2) -> Rgb {
        match &self.texture {
            Some(t) if textured => self.textured_radiance(t, uv),
            _ => self.radiance,
        }
    }

    /// The textured case of [`Self::radiance_at`], out of line: constant
    /// emitters keep a small inlined path.
    #[inline(never)]
    fn textured_radiance(&self, t: &EmitterTexture, uv: impl FnOnce() -> Vec2) -> Rgb {
        self.radiance * t.texture.eval(uv())
    }

    /// L_e averaged over the unit uv square (a texture's mean).
    fn mean_radiance(&self) -> Rgb {
        match &self.texture {
            None => self.radiance,
            Some(t) => self.radiance * t.texture.mean(),
        }
    }

    /// The shape's far field: the area-weighted centroid, the area A and,
    /// for a flat shape (net normal ≥ 0.99·A), the unit normal it faces.
    fn far_field_geometry(shape: &Shape) -> (Vec3, f32, Option<Vec3>) {
        let area = shape.area();
        let (centroid, net_normal) = match &shape.geometry {
            ShapeGeometry::Mesh(m) => {
                let (mut c, mut n) = (Vec3::ZERO, Vec3::ZERO);
                for i in 0..m.triangles.len() {
                    let [p0, p1, p2] = m.vertices(i);
                    let a = m.triangle_area(i);
                    c += (p0 + p1 + p2) / 3.0 * a;
                    n += m.face_normal(i) * a;
                }
                (c / area.max(f32::MIN_POSITIVE), n)
            }
            ShapeGeometry::Sphere(s) => (s.center, Vec3::ZERO),
            ShapeGeometry::Disk(d) => {
                let (lo, hi) = d.bounds();
                ((lo + hi) * 0.5, d.normal * area)
            }
            ShapeGeometry::Cylinder(c) => {
                let (p0, p1) = c.end_points();
                ((p0 + p1) * 0.5, Vec3::ZERO)
            }
            ShapeGeometry::Parametric(_) | ShapeGeometry::Implicit(_) | ShapeGeometry::Revolved(_) => {
                let (lo, hi) = shape.bounds();
                ((lo + hi) * 0.5, Vec3::ZERO)
            }
        };
        let axis = (net_normal.length() > 0.99 * area).then(|| net_normal.normalize());
        (centroid, area, axis)
    }

    /// The OpenGL stand-in, its far field: a flat emitter of area A is a
    /// cosine spot (exponent 1, cutoff 90°) at its centroid with intensity
    /// L·A along its normal; any other shape (closed, curved) an isotropic
    /// point light with L·A/4 (exact for convex bodies, e.g. a sphere: L·πr²).
    pub fn far_field(&self, shape: &Shape, gl: &GlParams) -> GlLight {
        let (centroid, area, axis) = Self::far_field_geometry(shape);
        let radiance = self.mean_radiance();
        match axis {
            Some(axis) => gl.light(
                GlPosition::Point(centroid),
                radiance * area,
                GlSpot::Cone { axis, cos_cutoff: 0.0, exponent: 1.0 },
            ),
            None => gl.light(GlPosition::Point(centroid), radiance * (area / 4.0), GlSpot::None),
        }
    }
}

impl EmitterModel for AreaLight {
    const DELTA: bool = false;
    const ENVIRONMENT: bool = false;

    /// Picks a point on the shape (by solid angle where the shape can, else by
    /// area) and returns the radiance it sends toward `si`.
    #[inline]
    fn sample(&self, shapes: &[Shape], si: &SurfaceInteraction, u: Vec2) -> Option<EmitterSample> {
        self.sample_in(shapes, si, u, true)
    }

    fn scale(&mut self, k: f32) {
        self.radiance *= k;
    }

    /// The shape's density per steradian of choosing `point`.
    #[inline]
    fn pdf(&self, shapes: &[Shape], reference: Vec3, point: &EmitterPoint) -> f32 {
        shapes[self.shape as usize].pdf_direction(reference, point)
    }

    /// Radiance leaving the hit point `si` toward `si.wi`: L_e(uv) on the
    /// front side (cos θ > 0 in the shading frame, as in Mitsuba), else 0.
    #[inline]
    fn eval(&self, shapes: &[Shape], hit: &EmitterHit) -> Rgb {
        match hit {
            EmitterHit::Surface(si) => self.eval_surface(shapes, si, true),
            EmitterHit::Escaped(_) => Rgb::ZERO,
        }
    }

    /// The far field of [`Self::far_field`] with the mean radiance L̄_e over
    /// uv: a cosine lobe of intensity L̄_e·A for a flat shape, isotropic
    /// L̄_e·A/4 for any other; the radius reaches the bounding box's corners.
    fn irradiance_proxy(&self, shapes: &[Shape]) -> IrradianceProxy {
        let shape = &shapes[self.shape as usize];
        let (center, area, axis) = Self::far_field_geometry(shape);
        let (lo, hi) = shape.bounds();
        let radius = if lo.x <= hi.x { (lo - center).abs().max((hi - center).abs()).length() } else { 0.0 };
        let intensity = channel_mean(self.mean_radiance()) * if axis.is_some() { area } else { area / 4.0 };
        IrradianceProxy::Finite { center, radius, intensity, axis }
    }
}

/// The [`EmitterModel`] queries with the texture looked up only when
/// `textured` (a constant where they inline): false is for the render
/// kernels that know the scene's area lights are untextured
/// ([`crate::scene::Kernel::AREA_LIGHTS`]) and skip the check; true is the
/// general query.
impl AreaLight {
    /// [`EmitterModel::sample`].
    #[inline]
    pub fn sample_in(
        &self,
        shapes: &[Shape],
        si: &SurfaceInteraction,
        u: Vec2,
        textured: bool,
    ) -> Option<EmitterSample> {
        let shape = &shapes[self.shape as usize];
        let ps = shape.sample_direction(si.p, u)?;
        let to_light = ps.p - si.p;
        let dist = to_light.length();
        if !(dist > 0.0) {
            return None;
        }
        let wi = to_light / dist;
        if ps.n.dot(wi) >= 0.0 {
            return None; // back side of the emitter
        }
        Some(EmitterSample {
            wi,
            radiance: self.radiance_at(textured, || shape.uv_of_sample(&ps)),
            pdf: ps.pdf_solid_angle,
            delta: false,
            shadow_ray: si.spawn_ray_to(ps.p, ps.p_error, ps.n),
        })
    }

    /// [`EmitterModel::eval`] at a surface hit `si`.
    #[inline]
    pub fn eval_surface(&self, shapes: &[Shape], si: &SurfaceInteraction, textured: bool) -> Rgb {
        if si.shading.n.dot(si.wi) > 0.0 {
            self.radiance_at(textured, || shapes[si.shape as usize].uv(si.p, si.triangle, si.barycentric))
        } else {
            Rgb::ZERO
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Sphere;
    use crate::light::tests::{interaction_at, no_textures};
    use crate::math::PI;
    use crate::properties::with_props;

    fn unit_sphere_shape() -> Shape {
        let sphere = Sphere { center: Vec3::ZERO, radius: 1.0, flip_normals: false, to_object: glam::Mat3::IDENTITY };
        Shape { geometry: ShapeGeometry::Sphere(sphere), material: 0, emitter: Some(0) }
    }

    #[test]
    fn front_side_only() {
        let light = AreaLight { radiance: Rgb::splat(2.0), ..AreaLight::default() };
        let front = interaction_at(Vec3::Z, Vec3::Z);
        assert_eq!(light.eval(&[], &EmitterHit::Surface(&front)), Rgb::splat(2.0));
        let back = SurfaceInteraction { wi: -Vec3::Z, ..front };
        assert_eq!(light.eval(&[], &EmitterHit::Surface(&back)), Rgb::ZERO);
        assert_eq!(light.eval(&[], &EmitterHit::Escaped(Vec3::Z)), Rgb::ZERO);
    }

    #[test]
    fn sample_agrees_with_pdf() {
        let shapes = [unit_sphere_shape()];
        let light = AreaLight::default();
        let si = interaction_at(Vec3::new(0.0, 0.0, 3.0), -Vec3::Z);
        for k in 0..50 {
            let u = Vec2::new((k as f32 * 0.618034) % 1.0, (k as f32 * 0.414214 + 0.01) % 1.0);
            let s = light.sample(&shapes, &si, u).unwrap();
            let t = s.shadow_ray.tmax / (1.0 - crate::geometry::SHADOW_EPSILON);
            let p = s.shadow_ray.o + s.wi * t;
            let point = EmitterPoint::between(si.p, p, p.normalize());
            let pdf = light.pdf(&shapes, si.p, &point);
            assert!((pdf / s.pdf - 1.0).abs() < 1e-2, "{pdf} vs {}", s.pdf);
        }
    }

    #[test]
    fn far_field_of_a_sphere_is_a_point_light() {
        let light = AreaLight::default();
        let gl = light.far_field(&unit_sphere_shape(), &GlParams::default());
        assert_eq!(gl.position, GlPosition::Point(Vec3::ZERO));
        assert!((gl.diffuse - Rgb::splat(PI)).abs().max_element() < 1e-5, "L·πr²: {}", gl.diffuse);
        assert_eq!(gl.spot, GlSpot::None);
    }

    #[test]
    fn parameters_and_their_errors() {
        let (light, gl) =
            with_props(r#"<emitter type="area"/>"#, |p| AreaLight::from_props(p, 3, &mut no_textures)).unwrap();
        assert_eq!(light, AreaLight { shape: 3, ..AreaLight::default() });
        assert_eq!(gl, GlParams::default());
        let xml = r#"<emitter type="area"><float name="constant_attenuation" value="-0.5"/></emitter>"#;
        let e = with_props(xml, |p| AreaLight::from_props(p, 0, &mut no_textures)).unwrap_err();
        assert!(e.to_string().contains("'constant_attenuation' must be non-negative"), "{e}");
    }

    /// A scene of emitting shapes, one of each kind of sampling: a rectangle
    /// (solid angle), a cube (area: triangle, then barycentrics), a sphere
    /// (its visible cone) and a disk (area), each with `radiance` (XML).
    fn emitters_scene(radiance: &str) -> crate::loader::LoadedScene {
        let shape = |kind: &str, to_world: &str| {
            format!(
                r#"<shape type="{kind}"><transform name="to_world">{to_world}</transform>
                   <emitter type="area">{radiance}</emitter></shape>"#
            )
        };
        let xml = format!(
            r#"<scene version="3.0.0">
                 <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="16"/>
                   <integer name="height" value="12"/><rfilter type="box"/></film>
                   <transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, -1" up="0, 1, 0"/></transform>
                 </sensor>
                 {}{}{}{}
                 <shape type="rectangle"><transform name="to_world"><scale value="20"/>
                   <translate z="-6"/></transform></shape>
               </scene>"#,
            shape("rectangle", r#"<scale x="1.5" y="0.8"/><rotate x="1" angle="20"/><translate x="-1.5" z="-3"/>"#),
            shape("cube", r#"<scale value="0.4"/><rotate x="1" y="1" angle="30"/><translate x="1.2" z="-3"/>"#),
            shape("sphere", r#"<scale value="0.5"/><rotate z="1" angle="40"/><translate y="1.3" z="-3"/>"#),
            shape("disk", r#"<scale value="0.6"/><rotate y="1" angle="-25"/><translate y="-1.3" z="-3"/>"#),
        );
        crate::loader::load_str(&xml, std::path::Path::new("area-test.xml"), &[]).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The uv of a sampled point (as the emitter's sample evaluates its
    /// texture) is the uv that a ray toward that point finds there, on
    /// every kind of shape sampling.
    #[test]
    fn uv_of_a_sample_is_the_uv_a_ray_finds() {
        let scene = emitters_scene("").scene;
        let reference = Vec3::new(0.1, -0.05, 0.0);
        let mut triangles_seen = std::collections::HashSet::new();
        for shape_index in 0..4 {
            let shape = &scene.shapes[shape_index];
            for k in 0..200 {
                let u = Vec2::new((k as f32 * 0.618034 + 0.05) % 1.0, (k as f32 * 0.414214 + 0.02) % 1.0);
                let Some(ps) = shape.sample_direction(reference, u) else { continue };
                let ray = crate::math::Ray::new(reference, (ps.p - reference).normalize());
                let si = scene.intersect(&ray).unwrap();
                if si.shape as usize != shape_index || (si.p - ps.p).length() > 1e-4 {
                    continue; // the point is hidden (the cube's back faces)
                }
                let (found, sampled) = (scene.uv(&si), shape.uv_of_sample(&ps));
                assert!(
                    (found - sampled).abs().max_element() < 2e-4,
                    "shape {shape_index}, u {u}: {found} vs {sampled}"
                );
                triangles_seen.insert((shape_index, si.triangle));
            }
        }
        // Both triangles of the rectangle (sampled by solid angle), and the
        // cube's visible faces.
        assert!(triangles_seen.contains(&(0, 0)) && triangles_seen.contains(&(0, 1)), "{triangles_seen:?}");
        assert!(triangles_seen.iter().filter(|(s, _)| *s == 1).count() >= 4, "{triangles_seen:?}");
    }

    /// A texture of one constant value gives the untextured emitter's
    /// samples and hits bit for bit, and so the same image.
    #[test]
    fn a_constant_texture_is_the_constant_radiance() {
        let constant = emitters_scene(r#"<rgb name="radiance" value="0.7, 0.3, 0.2"/>"#);
        let textured = emitters_scene(
            r#"<texture type="checkerboard" name="radiance"><rgb name="color0" value="0.7, 0.3, 0.2"/>
               <rgb name="color1" value="0.7, 0.3, 0.2"/></texture>"#,
        );
        assert!(textured.scene.emitters.iter().all(|e| e.texture().is_some()));
        let si = interaction_at(Vec3::new(0.1, -0.05, 0.0), -Vec3::Z);
        for k in 0..64 {
            let u = Vec2::new((k as f32 * 0.618034) % 1.0, (k as f32 * 0.414214 + 0.01) % 1.0);
            let sample = |scene: &crate::scene::Scene| {
                let selection = scene.emitter_selection_at(si.p, |_| 1.0);
                scene.sample_emitter(&si, &selection, u).map(|s| (s.sample.wi, s.sample.radiance, s.sample.pdf))
            };
            let (a, b) = (sample(&constant.scene), sample(&textured.scene));
            assert_eq!(a, b);
        }
        let (a, _) = crate::render::render(&constant.scene, &constant.integrator, 3, 4);
        let (b, _) = crate::render::render(&textured.scene, &textured.integrator, 3, 4);
        assert!(a.image().mean().iter().all(|&m| m > 0.0));
        assert!(a.image() == b.image(), "the images differ");
    }

    /// A checkerboard radiance: a hit and a sample at the same point see
    /// the texture at that point's uv (a rectangle's uv: its local (x, y)
    /// mapped to [0, 1]²).
    #[test]
    fn hits_and_samples_see_the_texture() {
        let loaded = emitters_scene(
            r#"<texture type="checkerboard" name="radiance"><rgb name="color0" value="1, 0, 0"/>
               <rgb name="color1" value="0, 0, 1"/></texture>"#,
        );
        let scene = &loaded.scene;
        let reference = Vec3::ZERO;
        let (mut red, mut blue) = (0, 0);
        for k in 0..100 {
            let u = Vec2::new((k as f32 * 0.618034 + 0.05) % 1.0, (k as f32 * 0.414214 + 0.02) % 1.0);
            let Some(s) = scene.emitters[0].sample(&scene.shapes, &interaction_at(reference, -Vec3::Z), u) else {
                continue;
            };
            let si = scene.intersect(&crate::math::Ray::new(reference, s.wi)).unwrap();
            assert_eq!(si.shape, 0);
            let (hit, _) = scene.surface_emission(&si).unwrap();
            let uv = scene.uv(&si);
            let expected = if (uv.x.fract() > 0.5) == (uv.y.fract() > 0.5) { Rgb::X } else { Rgb::Z };
            assert_eq!(hit, expected, "uv {uv}");
            assert_eq!(s.radiance, expected, "uv {uv}");
            if expected == Rgb::X {
                red += 1
            } else {
                blue += 1
            }
        }
        assert!(red > 20 && blue > 20, "{red} red, {blue} blue");
    }
}
