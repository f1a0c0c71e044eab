//! Mitsuba's `mesh_attribute` texture: an attribute of the mesh that is hit
//! (e.g. its `vertex_color`), as a texture.
//!
//! value = scale · a(hit), with a the mesh's attribute `name` at the hit
//! ([`crate::geometry::TriangleMesh::eval_attribute`]): a vertex attribute
//! interpolated with the hit's barycentrics, v₀·b₀ + (v₁·b₁ + v₂·b₂), a face
//! attribute constant per face. As a colour (Mitsuba's `eval`) a 1-channel
//! attribute is a grey and a 3-channel one a colour; as a float (`eval_1`:
//! roughness, blend weights, opacity) it must have 1 channel. The mesh keeps
//! only the attributes its textures name; the loader checks each name and
//! channel count against the mesh it is on (errors as Mitsuba's, see
//! [`crate::geometry::AttributeRequest`]).
//!
//! | Parameter | Type   | Default | Meaning                                                        |
//! |-----------|--------|---------|----------------------------------------------------------------|
//! | `name`    | string | —       | the attribute, `vertex_…` or `face_…` (e.g. `vertex_color`)    |
//! | `scale`   | float  | 1.0     | factor on the attribute's value                                |

use glam::Vec2;

use crate::diagnostic::Result;
use crate::geometry::TriangleMesh;
use crate::math::Rgb;
use crate::params::PluginParams;

/// `scale`'s default.
const DEFAULT_SCALE: f64 = 1.0;

/// Where a texture is looked up: the hit's uv and, for `mesh_attribute`,
/// the mesh, triangle and barycentrics of the hit.
#[derive(Clone, Copy, Debug)]
pub struct TextureHit<'a> {
    /// Surface coordinates (before any `to_uv`).
    pub uv: Vec2,
    /// The mesh hit, if the shape is a mesh.
    pub mesh: Option<&'a TriangleMesh>,
    /// The triangle hit in it.
    pub triangle: u32,
    /// Barycentrics (b₁, b₂) of the hit in that triangle.
    pub barycentric: Vec2,
}

impl TextureHit<'_> {
    /// A lookup by uv alone (no mesh: a `mesh_attribute` texture gives 0).
    pub fn at_uv(uv: Vec2) -> Self {
        Self { uv, mesh: None, triangle: 0, barycentric: Vec2::ZERO }
    }
}

/// The `mesh_attribute` texture.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshAttributeTexture {
    /// The attribute's name (`vertex_…` or `face_…`).
    pub name: String,
    /// The scene's id of `name`, which meshes key their attributes by (set
    /// by the loader).
    pub attribute: u32,
    /// `scale`.
    pub scale: f32,
}

impl MeshAttributeTexture {
    /// Reads the parameters of the table above; `attribute` is the scene's
    /// id of the name, assigned by the loader. As in Mitsuba, the name must
    /// contain `vertex_` or `face_`.
    pub fn from_props(params: &dyn PluginParams) -> Result<Self> {
        if !params.is_string("name") {
            return Err(params.error("missing required parameter 'name' (<string>): the attribute, e.g. vertex_color"));
        }
        let name = params.string("name", "")?;
        if !name.contains("vertex_") && !name.contains("face_") {
            return Err(params.error(&format!(
                "invalid mesh attribute name: must start with either \"vertex_\" or \"face_\" but was \"{name}\""
            )));
        }
        let scale = params.float("scale", DEFAULT_SCALE)? as f32;
        Ok(Self { name, attribute: 0, scale })
    }

    /// scale · a(hit) as a colour (0 where the hit is not on a mesh that
    /// keeps the attribute, as Mitsuba's vectorized variants give).
    #[inline]
    pub fn eval(&self, hit: &TextureHit) -> Rgb {
        match hit.mesh.and_then(|m| m.eval_attribute(self.attribute, hit.triangle, hit.barycentric)) {
            Some(a) => a * self.scale,
            None => Rgb::ZERO,
        }
    }

    /// scale · a(hit) of a 1-channel attribute.
    #[inline]
    pub fn eval_1(&self, hit: &TextureHit) -> f32 {
        match hit.mesh.and_then(|m| m.eval_attribute(self.attribute, hit.triangle, hit.barycentric)) {
            Some(a) => a.x * self.scale,
            None => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::MeshAttribute;
    use crate::params::TestParams;
    use glam::Vec3;

    /// Mitsuba's test mesh (src/textures/tests/test_mesh_attribute.py): the
    /// unit square as triangles (0, 1, 2), (1, 3, 2), with its attributes.
    fn square() -> TriangleMesh {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
        let mut mesh = TriangleMesh::new(positions, None, None, vec![[0, 1, 2], [1, 3, 2]], false);
        let attribute = |name: &str, channels, values: &[f32]| MeshAttribute {
            name: name.to_owned(),
            channels,
            values: values.to_vec(),
        };
        mesh.attributes = vec![
            (0, attribute("vertex_mono", 1, &[1.0, 2.0, 3.0, 4.0])),
            (1, attribute("vertex_color", 3, &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0])),
            (2, attribute("face_mono", 1, &[0.0, 1.0])),
            (3, attribute("face_color", 3, &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0])),
        ];
        mesh
    }

    fn texture(attribute: u32, scale: f32) -> MeshAttributeTexture {
        MeshAttributeTexture { name: String::new(), attribute, scale }
    }

    fn hit(mesh: &TriangleMesh, triangle: u32, b1: f32, b2: f32) -> TextureHit<'_> {
        TextureHit { uv: Vec2::ZERO, mesh: Some(mesh), triangle, barycentric: Vec2::new(b1, b2) }
    }

    /// At each vertex of each triangle, a vertex attribute is exactly the
    /// vertex's value.
    #[test]
    fn vertex_attributes_are_exact_at_the_vertices() {
        let mesh = square();
        let colors = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for (k, (b1, b2)) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)].into_iter().enumerate() {
                let v = tri[k] as usize;
                let h = hit(&mesh, t as u32, b1, b2);
                assert_eq!(texture(1, 1.0).eval(&h), colors[v], "triangle {t} vertex {v}");
                assert_eq!(texture(0, 1.0).eval_1(&h), (v + 1) as f32, "triangle {t} vertex {v}");
                assert_eq!(texture(0, 1.0).eval(&h), Rgb::splat((v + 1) as f32), "a grey");
            }
        }
    }

    /// Between the vertices: Mitsuba's bilinear values on the square
    /// (its test: vertex_color at (u, v) is (u, v, 0); vertex_mono is the
    /// bilinear interpolation of 1, 2, 3, 4, which is linear on each
    /// triangle here), with `scale`.
    #[test]
    fn vertex_attributes_interpolate_with_the_barycentrics() {
        let mesh = square();
        for (u, v) in [(0.3f32, 0.4f32), (0.5, 0.5), (0.2, 0.1), (0.9, 0.6)] {
            // The triangle holding (u, v) and the barycentrics there.
            let (t, b1, b2) = if u + v <= 1.0 { (0, u, v) } else { (1, u + v - 1.0, 1.0 - u) };
            let h = hit(&mesh, t, b1, b2);
            let c = texture(1, 2.0).eval(&h);
            assert!((c - Vec3::new(2.0 * u, 2.0 * v, 0.0)).abs().max_element() < 1e-6, "({u}, {v}): {c}");
            let mono = (1.0 - v) * (1.0 * (1.0 - u) + 2.0 * u) + v * (3.0 * (1.0 - u) + 4.0 * u);
            assert!((texture(0, 1.0).eval_1(&h) - mono).abs() < 1e-6, "({u}, {v})");
        }
    }

    /// A face attribute is the face's value anywhere on it.
    #[test]
    fn face_attributes_are_constant_per_face() {
        let mesh = square();
        for t in 0..2u32 {
            for (b1, b2) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (0.2, 0.3), (0.5, 0.5)] {
                let h = hit(&mesh, t, b1, b2);
                assert_eq!(texture(3, 1.0).eval(&h), Vec3::new(0.0, 0.0, t as f32));
                assert_eq!(texture(2, 0.5).eval_1(&h), 0.5 * t as f32);
            }
        }
    }

    /// Off a mesh, or on a mesh without the attribute: 0.
    #[test]
    fn no_mesh_or_no_attribute_gives_zero() {
        let mesh = square();
        assert_eq!(texture(1, 1.0).eval(&TextureHit::at_uv(Vec2::new(0.5, 0.5))), Rgb::ZERO);
        assert_eq!(texture(9, 1.0).eval_1(&hit(&mesh, 0, 0.2, 0.2)), 0.0);
    }

    #[test]
    fn parameters_as_mitsuba_reads_them() {
        let mut params = TestParams::default();
        params.strings.push(("name", "vertex_color"));
        params.floats.push(("scale", 0.5));
        let t = MeshAttributeTexture::from_props(&params).unwrap();
        assert_eq!((t.name.as_str(), t.scale), ("vertex_color", 0.5));
        let e = MeshAttributeTexture::from_props(&TestParams::default()).unwrap_err().to_string();
        assert!(e.contains("missing required parameter 'name'"), "{e}");
        let mut params = TestParams::default();
        params.strings.push(("name", "color"));
        let e = MeshAttributeTexture::from_props(&params).unwrap_err().to_string();
        assert!(e.contains("must start with either \"vertex_\" or \"face_\" but was \"color\""), "{e}");
    }
}
