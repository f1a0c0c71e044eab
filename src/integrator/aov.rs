//! Mitsuba's `aov` integrator: arbitrary output variables, what the camera
//! ray's first hit is (its distance, position, normals, texture coordinates,
//! indices, albedo), as extra film channels, plus the images of nested
//! integrators.
//!
//! `aovs` is a comma-separated list of `name:type` pairs. Each type gives
//! the channels below (named `name.<channel>`), read at the first surface the
//! camera ray x + t·d (unit d) hits; a ray that hits nothing gives 0 in every
//! channel. Values are Mitsuba's, in Mitsuba's world space:
//!
//! | type | channels | value |
//! |---|---|---|
//! | `depth` | T | t − t_near: the hit's distance from the ray's start on the near plane (Mitsuba starts camera rays there: t_near = near_clip/cos θ) |
//! | `position` | X, Y, Z | the hit point in world space |
//! | `uv` | U, V | texture coordinates |
//! | `geo_normal` | X, Y, Z | unit geometric normal (the shape's orientation, not turned toward the ray) |
//! | `sh_normal` | X, Y, Z | unit shading normal |
//! | `albedo` | R, G, B | the material's diffuse reflectance |
//! | `prim_index` | I | index of the triangle hit in its mesh, as Mitsuba merges meshes (below); 0 for analytic shapes |
//! | `shape_index` | I | 1 + the shape's index in Mitsuba's scene: the shapes that are not meshes in file order, then the meshes, those with the same BSDF and emitter merged into one; 0 for no hit |
//!
//! (`dp_du`, `dp_dv`, `duv_dx`, `duv_dy` are not supported. penumbra splits
//! a `rectangle` into triangles along the other diagonal than Mitsuba's, so
//! its `prim_index` differs; meshes from files agree.) Each nested
//! integrator `name` adds its image as `name.R/G/B` and an alpha `name.A`
//! (1 where the ray hits a surface, or, for `path`, everywhere when the
//! scene has a visible environment), its own AOVs as `name.<aov>`, and the
//! first one's image is the film's R, G, B (black without one). Channel
//! order as Mitsuba 3.9.1's film: R, G, B, every nested integrator's
//! R, G, B, A, the nested integrators' AOVs, then `aovs` in the order given.
//! Per pixel the film holds each channel's mean over the pixel's samples,
//! so a pixel that an edge crosses holds a blend (integer AOVs become
//! fractional there, as in Mitsuba).
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `aovs` | string | — (required) | the `name:type` pairs |
//! | (nested) | integrator | none | integrators rendered beside the AOVs |

use glam::{DVec3, Vec3};

use crate::diagnostic::Result;
use crate::geometry::{ShapeGeometry, SurfaceInteraction};
use crate::math::{Ray, Rgb};
use crate::properties::{Props, SceneObject};
use crate::sampling::Sampler;
use crate::scene::{RenderColor, Scene};

use super::{nested_integrators, AovEstimator, Integrator, IntegratorSettings, NestedIntegrator};

/// The AOV types, with Mitsuba's names and channel suffixes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AovKind {
    /// `albedo`.
    Albedo,
    /// `depth`.
    Depth,
    /// `position`.
    Position,
    /// `uv`.
    Uv,
    /// `geo_normal`.
    GeometricNormal,
    /// `sh_normal`.
    ShadingNormal,
    /// `prim_index`.
    PrimIndex,
    /// `shape_index`.
    ShapeIndex,
}

/// Every supported kind: Mitsuba's type name and channel suffixes.
const KINDS: &[(&str, AovKind, &[&str])] = &[
    ("albedo", AovKind::Albedo, &["R", "G", "B"]),
    ("depth", AovKind::Depth, &["T"]),
    ("position", AovKind::Position, &["X", "Y", "Z"]),
    ("uv", AovKind::Uv, &["U", "V"]),
    ("geo_normal", AovKind::GeometricNormal, &["X", "Y", "Z"]),
    ("sh_normal", AovKind::ShadingNormal, &["X", "Y", "Z"]),
    ("prim_index", AovKind::PrimIndex, &["I"]),
    ("shape_index", AovKind::ShapeIndex, &["I"]),
];

impl AovKind {
    /// The channel suffixes.
    fn channels(self) -> &'static [&'static str] {
        KINDS.iter().find(|(_, k, _)| *k == self).map_or(&[], |(_, _, c)| c)
    }
}

/// `aov` as parsed.
#[derive(Clone, Debug, PartialEq)]
pub struct AovIntegrator {
    /// The `aovs` pairs: name and type.
    pub aovs: Vec<(String, AovKind)>,
    /// The nested integrators.
    pub nested: Vec<NestedIntegrator<IntegratorSettings>>,
}

impl AovIntegrator {
    /// Reads `<integrator type="aov">` (table above); `build` reads a nested
    /// integrator.
    pub fn from_props(props: &Props, build: &dyn Fn(&SceneObject) -> Result<IntegratorSettings>) -> Result<Self> {
        let list =
            props.string_opt("aovs")?.ok_or_else(|| props.error("missing required parameter 'aovs' (<string>)"))?;
        let mut aovs = Vec::new();
        // Mitsuba's string::tokenize: separators ", ", empty tokens dropped.
        for token in list.split([',', ' ']).filter(|t| !t.is_empty()) {
            let (name, kind) = token.split_once(':').unwrap_or((token, ""));
            let Some((_, kind, _)) = KINDS.iter().find(|(n, _, _)| *n == kind) else {
                let names: Vec<&str> = KINDS.iter().map(|(n, _, _)| *n).collect();
                return Err(props.error(format!(
                    "parameter 'aovs': invalid AOV '{token}' (expected name:type, with type one of {})",
                    names.join(", ")
                )));
            };
            if name.is_empty() || name.contains(':') {
                return Err(props.error(format!("parameter 'aovs': invalid AOV '{token}' (expected name:type)")));
            }
            aovs.push((name.to_string(), *kind));
        }
        Ok(Self { aovs, nested: nested_integrators(props, build)? })
    }

    /// Prepared for `scene` with its prepared nested integrators.
    pub fn prepare(&self, scene: &Scene, nested: Vec<NestedIntegrator<Integrator>>) -> PreparedAov {
        let (shape_index, prim_offset) = mitsuba_shape_order(scene);
        let nested_channels = nested.iter().map(|n| n.integrator.aov_names().len()).collect();
        PreparedAov {
            aovs: self.aovs.clone(),
            nested,
            nested_channels,
            shape_index,
            prim_offset,
            world_offset: scene.world_offset,
        }
    }
}

/// Each shape's `shape_index` and the offset of its triangles' `prim_index`
/// in Mitsuba's scene: Mitsuba's parser merges the scene's meshes (its
/// `merge` shape: meshes with the same BSDF and emitter become one mesh,
/// their triangles concatenated in file order) and lists the shapes that are
/// not meshes first, in file order, then the merged meshes. (Mitsuba orders
/// the merged meshes by a hash table; here they come in the order of their
/// first mesh in the file, which agrees whenever at most one group remains.)
fn mitsuba_shape_order(scene: &Scene) -> (Vec<u32>, Vec<u32>) {
    let n = scene.shapes.len();
    let (mut shape_index, mut prim_offset) = (vec![0; n], vec![0; n]);
    let mut next = 1;
    for (i, shape) in scene.shapes.iter().enumerate() {
        if !matches!(shape.geometry, ShapeGeometry::Mesh(_)) {
            shape_index[i] = next;
            next += 1;
        }
    }
    // (material, emitter) of each merged mesh, its index and triangle count so far.
    let mut groups: Vec<((u32, Option<u32>), u32, u32)> = Vec::new();
    for (i, shape) in scene.shapes.iter().enumerate() {
        let ShapeGeometry::Mesh(mesh) = &shape.geometry else { continue };
        let key = (shape.material, shape.emitter);
        let group = match groups.iter().position(|g| g.0 == key) {
            Some(g) => g,
            None => {
                groups.push((key, next, 0));
                next += 1;
                groups.len() - 1
            }
        };
        shape_index[i] = groups[group].1;
        prim_offset[i] = groups[group].2;
        groups[group].2 += mesh.triangles.len() as u32;
    }
    (shape_index, prim_offset)
}

/// `aov` prepared for a scene.
#[derive(Clone, Debug)]
pub struct PreparedAov {
    aovs: Vec<(String, AovKind)>,
    nested: Vec<NestedIntegrator<Integrator>>,
    /// How many AOV channels each nested integrator writes (counted once,
    /// not per sample).
    nested_channels: Vec<usize>,
    /// Mitsuba's `shape_index` value of each shape.
    shape_index: Vec<u32>,
    /// What Mitsuba's `prim_index` adds to each shape's triangle indices.
    prim_offset: Vec<u32>,
    /// World position of the render-space origin.
    world_offset: DVec3,
}

impl AovEstimator for PreparedAov {
    /// The channel names after R, G, B (see the module doc).
    fn aov_names(&self) -> Vec<String> {
        let mut names = Vec::new();
        for n in &self.nested {
            names.extend(["R", "G", "B", "A"].map(|c| format!("{}.{c}", n.name)));
        }
        for n in &self.nested {
            names.extend(n.integrator.aov_names().into_iter().map(|aov| format!("{}.{aov}", n.name)));
        }
        for (name, kind) in &self.aovs {
            names.extend(kind.channels().iter().map(|c| format!("{name}.{c}")));
        }
        names
    }

    /// One sample: the first nested integrator's radiance (black without
    /// one); `aovs` gets the channels of [`aov_names`](Self::aov_names).
    fn sample<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64, aovs: &mut [f32]) -> Rgb {
        *rays += 1;
        let hit = scene.intersect(&ray);
        let mut nested =
            |n: &Integrator, out: &mut [f32]| n.sample_color::<S, Rgb>(&(), scene, ray, sampler, rays, out);
        self.sample_color(scene, &ray, hit.as_ref(), aovs, &(), &mut nested)
    }
}

impl PreparedAov {
    /// The nested integrators.
    pub fn nested_integrators(&self) -> impl Iterator<Item = &Integrator> {
        self.nested.iter().map(|n| &n.integrator)
    }

    /// [`AovEstimator::sample`] in colour type `C` at the wavelengths `wl`
    /// for the camera ray `ray` (its first hit `hit`, counted by the
    /// caller), `sample(n, out)` one sample of the nested integrator `n`
    /// writing its AOVs into `out` (spectral mode: a nested integrator's
    /// R, G, B are its sample's linear sRGB, Mitsuba's `spectrum_to_srgb`;
    /// the other AOVs do not depend on the wavelength).
    pub fn sample_color<C: RenderColor>(
        &self,
        scene: &Scene,
        ray: &Ray,
        hit: Option<&SurfaceInteraction>,
        aovs: &mut [f32],
        wl: &C::Wavelengths,
        sample: &mut impl FnMut(&Integrator, &mut [f32]) -> C,
    ) -> C {
        let (rgba, rest) = aovs.split_at_mut(4 * self.nested.len());
        let mut offset = 0;
        let mut result = C::ZERO;
        for (i, (n, &own)) in self.nested.iter().zip(&self.nested_channels).enumerate() {
            let value = sample(&n.integrator, &mut rest[offset..offset + own]);
            offset += own;
            let alpha = match &n.integrator {
                Integrator::Path(p) => hit.is_some() || (!p.hide_emitters && scene.environment.is_some()),
                _ => hit.is_some(),
            };
            let rgb = value.to_film(wl);
            rgba[4 * i..4 * i + 4].copy_from_slice(&[rgb.x, rgb.y, rgb.z, alpha as u32 as f32]);
            if i == 0 {
                result = value;
            }
        }
        for (_, kind) in &self.aovs {
            let channels = kind.channels().len();
            let out = &mut rest[offset..offset + channels];
            match hit {
                Some(si) => self.write(scene, ray, si, *kind, out),
                None => out.fill(0.0),
            }
            offset += channels;
        }
        result
    }
}

impl PreparedAov {
    /// The channels of one AOV at the hit `si` of `ray`.
    fn write(&self, scene: &Scene, ray: &Ray, si: &SurfaceInteraction, kind: AovKind, out: &mut [f32]) {
        let vector = |out: &mut [f32], v: Vec3| out.copy_from_slice(&v.to_array());
        match kind {
            AovKind::Depth => out[0] = si.t - ray.tmin,
            AovKind::Position => vector(out, (si.p.as_dvec3() + self.world_offset).as_vec3()),
            AovKind::Uv => out.copy_from_slice(&scene.uv(si).to_array()),
            AovKind::GeometricNormal => vector(out, si.n),
            AovKind::ShadingNormal => vector(out, si.shading.n),
            AovKind::Albedo => vector(out, scene.material_at(si, 0.5, &mut None).bsdf.diffuse_reflectance()),
            AovKind::PrimIndex => {
                out[0] = (si.triangle + self.prim_offset.get(si.shape as usize).copied().unwrap_or(0)) as f32
            }
            AovKind::ShapeIndex => out[0] = self.shape_index.get(si.shape as usize).map_or(0.0, |&i| i as f32),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{read, scene_with};
    use super::*;

    fn parse(aovs: &str) -> Result<AovIntegrator> {
        read("aov", &format!(r#"<string name="aovs" value="{aovs}"/>"#), |p| {
            AovIntegrator::from_props(p, &|_| unreachable!("no nested integrator"))
        })
    }

    /// `aovs` is split as Mitsuba's string::tokenize splits it (commas and
    /// spaces, empty tokens dropped); a token is name:type.
    #[test]
    fn aovs_are_tokenized_as_mitsuba_and_bad_ones_named() {
        let a = parse("nn:sh_normal, position:position,depth.y:depth").unwrap();
        let expected = [("nn", AovKind::ShadingNormal), ("position", AovKind::Position), ("depth.y", AovKind::Depth)];
        assert_eq!(a.aovs, expected.map(|(n, k)| (n.to_string(), k)));
        for bad in ["x:dp_du", ":depth", "depth", "a:b:depth"] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("invalid AOV '{bad}'")), "{bad}: {e}");
        }
        assert!(read("aov", "", |p| AovIntegrator::from_props(p, &|_| unreachable!()))
            .unwrap_err()
            .to_string()
            .contains("missing required parameter 'aovs'"));
    }

    /// The test scene's rectangle (z = 0, normal +z, uv (0.5, 0.5) at its
    /// centre) seen along −z from the camera at z = 4: depth 4, world
    /// position 0, both normals +z, shape index 1; a ray that misses gives 0
    /// in every channel.
    #[test]
    fn a_hit_and_a_miss() {
        let loaded = scene_with(
            r#"<integrator type="aov"><string name="aovs" value="d:depth, p:position, g:geo_normal, s:sh_normal, u:uv, i:shape_index"/></integrator>"#,
        );
        let Integrator::Aov(aov) = &loaded.integrator else { panic!("not an aov integrator") };
        assert_eq!(
            aov.aov_names(),
            ["d.T", "p.X", "p.Y", "p.Z", "g.X", "g.Y", "g.Z", "s.X", "s.Y", "s.Z", "u.U", "u.V", "i.I"]
        );
        let mut sampler = crate::sampling::IndependentSampler::new(1);
        sampler.start_sample(glam::UVec2::ZERO, 0);
        let mut out = vec![f32::NAN; 13];
        let down = Ray::new(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(aov.sample(&loaded.scene, down, &mut sampler, &mut 0, &mut out), Rgb::ZERO);
        let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5);
        assert!(close(&out, &[4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.5, 0.5, 1.0]), "{out:?}");
        let away = Ray::new(Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0));
        aov.sample(&loaded.scene, away, &mut sampler, &mut 0, &mut out);
        assert!(out.iter().all(|&v| v == 0.0), "{out:?}");
    }
}
