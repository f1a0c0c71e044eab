//! The assembled scene that integrators query: shapes, materials, emitters,
//! the acceleration structure and the camera. Built by [`crate::loader`].

mod emitter_selection;
mod kernel;
mod sensor;
mod spectral;

pub use emitter_selection::{EmitterSelection, LocalSelection, SelectionMode};
pub use kernel::{GeneralKernel, Kernel, KernelChoice, LambertPhongKernel};
pub use sensor::{horizontal_fov, FovAxis, OrthographicCamera, PerspectiveCamera, Sensor, ThinLensCamera};
pub use spectral::{
    RenderColor, SpectralBsdf, SpectralEmission, SpectralMaterial, SpectralSlot, SpectralTables, NOT_SUPPORTED,
};

use glam::{Vec2, Vec3};

use crate::accel::{Accel, Hit};
use crate::bsdf::bumpmap::SurfaceDifferentials;
use crate::bsdf::{FramePerturbation, Material, MaterialMix, MaterialTextures, PerturbedFrame};
use crate::geometry::{barycentric_point_error, EmitterPoint, Shape, ShapeGeometry, SurfaceInteraction};
use crate::light::{Emitter, EmitterHit, EmitterModel, EmitterSample};
use crate::math::{Frame, Ray, Rgb};
use crate::texture::{Texture, TextureHit};

/// Everything a render needs.
pub struct Scene {
    /// Shapes (geometry + material + optional area emitter).
    pub shapes: Vec<Shape>,
    /// Materials, indexed by `Shape::material`.
    pub materials: Vec<Material>,
    /// The textured reflectances of each material, indexed like `materials`;
    /// **empty** when no material is textured, so such scenes do no uv or
    /// texture work at all (one scene-constant branch per hit).
    pub material_textures: Vec<Option<MaterialTextures>>,
    /// The mixes of materials (`mask`, `blendbsdf`, see [`crate::bsdf::mix`]),
    /// indexed like `materials`: `Some` where a material is a mix of others;
    /// **empty** when the scene has none, so such scenes draw no number and
    /// do no work for them.
    pub material_mixes: Vec<Option<MaterialMix>>,
    /// The `normalmap` / `bumpmap` of each material, indexed like
    /// `materials`: `Some` where a material evaluates its BSDF in a
    /// perturbed frame; **empty** when the scene has none (no work per hit).
    pub material_perturbations: Vec<Option<FramePerturbation>>,
    /// Per shape: true where its material needs Mitsuba's tangent frame
    /// (s along dp/du: anisotropic roughness, normal and bump maps; an
    /// isotropic BSDF does not see the rotation about n); **empty** when no
    /// shape does, so other scenes keep [`Frame::from_normal`] at no cost.
    pub shape_tangent_frames: Vec<bool>,
    /// Textures, indexed by [`MaterialTextures`].
    pub textures: Vec<Texture>,
    /// All emitters.
    pub emitters: Vec<Emitter>,
    /// Index of the environment emitter, if any (at most one).
    pub environment: Option<u32>,
    /// How light sampling picks among `emitters`.
    pub emitter_selection: EmitterSelection,
    /// Ray queries.
    pub accel: Accel,
    /// The sensor.
    pub camera: Sensor,
    /// Bounding box of all shapes (min, max); empty scenes give (0, 0).
    pub bounds: (Vec3, Vec3),
    /// World position of the render-space origin: world = render + this.
    pub world_offset: glam::DVec3,
    /// The spectral form of the scene's colours, and whether spectral mode
    /// is on ([`SpectralTables`]).
    pub spectral: SpectralTables,
}

/// A light sample together with which emitter produced it.
#[derive(Clone, Copy, Debug)]
pub struct SelectedEmitterSample {
    /// The sample; its pdf includes the probability of selecting the emitter.
    pub sample: EmitterSample,
    /// Emitter index.
    pub emitter: u32,
}

impl Scene {
    /// The closest surface the ray hits.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        self.intersect_in::<GeneralKernel>(ray)
    }

    /// True when something blocks the shadow ray.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }

    /// The surface data of a hit.
    #[inline]
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        self.interaction_in::<GeneralKernel>(ray, hit)
    }

    /// [`Self::interaction`] in kernel `K` (whose scenes have no tangent frames
    /// where `K::LAMBERT_PHONG`).
    #[inline]
    pub fn interaction_in<K: Kernel>(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let shape = &self.shapes[hit.shape as usize];
        let wi = -ray.d.normalize();
        let mut si = match &shape.geometry {
            ShapeGeometry::Mesh(mesh) => {
                let i = hit.triangle as usize;
                let [p0, p1, p2] = mesh.vertices(i);
                let (b1, b2) = (hit.b1, hit.b2);
                let b0 = 1.0 - b1 - b2;
                let p = p0 * b0 + p1 * b1 + p2 * b2;
                let n = mesh.face_normal(i);
                let [i0, i1, i2] = mesh.triangles[i].map(|v| v as usize);
                let ns = match &mesh.normals {
                    Some(normals) => {
                        let s = normals[i0] * b0 + normals[i1] * b1 + normals[i2] * b2;
                        let l = s.length();
                        if l > 0.0 && l.is_finite() {
                            s / l
                        } else {
                            n
                        }
                    }
                    None => n,
                };
                SurfaceInteraction {
                    t: hit.t,
                    p,
                    p_error: barycentric_point_error(b0, b1, b2, p0, p1, p2),
                    n,
                    shading: Frame::from_normal(ns),
                    wi,
                    shape: hit.shape,
                    triangle: hit.triangle,
                    barycentric: Vec2::new(b1, b2),
                }
            }
            ShapeGeometry::Sphere(sphere) => {
                let (p, p_error, n) = sphere.surface_point(ray, hit.t);
                SurfaceInteraction {
                    t: hit.t,
                    p,
                    p_error,
                    n,
                    shading: Frame::from_normal(n),
                    wi,
                    shape: hit.shape,
                    triangle: 0,
                    barycentric: Vec2::ZERO,
                }
            }
            ShapeGeometry::Disk(disk) => {
                let (p, p_error, n) = disk.surface_point(ray, hit.t);
                SurfaceInteraction {
                    t: hit.t,
                    p,
                    p_error,
                    n,
                    shading: Frame::from_normal(n),
                    wi,
                    shape: hit.shape,
                    triangle: 0,
                    barycentric: Vec2::ZERO,
                }
            }
            ShapeGeometry::Cylinder(cylinder) => {
                let (p, p_error, n) = cylinder.surface_point(ray, hit.t);
                SurfaceInteraction::analytic(hit.t, (p, p_error, n), wi, hit.shape)
            }
            ShapeGeometry::Implicit(surface) => {
                SurfaceInteraction::analytic(hit.t, surface.surface_point(ray, hit.t), wi, hit.shape)
            }
            ShapeGeometry::Parametric(surface) => {
                // The normalized (u, v) ride in the barycentric slot.
                let (point, uv) = surface.surface_point(ray);
                SurfaceInteraction { barycentric: uv, ..SurfaceInteraction::analytic(hit.t, point, wi, hit.shape) }
            }
            ShapeGeometry::Revolved(surface) => {
                SurfaceInteraction::analytic(hit.t, surface.surface_point(ray, hit.t), wi, hit.shape)
            }
        };
        if !K::LAMBERT_PHONG && !self.shape_tangent_frames.is_empty() {
            self.use_tangent_frame(&mut si);
        }
        si
    }

    /// Mitsuba's shading frame (s along dp/du) where the shape's material
    /// needs it; out of line, as only scenes with anisotropic or perturbed
    /// materials call it.
    #[inline(never)]
    fn use_tangent_frame(&self, si: &mut SurfaceInteraction) {
        if self.shape_tangent_frames[si.shape as usize] {
            si.shading = Frame::from_normal_tangent(si.shading.n, self.dp_duv(si).0);
        }
    }

    /// Mitsuba's surface derivatives (dp/du, dp/dv) at a hit, world space
    /// (see the shapes' `dp_duv`).
    #[inline]
    pub fn dp_duv(&self, si: &SurfaceInteraction) -> (Vec3, Vec3) {
        match &self.shapes[si.shape as usize].geometry {
            ShapeGeometry::Mesh(mesh) => mesh.dp_duv(si.triangle as usize),
            ShapeGeometry::Sphere(sphere) => sphere.dp_duv(si.p),
            ShapeGeometry::Disk(disk) => disk.dp_duv(si.p),
            ShapeGeometry::Cylinder(cylinder) => cylinder.dp_duv(si.p),
            ShapeGeometry::Implicit(surface) => surface.dp_duv(si.p),
            ShapeGeometry::Parametric(surface) => surface.dp_duv(si.barycentric),
            ShapeGeometry::Revolved(surface) => surface.dp_duv(si.p),
        }
    }

    /// Number of emitters.
    #[inline]
    pub fn emitter_count(&self) -> usize {
        self.emitters.len()
    }

    /// The emitter selection probabilities at the vertex `p`, whose BSDF
    /// samples the unit world direction ω with density `bsdf_density(ω)`
    /// ([`EmitterSelection::at`]).
    #[inline]
    pub fn emitter_selection_at(&self, p: Vec3, bsdf_density: impl FnMut(Vec3) -> f32) -> LocalSelection {
        self.emitter_selection.at(p, bsdf_density)
    }

    /// Picks an emitter with `selection` (the probabilities at `si`, reusing
    /// `u.x`) and samples it from `si`. The returned pdf includes the
    /// selection probability.
    #[inline]
    pub fn sample_emitter(
        &self,
        si: &SurfaceInteraction,
        selection: &LocalSelection,
        u: Vec2,
    ) -> Option<SelectedEmitterSample> {
        self.sample_emitter_with(selection, u, |emitter, u| emitter.sample(&self.shapes, si, u))
    }

    /// [`Self::sample_emitter`] with `sample` sampling the chosen emitter
    /// (from the rescaled numbers).
    #[inline]
    fn sample_emitter_with(
        &self,
        selection: &LocalSelection,
        u: Vec2,
        sample: impl FnOnce(&Emitter, Vec2) -> Option<EmitterSample>,
    ) -> Option<SelectedEmitterSample> {
        let picked = selection.pick(u.x)?;
        let index = picked.index;
        let mut sample = sample(&self.emitters[index], Vec2::new(picked.u, u.y))?;
        let selection = picked.probability;
        if sample.delta {
            sample.radiance /= selection;
        } else {
            sample.pdf *= selection;
        }
        Some(SelectedEmitterSample { sample, emitter: index as u32 })
    }

    /// Density per steradian (selection included) with which
    /// [`Self::sample_emitter`] from `reference` (its probabilities
    /// `selection`) picks the direction toward the hit point `light` on
    /// emitter `emitter`, found by a unit-direction ray leaving `reference`
    /// (its distance and direction are the ray's).
    #[inline]
    pub fn emitter_pdf(
        &self,
        emitter: u32,
        reference: Vec3,
        light: &SurfaceInteraction,
        selection: &LocalSelection,
    ) -> f32 {
        let point = EmitterPoint::hit(light);
        self.emitters[emitter as usize].pdf_direction(&self.shapes, reference, &point)
            * selection.probability(emitter as usize)
    }

    /// Density per steradian (selection included, the probabilities
    /// `selection` at `reference`) of sampling direction `d` toward the
    /// environment emitter.
    #[inline]
    pub fn environment_pdf(&self, reference: Vec3, d: Vec3, selection: &LocalSelection) -> f32 {
        match self.environment {
            Some(e) => {
                let point = EmitterPoint::escaped(d);
                self.emitters[e as usize].pdf_direction(&self.shapes, reference, &point)
                    * selection.probability(e as usize)
            }
            None => 0.0,
        }
    }

    /// Radiance arriving along a ray that leaves the scene in direction `d`.
    #[inline]
    pub fn environment_radiance(&self, d: Vec3) -> Rgb {
        match self.environment {
            Some(e) => self.emitters[e as usize].eval_environment(d),
            None => Rgb::ZERO,
        }
    }

    /// Emitted radiance at a surface hit toward `si.wi`, and which emitter.
    #[inline]
    pub fn surface_emission(&self, si: &SurfaceInteraction) -> Option<(Rgb, u32)> {
        let e = self.shapes[si.shape as usize].emitter?;
        match &self.emitters[e as usize] {
            Emitter::Area(area) => Some((area.eval(&self.shapes, &EmitterHit::Surface(si)), e)),
            _ => None,
        }
    }

    /// True when some material is a mix of others: integrators then draw a
    /// uniform number per hit for [`Self::material_at`].
    #[inline]
    pub fn has_material_mixes(&self) -> bool {
        !self.material_mixes.is_empty()
    }

    /// The material at a hit, with any textures looked up: a plain constant
    /// material by reference, a textured one resolved into `resolved` (the
    /// caller's slot, so no material is copied where none is textured).
    /// Without textured materials in the scene this is no uv work. Where the
    /// shape's material is a mix, the uniform number `u_mix` chooses one of
    /// its parts ([`crate::bsdf::mix`]); scenes without mixes ignore it.
    #[inline]
    pub fn material_at<'a>(
        &'a self,
        si: &SurfaceInteraction,
        u_mix: f32,
        resolved: &'a mut Option<Material>,
    ) -> &'a Material {
        let mut index = self.shapes[si.shape as usize].material as usize;
        if self.has_material_mixes() {
            index = self.choose_material(index, si, u_mix);
        }
        let base = &self.materials[index];
        if self.material_textures.is_empty() && self.material_perturbations.is_empty() {
            return base;
        }
        let textured = match self.material_textures.get(index) {
            Some(Some(textures)) => Some(textures.resolve(base, &self.texture_hit(si), &self.textures)),
            _ => None,
        };
        let perturbation = match self.material_perturbations.get(index) {
            Some(Some(p)) => Some(p),
            _ => None,
        };
        match (textured, perturbation) {
            (None, None) => base,
            (Some(material), None) => resolved.insert(material),
            (textured, Some(p)) => {
                let mut material = textured.unwrap_or(*base);
                material.perturbation = Some(self.perturbed_frame(p, si, &material));
                resolved.insert(material)
            }
        }
    }

    /// The `normalmap` / `bumpmap` frame of `material` at `si`, with the
    /// incident direction as its BSDF sees it (mirrored when two-sided).
    fn perturbed_frame(&self, p: &FramePerturbation, si: &SurfaceInteraction, material: &Material) -> PerturbedFrame {
        let mut wi = si.shading.to_local(si.wi);
        if material.mirrored(wi) {
            wi = crate::bsdf::twosided::flip_z(wi);
        }
        let uv = self.uv(si);
        match p {
            FramePerturbation::NormalMap(map) => map.frame(self.textures[map.texture as usize].eval(uv), wi),
            FramePerturbation::BumpMap(map) => {
                let (dp_du, dp_dv) = self.dp_duv(si);
                let geometry = SurfaceDifferentials { n: si.n, shading: si.shading, dp_du, dp_dv };
                map.frame(self.textures[map.texture as usize].eval_1_grad(uv), &geometry, wi)
            }
        }
    }

    /// Where textures are looked up at a hit: its uv, and its mesh,
    /// triangle and barycentrics (for `mesh_attribute`).
    #[inline]
    pub fn texture_hit(&self, si: &SurfaceInteraction) -> TextureHit<'_> {
        let mesh = match &self.shapes[si.shape as usize].geometry {
            ShapeGeometry::Mesh(mesh) => Some(mesh),
            _ => None,
        };
        TextureHit { uv: self.uv(si), mesh, triangle: si.triangle, barycentric: si.barycentric }
    }

    /// The part of material `index` that `u` chooses at `si`, through nested
    /// mixes (each rescales `u` for the next).
    fn choose_material(&self, mut index: usize, si: &SurfaceInteraction, mut u: f32) -> usize {
        while let Some(mix) = &self.material_mixes[index] {
            let hit = if mix.weight.is_textured() { self.texture_hit(si) } else { TextureHit::at_uv(Vec2::ZERO) };
            let (chosen, rescaled) = mix.choose(u, &hit, &self.textures);
            index = chosen as usize;
            u = rescaled;
        }
        index
    }

    /// Mitsuba's texture coordinates of a hit: interpolated vertex uvs of a
    /// mesh (the barycentrics (b1, b2) when it has none), the sphere's
    /// (φ/2π, θ/π), the disk's (r, φ/2π) and the cylinder's (φ/2π, z) in
    /// their object frames.
    #[inline]
    pub fn uv(&self, si: &SurfaceInteraction) -> Vec2 {
        self.shapes[si.shape as usize].uv(si.p, si.triangle, si.barycentric)
    }
}
