//! Render kernels specialized for what a scene uses.
//!
//! The path tracer's inner loop is one generic function
//! ([`crate::integrator::PathIntegrator::li_in`]) over a [`Kernel`]: a type
//! whose constants say what the scene may hold, so that what it cannot hold
//! is removed at compile time rather than tested per sample. The scene
//! queries below take the kernel as a type parameter, and each answers as the
//! general query does (same operations in the same order: bit-identical
//! images), with the checks for what is absent left out.
//!
//! The choice is made once per render pass ([`Scene::kernel_choice`], by
//! scanning the materials and emitters, so it can never be stale) and
//! instantiates the render loop once per kernel
//! (`render::render_pass_in`); nothing per sample asks "does the scene
//! have X". The kernels:
//!
//! - [`GeneralKernel`]: everything (the queries are the general ones).
//! - [`LambertPhongKernel<TWO_SIDED, AREA_LIGHTS>`]: every material is a
//!   constant `diffuse` or `phong` (no textures, `mask`/`blendbsdf` mixes,
//!   `normalmap`/`bumpmap`, tangent frames, Dirac lobes or refraction), and
//!   `twosided` only where `TWO_SIDED`; with `AREA_LIGHTS`, every emitter is
//!   an untextured `area` light (no environment, no delta lights). Taken by
//!   the `path` integrator with a box filter and no AOVs: the lecture's
//!   scenes (Cornell box, bunny, veach-mis). It skips: the material mix
//!   number and its lookup, the texture and perturbation lookups of
//!   `material_at`, the tangent-frame test of every hit, the dispatch over
//!   the eight other BSDF models and the smooth-lobe test, the
//!   two-sided mirroring where no material is two-sided, the η product of
//!   refraction, and with area lights the emitter dispatch, the emitter
//!   texture tests and the environment lookup of every escaped ray.
//!
//! Why: the Mitsuba plugins of issue 16 (ten BSDF models, textures,
//! mixes, perturbed frames, textured emitters) each added a few
//! instructions per vertex to every scene, used or not. Callgrind
//! instructions, release build, one thread, output into an empty directory
//! (before issue 16; main before the kernels, all scenes in the general
//! one; with the specialized kernel):
//!
//! | scene | before issue 16 | general kernel | specialized kernel |
//! |---|---|---|---|
//! | Cornell box 32², 16 spp | 153.37 M | 159.39 M | 152.68 M (`<false, true>`) |
//! | the same, `ldsampler` | 167.92 M | 177.09 M | 165.53 M |
//! | bunny, 2 spp | 1285.3 M | 1318.8 M | 1297.1 M (`<true, false>`) |
//! | veach-mis, 1 spp | 880.4 M | 909.7 M | 882.2 M (`<false, true>`) |
//!
//! (the bunny's and veach-mis's remaining excess is outside the kernel: mesh
//! loading, the BVH build's screening of coincident boxes, PNG writing). A
//! model or emitter that a kernel excludes is never reached in it (the scan
//! guarantees it); its match arm is a debug assertion returning "no
//! contribution", so the compiler sees the remaining models' constants
//! (η = 1, no Dirac lobe).

use glam::{Vec2, Vec3};

use crate::accel::Hit;
use crate::bsdf::twosided::flip_z;
use crate::bsdf::{Bsdf, BsdfModel, BsdfSample, Material};
use crate::geometry::{EmitterPoint, SurfaceInteraction};
use crate::light::{Emitter, EmitterModel};
use crate::math::{Ray, Rgb};

use super::{LocalSelection, Scene, SelectedEmitterSample};

/// What a render kernel's scene may hold, as constants (see the module
/// documentation): a query in kernel `K` skips what `K` excludes.
pub trait Kernel: 'static {
    /// Every material is a constant `diffuse` or `phong`, unmixed,
    /// unperturbed, without tangent frames.
    const LAMBERT_PHONG: bool;
    /// Some material may be two-sided (always true unless `LAMBERT_PHONG`).
    const TWO_SIDED: bool;
    /// Every emitter is an untextured `area` light.
    const AREA_LIGHTS: bool;

    /// [`BsdfModel::eval_pdf`] of `material`.
    #[inline(always)]
    fn eval_pdf(material: &Material, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if !Self::LAMBERT_PHONG {
            return material.eval_pdf(wi, wo);
        }
        if Self::TWO_SIDED && material.mirrored(wi) {
            lambert_phong_eval_pdf(&material.bsdf, flip_z(wi), flip_z(wo))
        } else {
            lambert_phong_eval_pdf(&material.bsdf, wi, wo)
        }
    }

    /// [`BsdfModel::sample`] of `material`.
    #[inline(always)]
    fn sample(material: &Material, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if !Self::LAMBERT_PHONG {
            return material.sample(wi, u_lobe, u);
        }
        if Self::TWO_SIDED && material.mirrored(wi) {
            lambert_phong_sample(&material.bsdf, flip_z(wi), u_lobe, u).map(|s| BsdfSample { wo: flip_z(s.wo), ..s })
        } else {
            lambert_phong_sample(&material.bsdf, wi, u_lobe, u)
        }
    }

    /// [`BsdfModel::has_smooth_lobe`] of `material` (Lambert and Phong have one).
    #[inline(always)]
    fn has_smooth_lobe(material: &Material) -> bool {
        Self::LAMBERT_PHONG || material.has_smooth_lobe()
    }
}

/// The kernel for every scene.
#[derive(Clone, Copy, Debug)]
pub struct GeneralKernel;

impl Kernel for GeneralKernel {
    const LAMBERT_PHONG: bool = false;
    const TWO_SIDED: bool = true;
    const AREA_LIGHTS: bool = false;
}

/// The kernel for scenes of constant Lambert and Phong materials
/// (two-sided ones only where `TWO_SIDED`), lit by untextured area lights
/// only where `AREA_LIGHTS`.
#[derive(Clone, Copy, Debug)]
pub struct LambertPhongKernel<const TWO_SIDED: bool, const AREA_LIGHTS: bool>;

impl<const TWO: bool, const AREA: bool> Kernel for LambertPhongKernel<TWO, AREA> {
    const LAMBERT_PHONG: bool = true;
    const TWO_SIDED: bool = TWO;
    const AREA_LIGHTS: bool = AREA;
}

/// Which kernel a scene can use, as a value (the render loop maps it to
/// its instantiation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelChoice {
    /// [`GeneralKernel`].
    General,
    /// [`LambertPhongKernel`] with these parameters.
    LambertPhong {
        /// Some material is two-sided.
        two_sided: bool,
        /// Every emitter is an untextured area light.
        area_lights: bool,
    },
}

/// Lambert or Phong, matched inline; other models are never given to it.
#[inline(always)]
fn lambert_phong_eval_pdf(bsdf: &Bsdf, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
    match bsdf {
        Bsdf::Diffuse(b) => b.eval_pdf(wi, wo),
        Bsdf::Phong(b) => b.eval_pdf(wi, wo),
        _ => {
            debug_assert!(false, "a Lambert/Phong kernel met another BSDF");
            (Rgb::ZERO, 0.0)
        }
    }
}

/// Lambert or Phong, matched inline; other models are never given to it.
#[inline(always)]
fn lambert_phong_sample(bsdf: &Bsdf, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
    match bsdf {
        Bsdf::Diffuse(b) => b.sample(wi, u_lobe, u),
        Bsdf::Phong(b) => b.sample(wi, u_lobe, u),
        _ => {
            debug_assert!(false, "a Lambert/Phong kernel met another BSDF");
            None
        }
    }
}

impl Scene {
    /// The most specialized kernel that renders this scene exactly as the
    /// general one does (see the module documentation).
    pub fn kernel_choice(&self) -> KernelChoice {
        let plain = self.material_textures.is_empty()
            && self.material_mixes.is_empty()
            && self.material_perturbations.is_empty()
            && self.shape_tangent_frames.is_empty();
        let lambert_phong = plain
            && self
                .materials
                .iter()
                .all(|m| matches!(m.bsdf, Bsdf::Diffuse(_) | Bsdf::Phong(_)) && m.perturbation.is_none());
        if !lambert_phong {
            return KernelChoice::General;
        }
        let area_lights = self.environment.is_none()
            && self.emitters.iter().all(|e| matches!(e, Emitter::Area(a) if a.texture.is_none()));
        KernelChoice::LambertPhong { two_sided: self.materials.iter().any(|m| m.two_sided), area_lights }
    }

    /// [`Self::intersect`] in kernel `K`.
    #[inline]
    pub fn intersect_in<K: Kernel>(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        let hit: Hit = self.accel.intersect(ray)?;
        Some(self.interaction_in::<K>(ray, &hit))
    }

    /// [`Self::material_at`] in kernel `K`: with `K::LAMBERT_PHONG`, the
    /// shape's material itself (no mixes, textures or perturbations).
    #[inline]
    pub fn material_in<'a, K: Kernel>(
        &'a self,
        si: &SurfaceInteraction,
        u_mix: f32,
        resolved: &'a mut Option<Material>,
    ) -> &'a Material {
        if K::LAMBERT_PHONG {
            &self.materials[self.shapes[si.shape as usize].material as usize]
        } else {
            self.material_at(si, u_mix, resolved)
        }
    }

    /// True when the scene's materials draw a mix number per hit in kernel
    /// `K` ([`Self::has_material_mixes`]).
    #[inline]
    pub fn has_material_mixes_in<K: Kernel>(&self) -> bool {
        !K::LAMBERT_PHONG && self.has_material_mixes()
    }

    /// [`Self::sample_emitter`] in kernel `K`.
    #[inline]
    pub fn sample_emitter_in<K: Kernel>(
        &self,
        si: &SurfaceInteraction,
        selection: &LocalSelection,
        u: Vec2,
    ) -> Option<SelectedEmitterSample> {
        if !K::AREA_LIGHTS {
            return self.sample_emitter(si, selection, u);
        }
        self.sample_emitter_with(selection, u, |emitter, u| match emitter {
            Emitter::Area(area) => area.sample_in(&self.shapes, si, u, false),
            _ => not_an_area_light(None),
        })
    }

    /// [`Self::surface_emission`] in kernel `K`.
    #[inline]
    pub fn surface_emission_in<K: Kernel>(&self, si: &SurfaceInteraction) -> Option<(Rgb, u32)> {
        let e = self.shapes[si.shape as usize].emitter?;
        match &self.emitters[e as usize] {
            Emitter::Area(area) => Some((area.eval_surface(&self.shapes, si, !K::AREA_LIGHTS), e)),
            _ => None,
        }
    }

    /// [`Self::emitter_pdf`] in kernel `K`.
    #[inline]
    pub fn emitter_pdf_in<K: Kernel>(
        &self,
        emitter: u32,
        reference: Vec3,
        light: &SurfaceInteraction,
        selection: &LocalSelection,
    ) -> f32 {
        if !K::AREA_LIGHTS {
            return self.emitter_pdf(emitter, reference, light, selection);
        }
        let point = EmitterPoint::hit(light);
        let pdf = match &self.emitters[emitter as usize] {
            Emitter::Area(area) => area.pdf(&self.shapes, reference, &point),
            _ => not_an_area_light(0.0),
        };
        pdf * selection.probability(emitter as usize)
    }

    /// [`Self::environment_radiance`] in kernel `K` (none with area lights only).
    #[inline]
    pub fn environment_radiance_in<K: Kernel>(&self, d: Vec3) -> Rgb {
        if K::AREA_LIGHTS {
            Rgb::ZERO
        } else {
            self.environment_radiance(d)
        }
    }
}

/// The answer of an area-lights kernel's query for another emitter, which
/// it never meets.
#[inline(always)]
fn not_an_area_light<T>(nothing: T) -> T {
    debug_assert!(false, "an area-lights kernel met another emitter");
    nothing
}
